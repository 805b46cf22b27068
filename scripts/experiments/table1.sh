#!/usr/bin/env bash
# Table I (docs/results/sim.md): per task, DP-GA default and coord (float and quantized through
# the target library, without / with oracle correction) and DP; 3 training seeds x 10 rollouts
# per condition. TASKS="ring cable particle" by default; SEEDS/STEPS/ROLLOUTS override.
source "$(dirname "$0")/common.sh"
build
for t in ${TASKS:-ring cable particle}; do
  dataset "$t"
  for s in $SEEDS; do
    for v in default coord dp; do train "$t" "$v" "$s"; done
    for v in default coord; do quantize "$t" "$v" "$s"; done
  done
  evaluate "$t/dp" "$t" ckpt dp none --label DP
  for v in default coord; do
    for c in none oracle; do
      evaluate "$t/${v}_float_$c" "$t" ckpt "$v" "$c"
      evaluate "$t/${v}_target_$c" "$t" dpga "$v" "$c"
    done
  done
  "$DPGA" eval --report "$RUNS"/eval/"$t"/*/rollouts.csv --out "docs/results/$t"
done
