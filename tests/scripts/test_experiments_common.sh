#!/usr/bin/env bash
# scripts/experiments/common.sh: `same_run` refuses to reuse an output made with other arguments,
# adopts a folder without a stamp, `model_ids` follows a model's content, `correct_keypoints` picks the corrected rows' keypoints, `blob` a model's .dpga (UNET_INT16: the int16 U-Net's), `corrections` / `model_kinds` a variant's rows (act: float, uncorrected), `study_names` a study's folder names, an evaluation stamps its EVAL_SEED, REUSE_KEPT takes a kept evaluation for a model trained again (also once restored), `kept_blobs_same` compares a retrained blob with the kept stamps, and `train_named` stamps and passes a study's extra arguments;
# an evaluation is kept in STORE, restored from there when its model is gone (only if made with the
# same arguments), and `add_csv` takes the run's CSV, else the kept one, else none; `train_runs`
# trains TRAIN_JOBS side by side and fails when one training fails.
source "$(dirname "$0")/../../scripts/experiments/common.sh"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
fail() { echo "FAIL: $*" >&2; exit 1; }
same_run "$tmp/a" "eval --rollouts 10" || fail "a new folder is not taken"
[ "$(cat "$tmp/a/run.args")" = "eval --rollouts 10" ] || fail "the stamp is not recorded"
same_run "$tmp/a" "eval --rollouts 10" || fail "the same arguments are refused"
if (same_run "$tmp/a" "eval --rollouts 30") 2> "$tmp/err"; then fail "other arguments are accepted"; fi
[ "$(wc -l < "$tmp/err")" = 1 ] && grep -q "^error: .*remove it to redo it" "$tmp/err" || fail "not one error line: $(cat "$tmp/err")"
mkdir -p "$tmp/old" && touch "$tmp/old/rollouts.csv"
same_run "$tmp/old" "eval --rollouts 10" || fail "a folder from before the stamps is refused"
printf 'a' > "$tmp/m" && id_a=$(model_ids "$tmp/m") && printf 'b' > "$tmp/m"
[ "$id_a" != "$(model_ids "$tmp/m")" ] && [ "${id_a#"$tmp/m ("}" != "$id_a" ] || fail "model_ids does not follow the content"
[ "$(correct_keypoints ring)" = all ] && [ "$(correct_keypoints cable)" = static ] &&
  [ "$(correct_keypoints particle)" = static ] || fail "correct_keypoints"
[ "$(corrections act)" = none ] && [ "$(corrections dp)" = none ] && [ "$(corrections default)" = "none oracle" ] ||
  fail "corrections"
[ "$(model_kinds act)" = float ] && [ "$(model_kinds dp)" = "float target" ] || fail "model_kinds"
quantize ring act 0 || fail "quantize act (float only) is not a no-op"
[ "$(blob ring default 0)" = "$RUNS/ring/default_s0/model.dpga" ] && [ "$(blob ring dp 0)" = "$RUNS/ring/dp_s0/model_s16.dpga" ] &&
  [ "$(UNET_INT16=1 blob ring default 0)" = "$RUNS/ring/default_s0/model_s16.dpga" ] || fail "blob"
study_names ring default && [ "$pre|$res" = "|docs/results/ring_" ] || fail "study_names ring default: $pre|$res"
study_names cable coord && [ "$pre|$res" = "cable_coord_|docs/results/cable_coord_" ] || fail "study_names cable coord: $pre|$res"
# train keeps the stamp of the runs made before train_named; a study's extra arguments are
# stamped and passed on (a stand-in binary records its arguments)
RUNS="$tmp/runs" DPGA="$tmp/fake"
printf '#!/bin/sh\necho "$@" > "%s/args"\n' "$tmp" > "$tmp/fake" && chmod +x "$tmp/fake"
base="train --config $CONFIG --variant default --data $RUNS/data/ring.h5 --steps $STEPS --seed 1"
train ring default 1
[ "$(cat "$RUNS/ring/default_s1/run.args")" = "$base" ] || fail "train's stamp changed: $(cat "$RUNS/ring/default_s1/run.args")"
train_named ring default 1 default_kpn2_s1 --keypoint-noise 2
[ "$(cat "$RUNS/ring/default_kpn2_s1/run.args")" = "$base --keypoint-noise 2" ] || fail "extra arguments not stamped"
grep -q -- "--out $RUNS/ring/default_kpn2_s1 .*--keypoint-noise 2\$" "$tmp/args" || fail "extra arguments not passed: $(cat "$tmp/args")"
# the store: a stand-in `dpga eval` writes its arguments as the CSV
STORE="$tmp/store"
printf '#!/bin/sh\nwhile [ "$1" != --out ]; do shift; done\nmkdir -p "$2" && echo "made $RANDOM" > "$2/rollouts.csv"\n' > "$tmp/fake" &&
  chmod +x "$tmp/fake"
mkdir -p "$RUNS/ring/default_s0" && printf 'w' > "$RUNS/ring/default_s0/final.ckpt"
evaluate_one ring/default_float_oracle_s0 ring ckpt default 0 oracle --override all
made=$(cat "$RUNS/eval/ring/default_float_oracle_s0/rollouts.csv")
[ "$(cat "$STORE/ring/default_float_oracle_s0.csv")" = "$made" ] || fail "the evaluation is not kept"
cmp -s "$STORE/ring/default_float_oracle_s0.args" "$RUNS/eval/ring/default_float_oracle_s0/run.args" || fail "its stamp is not kept"
grep -q -- "--seed 0 " "$RUNS/eval/ring/default_float_oracle_s0/run.args" || fail "evaluation seed 0 not stamped"
EVAL_SEED=3 evaluate_one ring/default_float_oracle_s0_e3 ring ckpt default 0 oracle --override all
grep -q -- "--seed 3 " "$RUNS/eval/ring/default_float_oracle_s0_e3/run.args" || fail "EVAL_SEED not stamped"
# a fresh machine: no runs, the model gone
rm -rf "$RUNS"
evaluate_one ring/default_float_oracle_s0 ring ckpt default 0 oracle --override all > "$tmp/out"
[ "$(cat "$RUNS/eval/ring/default_float_oracle_s0/rollouts.csv")" = "$made" ] || fail "the kept evaluation is not restored"
ROLLOUTS=3 evaluate_one ring/default_float_oracle_s0 ring ckpt default 0 oracle --override all > "$tmp/out"
grep -q "^skipped: .*made with other arguments" "$tmp/out" || fail "a kept evaluation with other arguments is taken: $(cat "$tmp/out")"
evaluate_one ring/default_float_none_s0 ring ckpt default 0 none > "$tmp/out"
grep -q "^skipped: .*no evaluation of it is kept" "$tmp/out" && [ ! -e "$RUNS/eval/ring/default_float_none_s0/rollouts.csv" ] ||
  fail "an evaluation neither here nor kept: $(cat "$tmp/out")"
csvs=()
add_csv ring/default_float_oracle_s0; add_csv ring/default_float_none_s0
rm -rf "$RUNS/eval"; add_csv ring/default_float_oracle_s0
[ "${csvs[*]}" = "$RUNS/eval/ring/default_float_oracle_s0/rollouts.csv $STORE/ring/default_float_oracle_s0.csv" ] ||
  fail "add_csv: ${csvs[*]}"
# REUSE_KEPT: a model trained again (other checksum) takes the kept copy made with the same
# arguments instead of evaluating again; not with other arguments, not without the knob
mkdir -p "$RUNS/ring/default_s0" && printf 'w2' > "$RUNS/ring/default_s0/final.ckpt"
kept=$(cat "$STORE/ring/default_float_oracle_s0.csv")
rm -rf "$RUNS/eval"
REUSE_KEPT=1 evaluate_one ring/default_float_oracle_s0 ring ckpt default 0 oracle --override all > "$tmp/out"
grep -q "^reused: " "$tmp/out" && [ "$(cat "$RUNS/eval/ring/default_float_oracle_s0/rollouts.csv")" = "$kept" ] ||
  fail "REUSE_KEPT does not take the kept copy: $(cat "$tmp/out")"
# the restored folder, met again (a study's next call): taken as it is with REUSE_KEPT, refused
# at its stamp without it, not taken once it is no longer its kept copy
REUSE_KEPT=1 evaluate_one ring/default_float_oracle_s0 ring ckpt default 0 oracle --override all > "$tmp/out" ||
  fail "REUSE_KEPT refuses the copy it restored: $(cat "$tmp/out")"
grep -q "^reused: .*restored before" "$tmp/out" || fail "the restored copy is not reused: $(cat "$tmp/out")"
if (evaluate_one ring/default_float_oracle_s0 ring ckpt default 0 oracle --override all) > "$tmp/out" 2>&1; then
  fail "without REUSE_KEPT a restored copy of another model's evaluation is taken"
fi
echo "edited" >> "$RUNS/eval/ring/default_float_oracle_s0/rollouts.csv"
if (REUSE_KEPT=1 evaluate_one ring/default_float_oracle_s0 ring ckpt default 0 oracle --override all) > "$tmp/out" 2>&1; then
  fail "REUSE_KEPT takes a folder that is no longer its kept copy"
fi
rm -rf "$RUNS/eval"
REUSE_KEPT=1 ROLLOUTS=3 evaluate_one ring/default_float_oracle_s0 ring ckpt default 0 oracle --override all > "$tmp/out"
grep -q -- "--rollouts 3 " "$RUNS/eval/ring/default_float_oracle_s0/run.args" && ! grep -q "^reused: " "$tmp/out" ||
  fail "REUSE_KEPT takes a copy made with other arguments"
rm -rf "$RUNS/eval"
evaluate_one ring/default_float_oracle_s0 ring ckpt default 0 oracle --override all > "$tmp/out"
grep -q "$(model_ids "$RUNS/ring/default_s0/final.ckpt")" "$RUNS/eval/ring/default_float_oracle_s0/run.args" ||
  fail "without REUSE_KEPT the model here is not evaluated: $(cat "$RUNS/eval/ring/default_float_oracle_s0/run.args")"
# kept_blobs_same: the blob here against the kept target stamps of its seed, by kind
# (model / model_s16), whatever runs folder the stamp names; another blob fails
mkdir -p "$STORE/ring" "$STORE/paired/ring"
printf 'blob' > "$RUNS/ring/default_s0/model.dpga" && printf 'blob16' > "$RUNS/ring/default_s0/model_s16.dpga"
id8=$(sha256sum < "$RUNS/ring/default_s0/model.dpga" | cut -c1-16)
id16=$(sha256sum < "$RUNS/ring/default_s0/model_s16.dpga" | cut -c1-16)
echo "eval --policy runs/old/ring/default_s0/model.dpga ($id8) --task ring --rollouts 10" > "$STORE/ring/default_target_none_s0.args"
echo "eval --policy runs/old/ring/default_s0/model_s16.dpga ($id16) --task ring --rollouts 50" > "$STORE/paired/ring/default_target_none_s0_n50_s16.args"
echo "eval --policy runs/old/ring/default_s1/model.dpga (0000000000000000) --task ring" > "$STORE/ring/default_target_none_s1.args"
kept_blobs_same ring default 0 > "$tmp/out" || fail "kept_blobs_same refuses the same blobs: $(cat "$tmp/out")"
[ "$(grep -c ": the same blob" "$tmp/out")" = 2 ] || fail "kept_blobs_same: $(cat "$tmp/out")"
printf 'other' > "$RUNS/ring/default_s0/model_s16.dpga"
if kept_blobs_same ring default 0 > "$tmp/out"; then fail "kept_blobs_same takes another blob"; fi
grep -q "default_target_none_s0_n50_s16.args: another blob" "$tmp/out" || fail "kept_blobs_same: $(cat "$tmp/out")"
kept_blobs_same ring default 1 > "$tmp/out" && grep -q "not here: not compared" "$tmp/out" ||
  fail "kept_blobs_same with the blob gone: $(cat "$tmp/out")"
# train_runs: a stand-in training waits (up to 20 s) until another one runs beside it; seed 9 fails
mkdir -p "$RUNS/data" "$tmp/running" && touch "$RUNS/data/ring.h5"
cat > "$tmp/fake" <<EOF
#!/bin/bash
while [ "\$1" != --out ]; do shift; done; out=\$2; seed=\${out##*_s}
[ "\$seed" = 9 ] && exit 3
touch "$tmp/running/\$seed"; ls "$tmp/running" | wc -l >> "$tmp/counts"
for i in \$(seq 200); do [ "\$(ls "$tmp/running" | wc -l)" -ge 2 ] && break; sleep 0.1; done
ls "$tmp/running" | wc -l >> "$tmp/counts"; touch "\$out/final.ckpt"; sleep 0.2; rm "$tmp/running/\$seed"
EOF
if (TRAIN_JOBS=2 train_runs "ring:default:3 ring:default:4 ring:default:9") > "$tmp/out" 2> "$tmp/err"; then
  fail "a failed training is not reported"
fi
[ -f "$RUNS/ring/default_s3/final.ckpt" ] && [ -f "$RUNS/ring/default_s4/final.ckpt" ] || fail "train_runs: $(cat "$tmp/out")"
grep -q "^error: a training failed (status 3)" "$tmp/err" || fail "no error line: $(cat "$tmp/err")"
[ "$(sort -n "$tmp/counts" | tail -1)" = 2 ] || fail "not two side by side: $(cat "$tmp/counts")"
grep -q "log: $RUNS/ring/default_s3/train.log" "$tmp/out" || fail "the log is not named: $(cat "$tmp/out")"
echo "ok"
