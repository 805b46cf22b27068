#!/usr/bin/env bash
# Why the target (int8) model beats its own float checkpoint in Ring ID without correction
# (docs/results/sim.md "Table I, Ring"): the Table I models (DPGA_RUNS=runs/table1, table1.sh),
# ID only, no correction, ROLLOUTS (10) per seed:
#   float with less sampler noise (DDIM eta 0.5 and 0; the models' eta is 1) - does a quieter
#   sampler do what the target does?
#   float and target at another evaluation seed (1) - is the gap a property of seed 0's worlds?
# -> docs/results/ring_target_vs_float/ (with Table I's ID rows of the same models beside them).
source "$(dirname "$0")/common.sh"
build
E="$RUNS/eval_target_vs_float"
for s in ${STUDY_SEEDS:-0 1}; do  # the Table I seeds trained in session 7
  ck="$RUNS/ring/default_s$s/final.ckpt" tg=$(blob ring default "$s")
  for eta in 0.5 0; do
    evaluate_model "$E/float_eta${eta}_s$s" "$ck" ring none --conditions id --ddim-eta "$eta" --label "DP-GA eta $eta"
  done
  [ -f "$E/float_seed1_s$s/rollouts.csv" ] || "$DPGA" eval --policy "$ck" --task ring --conditions id --rollouts "$ROLLOUTS" \
    --seed 1 --threads "$THREADS" --correct none --label "DP-GA eval seed 1" --out "$E/float_seed1_s$s" --quiet
  [ -f "$E/target_seed1_s$s/rollouts.csv" ] || "$DPGA" eval --policy "$tg" --task ring --conditions id --rollouts "$ROLLOUTS" \
    --seed 1 --threads "$THREADS" --correct none --label "DP-GA eval seed 1" --out "$E/target_seed1_s$s" --quiet
done
"$DPGA" eval --report "$E"/*/rollouts.csv "$RUNS"/eval/ring/default_*_none_s[01]/rollouts.csv --out docs/results/ring_target_vs_float
