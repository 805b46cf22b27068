#!/usr/bin/env bash
# Labels through the whole episode (docs/results/sim.md "Label coverage"). The target-jitter
# recipe's annotation (`--drift-radius 0 --reacquire-ncc 0`, occlusion check on) loses the ring's
# label once the ring is carried, so training never routes the override path there, while a
# corrected rollout overrides it to the end. Here the same 30 demonstrations are annotated with
# the occlusion check off too (`--min-ncc 0`: labels in every frame, as the target's tracker runs
# at rollout), and a second set adds the expert's grasp jitter (`--grasp-jitter 40`). m7 DP-GA
# default, seed 0, 6000 steps, 1 thread; float, the four conditions, ROLLOUTS (30) per condition,
# without / with oracle correction, and with `--track truth` (ID, Pos-OOD)
# -> docs/results/ring_label_coverage/.
source "$(dirname "$0")/common.sh"
build
ROLLOUTS=${DPGA_SHIPPED_ROLLOUTS:-30}
STEPS=${COVERAGE_STEPS:-6000}
for name in j3_full g40; do
  DATA="$RUNS/ring30_j3_$([ $name = g40 ] && echo g40 || echo full).h5"
  extra=$([ $name = g40 ] && echo "--grasp-jitter 40")
  [ -f "$DATA" ] || { "$DPGA" record --task ring --condition demo --episodes 30 --seed 0 --target-jitter 0.03 $extra \
                        --out "$DATA" &&
                      "$DPGA" annotate "$DATA" --oracle --min-ncc 0 --drift-radius 0 --reacquire-ncc 0; }
  D="$RUNS/ring_$name/default_s0"
  [ -f "$D/final.ckpt" ] || "$DPGA" train --config "$CONFIG" --variant default --data "$DATA" --out "$D" --steps "$STEPS" \
                              --seed 0 --threads 1 --checkpoint-every 500 --val-interval 0 \
                              $([ -f "$D/last.ckpt" ] && echo --resume)
  E="$RUNS/eval_label_coverage/$name"
  for c in none oracle; do
    [ -f "$E/ckpt_$c/rollouts.csv" ] || "$DPGA" eval --policy "$D/final.ckpt" --task ring --rollouts "$ROLLOUTS" --seed 0 \
                                          --threads "$THREADS" --correct "$c" --label "DP-GA $name" \
                                          --out "$E/ckpt_$c" --quiet
  done
  [ -f "$E/ckpt_truth/rollouts.csv" ] || "$DPGA" eval --policy "$D/final.ckpt" --task ring --conditions id,pos-ood \
                                           --rollouts "$ROLLOUTS" --seed 0 --threads "$THREADS" --correct oracle \
                                           --track truth --label "DP-GA $name truth" --out "$E/ckpt_truth" --quiet
done
"$DPGA" eval --report "$RUNS"/eval_label_coverage/*/ckpt_*/rollouts.csv --out docs/results/ring_label_coverage
