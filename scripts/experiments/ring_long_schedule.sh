#!/usr/bin/env bash
# Does a longer schedule raise competence (docs/results/sim.md "Long schedule")? Table I's Ring
# recipe for DP-GA default seed 0, but STEPS (20000) instead of 6000, in its own DPGA_RUNS
# (runs/long; its data/ links to runs/table1/data, so the demonstrations are Table I's), keeping
# the model every KEEP_EVERY (2000) steps. Each kept model and the final one are evaluated like
# Table I's float rows (10 rollouts per condition, evaluation seed 0, without and with oracle
# correction of every keypoint), next to Table I's own 6000-step model of seed 0 (TABLE1_RUNS).
#   DPGA_RUNS=runs/long STEPS=20000 TRAIN_ONLY=1 scripts/experiments/ring_long_schedule.sh  (train / resume)
#   DPGA_RUNS=runs/long STEPS=20000 scripts/experiments/ring_long_schedule.sh               (evaluate what exists)
source "$(dirname "$0")/common.sh"
build
export KEEP_EVERY="${KEEP_EVERY:-2000}"
TABLE1_RUNS="${TABLE1_RUNS:-runs/table1}"
dataset ring
d="$RUNS/ring/default_s0"
if [ -n "${TRAIN_ONLY:-}" ]; then train ring default 0; exit 0; fi
csvs=()
for c in none oracle; do
  t1="$TABLE1_RUNS/eval/ring/default_float_${c}_s0/rollouts.csv"  # Table I: 6000-step schedule
  [ -f "$t1" ] || t1="$STORE/ring/default_float_${c}_s0.csv"        # or its kept copy
  if [ -f "$t1" ]; then csvs+=("$t1"); fi
done
# the kept models here, and those evaluated on an earlier machine (their kept evaluations)
models=$( (ls "$d"/step*.ckpt "$STORE"/ring_long/default_step*_none.csv 2>/dev/null || true) |
         sed -n 's/.*step\([0-9]*\)\(\.ckpt\|_none\.csv\)$/\1/p' | sort -n -u)
if [ -f "$d/final.ckpt" ] || [ -f "$STORE/ring_long/default_stepfinal_none.csv" ]; then models="$models final"; fi
for m in $models; do
  if [ "$m" = final ]; then f="$d/final.ckpt" tag="$STEPS of $STEPS"; else f="$d/step$m.ckpt" tag="$m of $STEPS"; fi
  for c in none oracle; do
    sel=(); if [ "$c" = oracle ]; then sel=(--override all); fi
    out="$RUNS/eval/ring_long/default_step${m}_${c}"
    evaluate_model "$out" "$f" ring "$c" "${sel[@]}" --label "DP-GA $tag"
    add_csv "ring_long/default_step${m}_${c}"
  done
done
if [ ${#csvs[@]} -eq 0 ]; then echo "ring_long_schedule: nothing to report yet"; exit 0; fi
"$DPGA" eval --report "${csvs[@]}" --out docs/results/ring_long_schedule
