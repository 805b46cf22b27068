#!/usr/bin/env bash
# Quantization quality per variant (docs/quantization.md §3 "Per variant", issue 4 acceptance 3):
# short m7 trainings of every variant on the shipped model's 30 Ring demonstrations, each
# quantized with the int8 U-Net (measured per-tensor int16 choice, with the sensitivity table) and
# with the int16 U-Net -> docs/results/quant_variants/VARIANT_{int8,s16}.txt. The dp run is the one
# of ring_dp_seed0.sh (6000 steps). Resumable.
source "$(dirname "$0")/common.sh"
build
DATA="$RUNS/ring30.h5"
[ -f "$DATA" ] || { "$DPGA" record --task ring --condition demo --episodes 30 --seed 0 --out "$DATA" &&
                    "$DPGA" annotate "$DATA" --oracle --drift-radius 0 --reacquire-ncc 0; }
OUT=docs/results/quant_variants
mkdir -p "$OUT"
for vs in "coord 1500" "no-routing 1000" "no-attn-sup 1000" "mop-box 1000" "mop-point 1000" "dp 6000"; do
  set -- $vs
  d="$RUNS/m7-$1"
  [ -f "$d/final.ckpt" ] || "$DPGA" train --config "$CONFIG" --variant "$1" --data "$DATA" --out "$d" --steps "$2" \
                              --val-every 0 --threads 1 --quiet $([ -f "$d/last.ckpt" ] && echo --resume)
  [ -f "$OUT/$1_int8.txt" ] || "$DPGA" quantize --ckpt "$d/final.ckpt" --data "$DATA" --out "$d/model.dpga" \
                                 --calib 160 --heldout 64 --sensitivity 32 | tr '\r' '\n' | grep -v '^quantize \[' > "$OUT/$1_int8.txt"
  [ -f "$OUT/$1_s16.txt" ] || "$DPGA" quantize --ckpt "$d/final.ckpt" --data "$DATA" --out "$d/model_s16.dpga" \
                                --calib 160 --heldout 64 --unet-int16 | tr '\r' '\n' | grep -v '^quantize \[' > "$OUT/$1_s16.txt"
done
[ -f "$OUT/default_shipped_s16.txt" ] || "$DPGA" quantize --ckpt models/m7_ring.ckpt --data "$DATA" \
    --out "$RUNS/m7_ring_s16.dpga" --calib 160 --heldout 64 --unet-int16 | tr '\r' '\n' | grep -v '^quantize \[' > "$OUT/default_shipped_s16.txt"
