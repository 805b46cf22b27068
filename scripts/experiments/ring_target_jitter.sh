#!/usr/bin/env bash
# Task-design test (docs/results/sim.md "Diagnostics"): the shipped recipe (30 Ring demos at the
# two demo positions, m7 DP-GA default, 8000 steps, seed 0) with the pole placed uniformly within
# +-JITTER m of each demo position (`dpga record --target-jitter`), evaluated like the shipped
# model (float, none / oracle, ROLLOUTS per condition, evaluation seed 0) and compared by world
# position (diagnostics.md) -> docs/results/ring_target_jitter/.
source "$(dirname "$0")/common.sh"
build
JITTER=${JITTER:-0.03}
ROLLOUTS=${DPGA_SHIPPED_ROLLOUTS:-30}
DATA="$RUNS/ring30_j${JITTER#0.0}.h5"
[ -f "$DATA" ] || { "$DPGA" record --task ring --condition demo --episodes 30 --seed 0 --target-jitter "$JITTER" \
                      --out "$DATA.raw.h5" &&
                    "$DPGA" annotate "$DATA.raw.h5" --oracle --drift-radius 0 --reacquire-ncc 0 --out "$DATA" &&
                    rm -f "$DATA.raw.h5"; }
D="$RUNS/ring_j${JITTER#0.0}/default_s0"
[ -f "$D/final.ckpt" ] || "$DPGA" train --config "$CONFIG" --variant default --data "$DATA" --out "$D" --steps 8000 \
                            --seed 0 --threads 1 --checkpoint-every 500 --val-interval 0 \
                            $([ -f "$D/last.ckpt" ] && echo --resume)
[ -f "$D/model.dpga" ] || "$DPGA" quantize --ckpt "$D/final.ckpt" --data "$DATA" --out "$D/model.dpga" \
                            --calib 160 --heldout 64
E="$RUNS/eval_target_jitter"
for kind in ckpt dpga; do
  for c in none oracle; do
    m="$D/final.ckpt"; [ $kind = dpga ] && m="$D/model.dpga"
    [ -f "$E/${kind}_$c/rollouts.csv" ] || "$DPGA" eval --policy "$m" --task ring --rollouts "$ROLLOUTS" --seed 0 \
                                            --threads "$THREADS" --correct "$c" --out "$E/${kind}_$c" --quiet
  done
done
"$DPGA" eval --report "$E"/*/rollouts.csv --out docs/results/ring_target_jitter
# Session 5's partial evaluation (docs/results/ring_target_jitter_partial/; float only, ID and
# Pos-OOD), made before the full run above existed:
#   for c in none oracle; do "$DPGA" eval --policy "$D/final.ckpt" --task ring --conditions id,pos-ood \
#     --rollouts 30 --seed 0 --threads 2 --correct $c --out "$RUNS/eval_target_jitter_partial/ckpt_$c" --quiet; done
#   "$DPGA" quantize --ckpt "$D/final.ckpt" --data "$DATA" --out "$D/model.dpga" --calib 160 --heldout 64
#   (the same loop with --policy "$D/model.dpga" --out "$RUNS/eval_target_jitter_partial/dpga_$c")
#   int16 U-Net: quantize ... --unet-int16 --out "$D/model_s16.dpga", the loop with
#   --policy "$D/model_s16.dpga" --out "$RUNS/eval_target_jitter_s16/dpga_$c", and
#   "$DPGA" eval --report "$RUNS"/eval_target_jitter_partial/ckpt_*/rollouts.csv \
#     "$RUNS"/eval_target_jitter_s16/*/rollouts.csv --out docs/results/ring_target_jitter_partial/int16_unet
#   "$DPGA" eval --report "$RUNS"/eval_target_jitter_partial/*/rollouts.csv --out docs/results/ring_target_jitter_partial
# Session 6 added the appearance conditions of the float model (docs/results/sim.md "Label coverage"):
#   for c in none oracle; do "$DPGA" eval --policy "$D/final.ckpt" --task ring --conditions app-ood,pos-app-ood \
#     --rollouts 30 --seed 0 --threads 2 --correct $c --out "$RUNS/eval_target_jitter_app/ckpt_$c" --quiet; done
#   "$DPGA" eval --report "$RUNS"/eval_target_jitter_app/*/rollouts.csv "$RUNS"/eval_target_jitter_partial/ckpt_*/rollouts.csv \
#     --out docs/results/ring_target_jitter_float
