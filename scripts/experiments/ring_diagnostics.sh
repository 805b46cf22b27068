#!/usr/bin/env bash
# Why first-frame correction does not raise the shipped model's success (docs/results/sim.md
# "Diagnostics"): models/m7_ring.ckpt (float), the paper's four conditions and the demo
# positions, ROLLOUTS per condition (default 30), without and with oracle correction; the
# per-rollout diagnostics (subgoal, keypoint errors, successes by world position) and one trace
# per condition -> docs/results/ring_diagnostics/. Success columns repeat ring_shipped's rows.
source "$(dirname "$0")/common.sh"
build
ROLLOUTS=${DPGA_SHIPPED_ROLLOUTS:-30}
E="$RUNS/eval_diagnostics"
for c in none oracle; do
  for conds in id,pos-ood,app-ood,pos-app-ood demo; do
    d="$E/${c}_${conds%%,*}"
    [ -f "$d/rollouts.csv" ] || "$DPGA" eval --policy models/m7_ring.ckpt --task ring --conditions "$conds" \
                                  --rollouts "$ROLLOUTS" --seed 0 --threads "$THREADS" --correct "$c" --out "$d" \
                                  --trace "$d/trace" --quiet
  done
done
"$DPGA" eval --report "$E"/*/rollouts.csv --out docs/results/ring_diagnostics
mkdir -p docs/results/ring_diagnostics/trace
cp "$E"/{none,oracle}_id/trace/ring_p0_{id,pos-ood}_*.csv docs/results/ring_diagnostics/trace/
# Offline: the same model on fresh expert demonstrations at the ID and Pos-OOD positions, with its
# own keypoints and through the override path at the annotated (= corrected) keypoints.
for c in id pos-ood; do
  f="$RUNS/ring_${c}20.h5"
  [ -f "$f" ] || { "$DPGA" record --task ring --condition "$c" --episodes 20 --seed 100 --out "$f" &&
                   "$DPGA" annotate "$f" --oracle --drift-radius 0 --reacquire-ncc 0; }
  for o in "" --override-annotated; do
    "$DPGA" offline-eval --ckpt models/m7_ring.ckpt --data "$f" --episodes $(seq -s' ' 0 19) --stride 4 \
      --threads 1 --quiet --json $o > "docs/results/ring_diagnostics/offline_${c}${o:+_override}.json"
  done
done
