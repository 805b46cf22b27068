#!/usr/bin/env bash
# Randomized routing per keypoint instead of per observation-frame slot (docs/training.md, step 4;
# docs/results/sim.md "Routing per keypoint"). A rollout corrected at both Ring keypoints feeds the
# override path in every slot of the window, an input the default draw (`slot`) shows in 1/16 of
# the training samples; `--routing-per keypoint` shows it in 1/4. The question: does that remove
# the ID success the correction has cost in every full-label comparison (session 6)?
# Same data, command and seed as the label-coverage j3_full model (ring_label_coverage.sh, whose
# rows are reported beside it), only --routing-per keypoint; float, the four conditions, ROLLOUTS
# (30) per condition, without / with oracle correction; then int8 through the target library.
# Needs DPGA_RUNS with data/ring.h5 (table1.sh's Ring dataset) -> docs/results/ring_routing_per_keypoint/.
source "$(dirname "$0")/common.sh"
build
ROLLOUTS=${DPGA_SHIPPED_ROLLOUTS:-30}
DATA="$RUNS/data/ring.h5"
dataset ring
D="$RUNS/ring_routing_per_keypoint/default_s0"
[ -f "$D/final.ckpt" ] || "$DPGA" train --config "$CONFIG" --variant default --data "$DATA" --out "$D" --steps 6000 \
                            --seed 0 --threads "${TRAIN_THREADS:-1}" --checkpoint-every 500 --val-interval 0 \
                            --routing-per keypoint $([ -f "$D/last.ckpt" ] && echo --resume)
E="$RUNS/eval_routing_per_keypoint" L="DP-GA routing per keypoint"
for c in none oracle; do evaluate_model "$E/ckpt_$c" "$D/final.ckpt" ring "$c" --label "$L"; done
[ -f "$D/model.dpga" ] || "$DPGA" quantize --ckpt "$D/final.ckpt" --data "$DATA" --out "$D/model.dpga" --calib 160 --heldout 64
for c in none oracle; do evaluate_model "$E/dpga_$c" "$D/model.dpga" ring "$c" --label "$L"; done
# Beside it: the slot-routed model of the same recipe (label coverage, j3_full: float and target).
"$DPGA" eval --report "$E"/*/rollouts.csv docs/results/ring_label_coverage/rollouts.csv \
  --out docs/results/ring_routing_per_keypoint
