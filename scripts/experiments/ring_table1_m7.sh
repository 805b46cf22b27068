#!/usr/bin/env bash
# Table I, Ring, m7 (docs/results/sim.md "Table I, Ring"): DP-GA default over 3 training seeds,
# float and through the target library, without / with oracle first-frame correction, and the DP
# baseline, ROLLOUTS per condition per seed (default 10, the paper's protocol).
#   seed 0 = the shipped models/m7_ring.ckpt / .dpga (their commands: models/README.md);
#   seeds 1, 2 = the same recipe (the same 30 demonstrations, 8000 steps, int8 quantization with
#   --calib 160 --heldout 64), trained here at --threads 1 (the shipped run used 2 threads; a
#   thread count changes the float summation order, not the recipe);
#   DP = m7 dp, 6000 steps, int16 U-Net (ring_dp_seed0.sh's recipe), for DP_SEEDS (default "0").
# Every step skips what exists, so the script resumes after an interruption. Its runs live in
# $RUNS/ring_m7/ (session 4 wrote them to $RUNS/ring/, where table1.sh now keeps its own).
source "$(dirname "$0")/common.sh"
build
ROLLOUTS=${ROLLOUTS:-10}
DP_SEEDS=${DP_SEEDS:-0}
DATA="$RUNS/ring30.h5"
[ -f "$DATA" ] || { "$DPGA" record --task ring --condition demo --episodes 30 --seed 0 --out "$DATA" &&
                    "$DPGA" annotate "$DATA" --oracle --drift-radius 0 --reacquire-ncc 0; }
resume() { [ -f "$1/last.ckpt" ] && echo --resume; true; }
ckpts=(models/m7_ring.ckpt) blobs=(models/m7_ring.dpga)
for s in 1 2; do
  D="$RUNS/ring_m7/default_s$s"
  [ -f "$D/final.ckpt" ] || "$DPGA" train --config "$CONFIG" --variant default --data "$DATA" --out "$D" --steps 8000 \
                              --seed "$s" --threads 1 --checkpoint-every 500 --val-interval 0 $(resume "$D")
  [ -f "$D/model.dpga" ] || "$DPGA" quantize --ckpt "$D/final.ckpt" --data "$DATA" --out "$D/model.dpga" \
                              --calib 160 --heldout 64
  ckpts+=("$D/final.ckpt") blobs+=("$D/model.dpga")
done
dp_ckpts=() dp_blobs=()
for s in $DP_SEEDS; do
  D="$RUNS/ring_m7/dp_s$s"
  [ -f "$D/final.ckpt" ] || "$DPGA" train --config "$CONFIG" --variant dp --data "$DATA" --out "$D" --steps 6000 \
                              --seed "$s" --threads 1 --val-interval 0 $(resume "$D")
  [ -f "$D/model_s16.dpga" ] || "$DPGA" quantize --ckpt "$D/final.ckpt" --data "$DATA" --out "$D/model_s16.dpga" \
                                  --calib 160 --heldout 64 --unet-int16
  dp_ckpts+=("$D/final.ckpt") dp_blobs+=("$D/model_s16.dpga")
done
E="$RUNS/eval_table1"
run_eval() {  # NAME CORRECTION MODELS... [-- extra args]
  local name=$1 corr=$2; shift 2
  [ -f "$E/$name/rollouts.csv" ] || "$DPGA" eval --policy "$@" --task ring --rollouts "$ROLLOUTS" --threads "$THREADS" \
                                      --correct "$corr" --out "$E/$name" --quiet
}
for c in none oracle; do
  run_eval "default_float_$c" "$c" "${ckpts[@]}"
  run_eval "default_target_$c" "$c" "${blobs[@]}"
done
run_eval dp_float none "${dp_ckpts[@]}" --label DP
run_eval dp_target none "${dp_blobs[@]}" --label DP
"$DPGA" eval --report "$E"/default_*/rollouts.csv "$E"/dp_*/rollouts.csv --out docs/results/ring_table1_m7
