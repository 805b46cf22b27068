#!/usr/bin/env bash
# Table I (docs/results/sim.md): per task, DP-GA default and coord (float and quantized through
# the target library, without / with oracle first-frame correction), DP (float and target) and
# ACT (float only: a float baseline, common.sh `model_kinds`);
# SEEDS (0 1 2) training seeds x ROLLOUTS (10) rollouts per condition, m7, STEPS (6000) steps.
# TASKS="ring cable particle", VARIANTS="default coord dp act" by default; the datasets' recipes are in
# common.sh `dataset`. Each seed's model is evaluated on its own (eval/TASK/ROW_sSEED), and the
# report pools exactly the rows of this call's TASKS x VARIANTS x SEEDS; EVAL_ONLY=1 skips the
# runs not trained here (no final.ckpt) instead of training them: a table of the seeds so far,
# where a model trained on an earlier machine counts with its kept evaluations (common.sh STORE).
# TRAIN_ONLY="TASK:VARIANT:SEED ..." trains just those runs and stops (TRAIN_JOBS, 2, side by
# side: common.sh `train_runs`).
# Every step skips what exists, so the script resumes after an interruption.
source "$(dirname "$0")/common.sh"
build
if [ -n "${TRAIN_ONLY:-}" ]; then
  train_runs "$TRAIN_ONLY"
  exit 0
fi
for t in ${TASKS:-ring cable particle}; do
  dataset "$t"
  csvs=()  # the rows of this run only (not whatever else lies in eval/TASK)
  for v in ${VARIANTS:-default coord dp act}; do
    for s in $SEEDS; do
      if [ -z "${EVAL_ONLY:-}" ] || [ -f "$RUNS/$t/${v}_s$s/final.ckpt" ]; then
        train "$t" "$v" "$s"
        quantize "$t" "$v" "$s"
      fi
      for c in $(corrections "$v"); do
        correction_args "$t" "$c"
        for k in $(model_kinds "$v"); do
          kind=ckpt; [ $k = target ] && kind=dpga
          evaluate_one "$t/${v}_${k}_${c}_s$s" "$t" $kind "$v" "$s" "$c" "${sel[@]}"
          add_csv "$t/${v}_${k}_${c}_s$s"
        done
      done
    done
  done
  if [ ${#csvs[@]} -eq 0 ]; then echo "table1: nothing trained yet for $t"; continue; fi
  "$DPGA" eval --report "${csvs[@]}" --out "docs/results/$t"
done
