#!/usr/bin/env bash
# The shipped model (models/m7_ring.ckpt and its quantized models/m7_ring.dpga, one training seed)
# in closed loop on Ring: float and target library, without and with oracle first-frame
# correction, ROLLOUTS per condition (default here 30: one seed x 30 = the paper's n per
# condition) -> docs/results/ring_shipped/ (table.md, success.png, rollouts.csv). Not the
# Table-I protocol (3 seeds, DP baseline): see table1.sh.
source "$(dirname "$0")/common.sh"
build
ROLLOUTS=${DPGA_SHIPPED_ROLLOUTS:-30}
OUT=docs/results/ring_shipped
mkdir -p "$RUNS/eval_shipped"
for kind in ckpt dpga; do
  for c in none oracle; do
    d="$RUNS/eval_shipped/${kind}_$c"
    [ -f "$d/rollouts.csv" ] || "$DPGA" eval --policy "models/m7_ring.$kind" --task ring --rollouts "$ROLLOUTS" \
                                 --threads "$THREADS" --correct "$c" --out "$d" --quiet
  done
done
"$DPGA" eval --report "$RUNS"/eval_shipped/*/rollouts.csv --out "$OUT"
