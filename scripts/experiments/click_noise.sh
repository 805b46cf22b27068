#!/usr/bin/env bash
# Success vs keypoint noise (float DP-GA, oracle correction), TASK (ring) and VARIANT (default):
#   click_noise/pxN  Gaussian noise sigma N px on the first-frame annotation (the clicks)
#   track_noise/pxN  Gaussian noise sigma N px on the tracked keypoints fed to the model each step
# KINDS ("click track") picks the studies, NOISES (0 2 4 8 16) the sigmas. The corrected keypoints
# are Table I's (common.sh `correct_keypoints`: Ring all, Cable / Particle the static one). Rollout
# noise on models trained without it; noise in training and rollout together (the paper's
# appendix study) is track_noise_train.sh. Ring default keeps its folder names; any other task or
# variant gets TASK_VARIANT_ in front (eval/ and docs/results/; common.sh `study_names`).
# -> docs/results/{TASK_click_noise,TASK_track_noise}/ (Ring default), else TASK_VARIANT_...
source "$(dirname "$0")/common.sh"
build
t=${TASK:-ring}
v=${VARIANT:-default}
study_names "$t" "$v"
dataset "$t"
for s in $SEEDS; do train "$t" "$v" "$s"; done
correction_args "$t" oracle
for kind in ${KINDS:-click track}; do
  for px in ${NOISES:-0 2 4 8 16}; do
    evaluate "${pre}${kind}_noise/px$px" "$t" ckpt "$v" oracle "${sel[@]}" "--${kind}-noise" "$px" --label "$kind noise ${px}px"
  done
  "$DPGA" eval --report "$RUNS/eval/${pre}${kind}_noise"/*/rollouts.csv --out "${res}${kind}_noise"
done
