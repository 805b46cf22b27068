#!/usr/bin/env bash
# Why the first-frame correction lowers coord (docs/results/sim.md "Table I, Ring"): coord feeds
# the keypoint coordinates to the diffusion head, so the tracked ring keypoint's error (3-6 px)
# would enter the actions directly. Test: Table I's coord float checkpoints (DPGA_RUNS=
# runs/table1), oracle correction of every keypoint, with `--track truth` (the overridden dynamic
# keypoint follows its projected truth every frame), ROLLOUTS per condition and seed; beside
# Table I's coord float rows with the LK tracker and without correction.
# -> docs/results/ring_coord_truth_tracking/
source "$(dirname "$0")/common.sh"
build
csvs=()
for s in $SEEDS; do
  ck="$RUNS/ring/coord_s$s/final.ckpt"
  if [ ! -f "$RUNS/eval/ring/coord_float_oracle_s$s/rollouts.csv" ]; then
    echo "ring_coord_truth_tracking: seed $s has no Table I coord rows yet (table1.sh); skipped"; continue
  fi
  evaluate_model "$RUNS/eval/coord_truth_tracking/s$s" "$ck" ring oracle --override all --track truth \
    --label "DP-GA truth tracking"
  csvs+=("$RUNS/eval/coord_truth_tracking/s$s/rollouts.csv" "$RUNS/eval/ring/coord_float_oracle_s$s/rollouts.csv"
         "$RUNS/eval/ring/coord_float_none_s$s/rollouts.csv")
done
"$DPGA" eval --report "${csvs[@]}" --out docs/results/ring_coord_truth_tracking
