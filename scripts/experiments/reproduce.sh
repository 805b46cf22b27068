#!/usr/bin/env bash
# Reproducibility across machines (issue 5, acceptance 6 beyond one machine): Table I models of
# TASK (ring) / VARIANT (default), seeds SEEDS_REPRO ("1 2"), trained again from the recipe in
# DPGA_RUNS (e.g. `DPGA_RUNS=runs/repro TRAIN_JOBS=2 TRAIN_ONLY="ring:default:1 ring:default:2"
# table1.sh`; its data/ may link to runs/table1/data), quantized, and their rollouts compared
# with the kept ones of the sessions that first made them (docs/results/evals/), rollout for
# rollout:
# - Table I's four rows: the float checkpoint without and with correction (10 rollouts per
#   condition, evaluated here) and the target without and with (the first 10 per condition of
#   paired.sh's ROLLOUTS=50 evaluations, run first: `ROLLOUTS=50 TASKS=TASK VARIANTS=VARIANT
#   SEEDS="1 2" paired.sh`; rollout i keeps its world and seeds whatever ROLLOUTS is);
# - the float with the target's sampler noise (paired.sh), where a 10-rollout one is kept: the
#   first 10 of the ROLLOUTS=50 one against it.
# (Ring default seed 0 is session 6's model, made by ring_label_coverage.sh, not by table1.sh.)
# - the retrained blob's checksum against the stamps of every kept evaluation of that seed's
#   target (Table I's and paired.sh's): the same checksum is the same bytes, so the kept target
#   rollouts are this blob's. This holds also when paired.sh restored its ROLLOUTS=50 evaluations
#   with REUSE_KEPT (then the comparisons above are of kept copies; the float rows below are
#   evaluated here in any case).
# -> a line per evaluation from same_rollouts.py and per kept stamp; fails if any rollout or
#    checksum differs.
source "$(dirname "$0")/common.sh"
unset REUSE_KEPT  # the check evaluates the retrained models; a kept copy must not stand in
build
t=${TASK:-ring} v=${VARIANT:-default} rc=0
for s in ${SEEDS_REPRO:-1 2}; do
  kept_blobs_same "$t" "$v" "$s" || rc=1
  for c in $(corrections "$v"); do
    scripts/experiments/same_rollouts.py "$STORE/$t/${v}_target_${c}_s$s.csv" \
      "$RUNS/eval/paired/$t/${v}_target_${c}_s${s}_n50/rollouts.csv" || rc=1
    kept="$STORE/paired/$t/${v}_float_${c}_s$s.csv"
    if [ -f "$kept" ]; then
      scripts/experiments/same_rollouts.py "$kept" "$RUNS/eval/paired/$t/${v}_float_${c}_s${s}_n50/rollouts.csv" || rc=1
    else
      echo "no kept 10-rollout paired float evaluation of $t $v $c seed $s: not compared"
    fi
  done
  for c in $(corrections "$v"); do
    correction_args "$t" "$c"
    o="$RUNS/reproduce/${t}_${v}_float_${c}_s$s"  # outside eval/: not kept in the store
    ROLLOUTS=10 evaluate_model "$o" "$RUNS/$t/${v}_s$s/final.ckpt" "$t" "$c" "${sel[@]}"
    scripts/experiments/same_rollouts.py "$STORE/$t/${v}_float_${c}_s$s.csv" "$o/rollouts.csv" || rc=1
  done
done
exit $rc
