#!/usr/bin/env bash
# Labels through the whole episode (docs/results/sim.md "Label coverage"). The target-jitter
# recipe's annotation (`--drift-radius 0 --reacquire-ncc 0`, occlusion check on) loses the ring's
# label once the ring is carried, so training never routes the override path there, while a
# corrected rollout overrides it to the end. Here the same 30 demonstrations are annotated with
# the occlusion check off too (`--min-ncc 0`: labels in every frame, as the target's tracker runs
# at rollout), and a second set adds the expert's grasp jitter (`--grasp-jitter 40`). m7 DP-GA
# default, seed 0, 6000 steps, 1 thread; float, the four conditions, ROLLOUTS (30) per condition,
# without / with oracle correction, and with `--track truth` (ID, Pos-OOD); then quantized (int8)
# and run through the target library, without / with correction
# -> docs/results/ring_label_coverage/.
# Session 6's j3_full model ran steps 0-3000 at --threads 1 and was resumed at --threads 2 for the
# rest (a thread count changes the float summation order, not the recipe); the g40 model stopped
# at step 3000 and resumes here.
source "$(dirname "$0")/common.sh"
build
ROLLOUTS=${DPGA_SHIPPED_ROLLOUTS:-30}
STEPS=${COVERAGE_STEPS:-6000}
for name in j3_full g40; do
  DATA="$RUNS/ring30_j3_full.h5"
  if [ "$name" = g40 ]; then DATA="$RUNS/ring30_j3_g40.h5"; fi
  extra=""
  if [ "$name" = g40 ]; then extra="--grasp-jitter 40"; fi
  # Recorded to a raw file first: an interrupted annotation leaves no unlabelled $DATA behind.
  [ -f "$DATA" ] || { "$DPGA" record --task ring --condition demo --episodes 30 --seed 0 --target-jitter 0.03 $extra \
                        --out "$DATA.raw.h5" &&
                      "$DPGA" annotate "$DATA.raw.h5" --oracle --min-ncc 0 --drift-radius 0 --reacquire-ncc 0 \
                        --out "$DATA" && rm -f "$DATA.raw.h5"; }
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
  # The same model through the target library (int8, the shipped quantization settings).
  [ -f "$D/model.dpga" ] || "$DPGA" quantize --ckpt "$D/final.ckpt" --data "$DATA" --out "$D/model.dpga" \
                              --calib 160 --heldout 64
  for c in none oracle; do
    [ -f "$E/dpga_$c/rollouts.csv" ] || "$DPGA" eval --policy "$D/model.dpga" --task ring --rollouts "$ROLLOUTS" --seed 0 \
                                          --threads "$THREADS" --correct "$c" --label "DP-GA $name" \
                                          --out "$E/dpga_$c" --quiet
  done
  [ -f "$E/ckpt_truth/rollouts.csv" ] || "$DPGA" eval --policy "$D/final.ckpt" --task ring --conditions id,pos-ood \
                                           --rollouts "$ROLLOUTS" --seed 0 --threads "$THREADS" --correct oracle \
                                           --track truth --label "DP-GA $name truth" --out "$E/ckpt_truth" --quiet
done
"$DPGA" eval --report "$RUNS"/eval_label_coverage/*/*/rollouts.csv --out docs/results/ring_label_coverage
