#!/usr/bin/env bash
# Success vs keypoint noise on Ring (float DP-GA default, oracle correction of both keypoints):
#   click_noise/pxN  Gaussian noise sigma N px on the first-frame annotation (the clicks)
#   track_noise/pxN  Gaussian noise sigma N px on the tracked keypoints fed to the model each step
# Rollout noise on models trained without it; noise in training and rollout together (the
# paper's appendix study) is track_noise_train.sh.
source "$(dirname "$0")/common.sh"
build
t=ring
dataset $t
for s in $SEEDS; do train $t default "$s"; done
for px in ${NOISES:-0 2 4 8 16}; do
  evaluate "click_noise/px$px" $t ckpt default oracle --click-noise "$px" --label "click noise ${px}px"
  evaluate "track_noise/px$px" $t ckpt default oracle --track-noise "$px" --label "track noise ${px}px"
done
"$DPGA" eval --report "$RUNS"/eval/click_noise/*/rollouts.csv --out docs/results/ring_click_noise
"$DPGA" eval --report "$RUNS"/eval/track_noise/*/rollouts.csv --out docs/results/ring_track_noise
