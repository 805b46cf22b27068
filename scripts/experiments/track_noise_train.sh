#!/usr/bin/env bash
# The paper's tracking-noise study (its appendix "Quantitative Impact of Tracking Accuracy"):
# Gaussian noise of sigma N px on the tracked keypoints during training (`dpga train
# --keypoint-noise N`) and rollout (`dpga eval --track-noise N`), success vs N, on Ring with
# Table I's recipe (DPGA_RUNS=runs/table1: its dataset; N = 0 is Table I's DP-GA default float
# rows with oracle correction, reused), float DP-GA default, oracle correction of every keypoint,
# SEEDS x ROLLOUTS per condition. NOISES (2 4 8) are trained as ring/default_kpnN_sSEED.
# TRAIN_ONLY=1 trains and stops (two trainings side by side: run two with other SEEDS).
# -> docs/results/ring_track_noise_train/
source "$(dirname "$0")/common.sh"
build
t=ring
dataset $t
csvs=()
for s in $SEEDS; do
  if [ -z "${TRAIN_ONLY:-}" ]; then
    train $t default "$s"
    evaluate_one "$t/default_float_oracle_s$s" $t ckpt default "$s" oracle --override "$(correct_keypoints $t)"
    csvs+=("$RUNS/eval/$t/default_float_oracle_s$s/rollouts.csv")
  fi
  for px in ${NOISES:-2 4 8}; do
    train_named $t default "$s" "default_kpn${px}_s$s" --keypoint-noise "$px"
    [ -n "${TRAIN_ONLY:-}" ] && continue
    evaluate_model "$RUNS/eval/track_noise_train/px${px}_s$s" "$RUNS/$t/default_kpn${px}_s$s/final.ckpt" $t oracle \
      --override "$(correct_keypoints $t)" --track-noise "$px" --label "DP-GA noise ${px}px"
    csvs+=("$RUNS/eval/track_noise_train/px${px}_s$s/rollouts.csv")
  done
done
[ -n "${TRAIN_ONLY:-}" ] && exit 0
"$DPGA" eval --report "${csvs[@]}" --out docs/results/ring_track_noise_train
