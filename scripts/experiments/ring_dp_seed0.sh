#!/usr/bin/env bash
# The DP baseline next to the shipped DP-GA (one training seed, seed 0) on Ring: m7 dp trained on
# the same 30 demonstrations as models/m7_ring.ckpt (all of them, 6000 steps), quantized with the
# int16 U-Net (its int8 U-Net misses the 0.03 action goal, docs/quantization.md §3), evaluated
# float and through the target library without correction, ROLLOUTS per condition (default 30),
# reported together with the shipped model's rollouts (shipped_model.sh) -> docs/results/ring_seed0/.
source "$(dirname "$0")/common.sh"
build
ROLLOUTS=${DPGA_SHIPPED_ROLLOUTS:-30}
DATA="$RUNS/ring30.h5"
[ -f "$DATA" ] || { "$DPGA" record --task ring --condition demo --episodes 30 --seed 0 --out "$DATA" &&
                    "$DPGA" annotate "$DATA" --oracle --drift-radius 0 --reacquire-ncc 0; }
D="$RUNS/m7-dp"
[ -f "$D/final.ckpt" ] || "$DPGA" train --config "$CONFIG" --variant dp --data "$DATA" --out "$D" --steps 6000 \
                            --val-every 0 --threads 1 $([ -f "$D/last.ckpt" ] && echo --resume)
[ -f "$D/model_s16.dpga" ] || "$DPGA" quantize --ckpt "$D/final.ckpt" --data "$DATA" --out "$D/model_s16.dpga" \
                                --calib 160 --heldout 64 --unet-int16
mkdir -p "$RUNS/eval_dp"
for kind in float target; do
  model="$D/final.ckpt"; [ $kind = target ] && model="$D/model_s16.dpga"
  d="$RUNS/eval_dp/$kind"
  [ -f "$d/rollouts.csv" ] || "$DPGA" eval --policy "$model" --task ring --rollouts "$ROLLOUTS" --threads "$THREADS" \
                                --correct none --label DP --out "$d" --quiet
done
# The shipped model's rows: docs/results/ring_shipped/rollouts.csv (made by shipped_model.sh).
"$DPGA" eval --report docs/results/ring_shipped/rollouts.csv "$RUNS"/eval_dp/*/rollouts.csv --out docs/results/ring_seed0
