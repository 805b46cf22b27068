#!/usr/bin/env bash
# Post hoc, from kept evaluations only (session 21): the Cable coord blobs that
# docs/quantization.md's rule would ship -- seed 1's int8 blob (held-out action RMS 0.0265, meets
# 0.03) and seed 2's int16-U-Net blob (its int8 one misses: 0.0666) -- paired with the 1000-pair
# study's float rollouts (evaluation seeds 0-9; paired.sh wrote them to the store).
# -> docs/results/cable_paired_n50_rule_e0-1-2-3-4-5-6-7-8-9/coord/paired.md
source "$(dirname "$0")/common.sh"
build
kept="$STORE/paired/cable"
pairs=()
for e in "" _e1 _e2 _e3 _e4 _e5 _e6 _e7 _e8 _e9; do
  for c in none oracle; do
    pairs+=("$kept/coord_float_${c}_s1_n50$e.csv:$kept/coord_target_${c}_s1_n50$e.csv"
            "$kept/coord_float_${c}_s2_n50$e.csv:$kept/coord_target_${c}_s2_n50_s16$e.csv")
  done
done
"$DPGA" eval --paired "${pairs[@]}" --out docs/results/cable_paired_n50_rule_e0-1-2-3-4-5-6-7-8-9/coord
