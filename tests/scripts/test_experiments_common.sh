#!/usr/bin/env bash
# scripts/experiments/common.sh: `same_run` refuses to reuse an output made with other arguments,
# adopts a folder without a stamp, `model_ids` follows a model's content, and `correct_keypoints` picks the corrected rows' keypoints.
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
echo "ok"
