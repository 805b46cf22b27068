#!/usr/bin/env bash
# Acceptance 3 of issue 5 (the target's success within 5 points of the float policy's per
# condition, on the same seeds and positions), with paired rollouts: each Table I float checkpoint
# (DPGA_RUNS=runs/table1, table1.sh) is evaluated again with `--sampler-noise target`, on the same
# worlds, env seeds and now also the same sampler noise as its .dpga, so every float rollout has a
# target twin and the difference is measured without the draw-to-draw noise of two independent
# samples (docs/results/sim.md "Target vs float, paired").
# VARIANTS (default coord), SEEDS; ROLLOUTS = 10 pairs with Table I's target rows, any other
# count evaluates the target again beside the float.
# -> docs/results/ring_paired/VARIANT/paired.md
source "$(dirname "$0")/common.sh"
build
E="$RUNS/eval_paired/ring"
for v in ${VARIANTS:-default coord}; do
  pairs=()
  for s in $SEEDS; do
    ck="$RUNS/ring/${v}_s$s/final.ckpt"
    [ -f "$ck" ] || continue
    quantize ring "$v" "$s"
    for c in none oracle; do
      sel=(); if [ "$c" = oracle ]; then sel=(--override "$(correct_keypoints ring)"); fi
      evaluate_model "$E/${v}_float_${c}_s$s" "$ck" ring "$c" "${sel[@]}" --sampler-noise target --label "DP-GA paired"
      if [ "$ROLLOUTS" = 10 ]; then
        tg="$RUNS/eval/ring/${v}_target_${c}_s$s"
        evaluate_one "ring/${v}_target_${c}_s$s" ring dpga "$v" "$s" "$c" "${sel[@]}"  # Table I's (reused)
      else
        tg="$E/${v}_target_${c}_s$s"
        evaluate_model "$tg" "$(blob ring "$v" "$s")" ring "$c" "${sel[@]}" --label "DP-GA paired"
      fi
      pairs+=("$E/${v}_float_${c}_s$s/rollouts.csv:$tg/rollouts.csv")
    done
  done
  if [ ${#pairs[@]} -eq 0 ]; then echo "ring_paired: no $v checkpoints yet"; continue; fi
  "$DPGA" eval --paired "${pairs[@]}" --out "docs/results/ring_paired/$v"
done
