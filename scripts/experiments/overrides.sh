#!/usr/bin/env bash
# Number of overridden keypoints (the paper's appendix study, adapted: one trained keypoint set,
# a varying subset corrected), TASK (ring) and VARIANT (default): none / dynamic only / static
# only / both, float, oracle first-frame clicks (the dynamic ones then tracked, held when lost:
# the library's default), the models of SEEDS, ROLLOUTS per condition per seed. Ring default
# keeps its folder names; any other task or variant gets TASK_VARIANT_ in front (eval/ and
# docs/results/; common.sh `study_names`).
# -> docs/results/ring_overrides/ (Ring default), else docs/results/TASK_VARIANT_overrides/
source "$(dirname "$0")/common.sh"
build
t=${TASK:-ring}
v=${VARIANT:-default}
study_names "$t" "$v"
dataset "$t"
for s in $SEEDS; do train "$t" "$v" "$s"; done
evaluate "${pre}overrides/none" "$t" ckpt "$v" none --label "override none"
evaluate "${pre}overrides/dynamic" "$t" ckpt "$v" oracle --override dynamic --label "override dynamic"
evaluate "${pre}overrides/static" "$t" ckpt "$v" oracle --override static --label "override static"
evaluate "${pre}overrides/both" "$t" ckpt "$v" oracle --override all --label "override both"
"$DPGA" eval --report "$RUNS/eval/${pre}overrides"/*/rollouts.csv --out "${res}overrides"
