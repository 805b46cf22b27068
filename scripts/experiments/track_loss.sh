#!/usr/bin/env bash
# Dynamic corrections on Cable / Particle with the track-loss rule (docs/results/sim.md "Dynamic
# correction"; docs/fixed-point.md 6.1). Table I corrects only their static keypoint
# (common.sh `correct_keypoints`): their labels drop the dynamic keypoint once it is hidden, so its
# override path is not trained there, and a held override would feed a drifted position in. Here
# every keypoint is corrected, in two rules, next to Table I's static-only rows of the same models:
#   hold     the override stays at its last tracked position (the library's default, no check);
#   release  the template check at NCC 0.5 (the labels' --min-ncc) ends a lost override, so the
#            model falls back to its own prediction, as training does with a lost label.
# Float checkpoints and their .dpga, DP-GA default, the seeds of SEEDS that are trained, ROLLOUTS
# (10) per condition per seed, evaluation seed 0. Needs the Table I models (table1.sh), or their
# kept evaluations (common.sh STORE) for the seeds trained on an earlier machine.
source "$(dirname "$0")/common.sh"
build
MIN_NCC="${MIN_NCC:-0.5}"
for t in ${TASKS:-cable particle}; do
  csvs=()
  for s in $SEEDS; do
    if [ -f "$RUNS/$t/default_s$s/final.ckpt" ]; then quantize "$t" default "$s"; fi
    for k in float target; do
      kind=ckpt; [ $k = target ] && kind=dpga
      evaluate_one "$t/default_${k}_oracle-all-hold_s$s" "$t" $kind default "$s" oracle --override all
      evaluate_one "$t/default_${k}_oracle-all-release_s$s" "$t" $kind default "$s" oracle --override all \
                   --track-loss release --track-min-ncc "$MIN_NCC"
      for r in none oracle oracle-all-hold oracle-all-release; do
        add_csv "$t/default_${k}_${r}_s$s"
      done
    done
  done
  if [ ${#csvs[@]} -eq 0 ]; then echo "track_loss: no $t model trained yet"; continue; fi
  "$DPGA" eval --report "${csvs[@]}" --out "docs/results/${t}_track_loss"
done
