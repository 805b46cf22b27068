#!/usr/bin/env bash
# scripts/experiments/same_rollouts.py and bound_under_null.py on small hand-made inputs:
# same_rollouts passes identical rollouts (NEW may hold more, label / model / training_seed /
# wall_s may differ), fails on a differing or missing one, refuses a pooled CSV; bound_under_null
# gives the exact binomial figures worked out by hand below and one error line for a file
# without a paired table.
set -euo pipefail
dir="$(cd "$(dirname "$0")/../../scripts/experiments" && pwd)"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
fail() { echo "FAIL: $*" >&2; exit 1; }
command -v python3 > /dev/null || fail "python3 missing (scripts/setup installs it)"

head='label,model,training_seed,condition,rollout,success,steps,wall_s'
printf '%s\nA,a.ckpt,1,id,0,1,40,2.0\nA,a.ckpt,1,id,1,0,150,3.0\n' "$head" > "$tmp/kept.csv"
printf '%s\nB,b.dpga,,id,0,1,40,1.0\nB,b.dpga,,id,1,0,150,1.5\nB,b.dpga,,id,2,1,60,1.0\n' "$head" > "$tmp/same.csv"
printf '%s\nB,b.dpga,,id,0,1,41,1.0\nB,b.dpga,,id,1,0,150,1.5\n' "$head" > "$tmp/other.csv"
printf '%s\nB,b.dpga,,id,0,1,40,1.0\n' "$head" > "$tmp/short.csv"
printf '%s\nA,a.ckpt,1,id,0,1,40,2.0\nB,b.ckpt,2,id,0,0,150,3.0\n' "$head" > "$tmp/pooled.csv"
"$dir/same_rollouts.py" "$tmp/kept.csv" "$tmp/same.csv" | grep -q "2 of 2 rollouts identical" || fail "same rollouts not passed"
if "$dir/same_rollouts.py" "$tmp/kept.csv" "$tmp/other.csv" > "$tmp/out"; then fail "a differing rollout passes"; fi
grep -q "differs: ('id', 0) \[('steps', '40', '41')\]" "$tmp/out" || fail "the difference is not named: $(cat "$tmp/out")"
if "$dir/same_rollouts.py" "$tmp/kept.csv" "$tmp/short.csv" > "$tmp/out"; then fail "a missing rollout passes"; fi
grep -q "missing in NEW: ('id', 1)" "$tmp/out" || fail "the missing rollout is not named: $(cat "$tmp/out")"
if "$dir/same_rollouts.py" "$tmp/pooled.csv" "$tmp/same.csv" 2> "$tmp/err"; then fail "a pooled CSV is taken"; fi
[ "$(wc -l < "$tmp/err")" = 1 ] && grep -q "^error: .*several models pooled" "$tmp/err" || fail "pooled: $(cat "$tmp/err")"

# cell 1: 10 pairs, 1 float-only and 1 target-only: outside 5 points when |2k - 2| > 0.5, k = 0
#   or 2 of Binomial(2, 1/2): P = 1/2; observed difference 0 (McNemar p 1).
# cell 2: 100 pairs, 0 / 6: outside when |2k - 6| > 5, k = 0 or 6: P = 2/64 = 0.031; observed
#   +6.0, outside; McNemar p = 2/64.
# together: 0.53 expected outside, P(none) = 0.5 x 62/64 = 0.484; pooled 1 / 7: P(|2k - 8| >= 6)
#   = (1 + 8 + 8 + 1) / 256 = 0.070.
cat > "$tmp/paired.md" <<'MD'
Paired rollouts: A = float, B = target

| Correction | Condition | Pairs | A | B | B - A | A only | B only | SE if unpaired |
|---|---|---|---|---|---|---|---|---|
| none | id | 10 | 50.0 | 50.0 | +0.0 ± 4.5 | 1 | 1 | 22.4 |
| oracle | app-ood | 100 | 10.0 | 16.0 | +6.0 ± 2.4 | 0 | 6 | 4.8 |
MD
"$dir/bound_under_null.py" "$tmp/paired.md" > "$tmp/out" || fail "bound_under_null failed: $(cat "$tmp/out")"
grep -q "none id: 10 pairs, float-only 1, target-only 1, target - float +0.0: P(outside 5 | same success) 0.500, McNemar p 1.000" "$tmp/out" ||
  fail "cell 1: $(cat "$tmp/out")"
grep -q "oracle app-ood: 100 pairs, float-only 0, target-only 6, target - float +6.0: P(outside 5 | same success) 0.031, McNemar p 0.031" "$tmp/out" ||
  fail "cell 2: $(cat "$tmp/out")"
grep -q "^2 cells, 1 outside 5 points; if the target were exactly as good: 0.53 expected outside, P(none outside) 0.484; pooled float-only 1, target-only 7, McNemar p 0.070$" "$tmp/out" ||
  fail "summary: $(cat "$tmp/out")"
if "$dir/bound_under_null.py" "$tmp/kept.csv" 2> "$tmp/err"; then fail "a file without a paired table is taken"; fi
[ "$(wc -l < "$tmp/err")" = 1 ] && grep -q "^error: .*no paired table" "$tmp/err" || fail "no table: $(cat "$tmp/err")"
echo "ok"
