#!/usr/bin/env bash
# Ring ablations and marker baselines (issue 5 acceptance 4; docs/results/sim.md): no-routing and
# no-attn-sup without and with oracle correction, MOP-Box / MOP-Point with it (the markers are
# drawn at the corrected + tracked keypoints), next to DP-GA default, on Table I's Ring recipe
# (common.sh `dataset` / `train`: same data, 6000 steps, SEEDS). Float checkpoints, 10 rollouts
# per condition per seed; each seed's model is evaluated on its own, and the default rows are
# table1.sh's own evaluations (the same folders) when DPGA_RUNS is the same.
# TRAIN_ONLY="VARIANT:SEED ..." trains just those runs and stops (TRAIN_JOBS, 2, side by side);
# EVAL_ONLY=1 skips the runs not trained here: a table of the seeds so far (a model trained on an
# earlier machine counts with its kept evaluations, common.sh STORE).
source "$(dirname "$0")/common.sh"
build
t=ring
dataset $t
if [ -n "${TRAIN_ONLY:-}" ]; then
  train_runs "$(for r in $TRAIN_ONLY; do printf 'ring:%s ' "$r"; done)"
  exit 0
fi
csvs=()
for v in ${VARIANTS:-default no-routing no-attn-sup mop-box mop-point}; do
  for s in $SEEDS; do
    if [ -z "${EVAL_ONLY:-}" ] || [ -f "$RUNS/$t/${v}_s$s/final.ckpt" ]; then train $t "$v" "$s"; fi
    for c in $(corrections "$v"); do
      correction_args "$t" "$c"
      evaluate_one "$t/${v}_float_${c}_s$s" $t ckpt "$v" "$s" "$c" "${sel[@]}"
      add_csv "$t/${v}_float_${c}_s$s"
    done
  done
done
if [ ${#csvs[@]} -eq 0 ]; then echo "ablations: nothing trained yet"; exit 0; fi
"$DPGA" eval --report "${csvs[@]}" --out docs/results/ring_ablations
