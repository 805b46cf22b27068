#!/usr/bin/env bash
# Reproducibility across machines (issue 5, acceptance 6 beyond one machine): Table I's Ring
# DP-GA default seeds (SEEDS_REPRO, "1 2"; seed 0 is session 6's model, made by
# ring_label_coverage.sh) trained again from the recipe in DPGA_RUNS (`DPGA_RUNS=runs/repro
# TRAIN_JOBS=2 TRAIN_ONLY="ring:default:1 ring:default:2" table1.sh`; its data/ may link to
# runs/table1/data), quantized, and their rollouts compared with Table I's kept ones
# (docs/results/evals/ring/), rollout for rollout, all four rows: the float checkpoint without
# and with correction (10 rollouts per condition, evaluated here) and the target without and
# with (the first 10 per condition of paired.sh's ROLLOUTS=50 evaluations, run first:
# `ROLLOUTS=50 TASKS=ring VARIANTS=default SEEDS="1 2" paired.sh`; rollout i keeps its world and
# seeds whatever ROLLOUTS is).
# -> a line per evaluation from same_rollouts.py; fails if any rollout differs.
source "$(dirname "$0")/common.sh"
build
rc=0
for s in ${SEEDS_REPRO:-1 2}; do
  for c in none oracle; do
    scripts/experiments/same_rollouts.py "$STORE/ring/default_target_${c}_s$s.csv" \
      "$RUNS/eval/paired/ring/default_target_${c}_s${s}_n50/rollouts.csv" || rc=1
  done
  for c in none oracle; do
    correction_args ring "$c"
    o="$RUNS/reproduce/default_float_${c}_s$s"  # outside eval/: not kept in the store
    ROLLOUTS=10 evaluate_model "$o" "$RUNS/ring/default_s$s/final.ckpt" ring "$c" "${sel[@]}"
    scripts/experiments/same_rollouts.py "$STORE/ring/default_float_${c}_s$s.csv" "$o/rollouts.csv" || rc=1
  done
done
exit $rc
