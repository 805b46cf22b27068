#!/usr/bin/env bash
# Acceptance 3 of issue 5 (the target's success within 5 points of the float policy's per
# condition, on the same seeds and positions), with paired rollouts: each Table I float checkpoint
# (DPGA_RUNS=runs/table1, table1.sh) is evaluated again with `--sampler-noise target`, on the same
# worlds, env seeds and now also the same sampler noise as its .dpga, so every float rollout has a
# target twin and the difference is measured without the draw-to-draw noise of two independent
# samples (docs/results/sim.md "Target vs float, paired").
# TASKS (ring cable particle), VARIANTS (default coord dp; dp without correction), SEEDS;
# ROLLOUTS = 10 pairs with Table I's target rows; any other count N evaluates the target again
# beside the float, in folders and a report of their own (..._sSEED_nN, TASK_paired_nN/), so a
# larger study never meets the 10-rollout one's stamps. The float evaluations are kept like
# Table I's (eval/paired/TASK, common.sh STORE), so a task's pairs pool the seeds of several sessions; a seed whose model is gone and
# whose paired evaluation was not kept is left out.
# UNET_INT16=1 pairs the same float rollouts with the int16-U-Net blob of every variant instead
# (common.sh `blob`; DP's is int16 anyway): target folders and report get a suffix _s16.
# EVAL_SEEDS (0): evaluation seeds (other worlds' noise, env seeds and sampler noise: fresh
# pairs), each an evaluation of its own (folders ..._eK for K other than 0) and all pooled in
# the report, so a study grows by evaluation seed, session by session, through the kept copies.
# -> docs/results/TASK_paired/VARIANT/paired.md (ROLLOUTS=N other than 10: TASK_paired_nN/;
#    UNET_INT16=1: TASK_paired[_nN]_s16/; EVAL_SEEDS other than 0: ..._eA-B-C/); with more than
#    one seed in SEEDS also each seed's own, VARIANT/seed_SEED/paired.md
source "$(dirname "$0")/common.sh"
build
n=""; [ "$ROLLOUTS" = 10 ] || n="_n$ROLLOUTS"
nseeds=$(echo $SEEDS | wc -w)
q=""; [ -z "${UNET_INT16:-}" ] || q="_s16"
evs=${EVAL_SEEDS:-0}
r=""; [ "$evs" = 0 ] || r="_e$(echo $evs | tr ' ' '-')"
for t in ${TASKS:-ring cable particle}; do
  for v in ${VARIANTS:-default coord dp}; do
    pairs=()
    for s in $SEEDS; do
      seed_pairs=()
      ck="$RUNS/$t/${v}_s$s/final.ckpt"
      if [ -f "$ck" ]; then quantize "$t" "$v" "$s"; fi
      for e in $evs; do
        x=""; [ "$e" = 0 ] || x="_e$e"
        for c in $(corrections "$v"); do
          correction_args "$t" "$c"
          fl="paired/$t/${v}_float_${c}_s$s$n$x"
          EVAL_SEED=$e evaluate_one "$fl" "$t" ckpt "$v" "$s" "$c" "${sel[@]}" --sampler-noise target --label paired
          if [ "$ROLLOUTS$q$x" = 10 ]; then
            tg="$t/${v}_target_${c}_s$s"  # Table I's (reused)
            evaluate_one "$tg" "$t" dpga "$v" "$s" "$c" "${sel[@]}"
          else
            tg="paired/$t/${v}_target_${c}_s$s$n$q$x"
            EVAL_SEED=$e evaluate_one "$tg" "$t" dpga "$v" "$s" "$c" "${sel[@]}" --label paired
          fi
          if [ -f "$RUNS/eval/$fl/rollouts.csv" ] && [ -f "$RUNS/eval/$tg/rollouts.csv" ]; then
            seed_pairs+=("$RUNS/eval/$fl/rollouts.csv:$RUNS/eval/$tg/rollouts.csv")
          fi
        done
      done
      pairs+=("${seed_pairs[@]}")
      # each training seed's own report beside the pooled one (is a gap one blob's?)
      if [ ${#seed_pairs[@]} -gt 0 ] && [ "$nseeds" -gt 1 ]; then
        "$DPGA" eval --paired "${seed_pairs[@]}" --out "docs/results/${t}_paired$n$q$r/$v/seed_$s"
      fi
    done
    if [ ${#pairs[@]} -eq 0 ]; then echo "paired: no $t $v pairs (no checkpoints, no kept evaluations)"; continue; fi
    "$DPGA" eval --paired "${pairs[@]}" --out "docs/results/${t}_paired$n$q$r/$v"
  done
done
