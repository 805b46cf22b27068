#!/usr/bin/env bash
# Number of overridden keypoints on Ring (paper's study): none / dynamic only / static only / both.
source "$(dirname "$0")/common.sh"
build
t=ring
dataset $t
for s in $SEEDS; do train $t default "$s"; done
evaluate "overrides/none" $t ckpt default none --label "override none"
evaluate "overrides/dynamic" $t ckpt default oracle --override dynamic --label "override dynamic"
evaluate "overrides/static" $t ckpt default oracle --override static --label "override static"
evaluate "overrides/both" $t ckpt default oracle --override all --label "override both"
"$DPGA" eval --report "$RUNS"/eval/overrides/*/rollouts.csv --out docs/results/ring_overrides
