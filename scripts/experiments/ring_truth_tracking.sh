#!/usr/bin/env bash
# Is the tracker why oracle correction lowers success? (docs/results/sim.md "Label coverage")
# The target-jitter model (ring_target_jitter.sh, runs/.../ring_j3/default_s0), float, ID and
# Pos-OOD, 30 rollouts per condition, evaluation seed 0, oracle correction of all / the dynamic /
# the static keypoint, with the target's LK tracker or with `--track truth` (the overridden
# dynamic keypoint follows its projected truth every frame) -> docs/results/ring_truth_tracking/.
source "$(dirname "$0")/common.sh"
build
M="$RUNS/ring_j3/default_s0/final.ckpt"
[ -f "$M" ] || { echo "ring_truth_tracking: $M is missing (run ring_target_jitter.sh first)" >&2; exit 1; }
E="$RUNS/eval_j3_study"
for spec in "truth all" "tracker static" "tracker dynamic" "truth dynamic"; do
  set -- $spec
  [ -f "$E/$1_$2/rollouts.csv" ] || "$DPGA" eval --policy "$M" --task ring --conditions id,pos-ood --rollouts 30 \
                                      --seed 0 --threads "$THREADS" --correct oracle --override "$2" --track "$1" \
                                      --label "DP-GA $1 $2" --out "$E/$1_$2" --quiet
done
# The no-correction and tracked all-keypoint rows are ring_target_jitter.sh's partial evaluation.
"$DPGA" eval --report "$E"/*/rollouts.csv "$RUNS"/eval_target_jitter_partial/ckpt_*/rollouts.csv \
  --out docs/results/ring_truth_tracking
