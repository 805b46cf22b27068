#!/usr/bin/env bash
# Ring ablations and marker baselines: no-routing, no-attn-sup (with and without correction),
# MOP-Box / MOP-Point (the markers are drawn at the corrected + tracked keypoints).
source "$(dirname "$0")/common.sh"
build
t=ring
dataset $t
for s in $SEEDS; do for v in default no-routing no-attn-sup mop-box mop-point; do train $t $v "$s"; done; done
for v in default no-routing no-attn-sup; do
  for c in none oracle; do evaluate "ablations/${v}_$c" $t ckpt $v $c; done
done
for v in mop-box mop-point; do evaluate "ablations/${v}_oracle" $t ckpt $v oracle --label MOP; done
"$DPGA" eval --report "$RUNS"/eval/ablations/*/rollouts.csv --out docs/results/ring_ablations
