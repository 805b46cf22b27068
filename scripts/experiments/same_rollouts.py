#!/usr/bin/env python3
"""same_rollouts.py KEPT.csv NEW.csv: every rollout of KEPT (a kept evaluation, e.g. Table I's)
against the rollout of NEW with the same condition and index, on every column but label, model,
training_seed (older CSVs wrote 0 for a .dpga, which records no seed; newer ones leave it
empty) and wall_s. NEW may hold more rollouts (a larger ROLLOUTS: rollout i keeps its world and
seeds). Prints the differing rollouts and a count line; exit 1 if any differs or is missing."""
import csv
import sys


def rows(path):
    """(condition, rollout) -> row; one model's evaluation only (a pooled CSV repeats the keys)"""
    try:
        with open(path, newline="") as f:
            out = {}
            for r in csv.DictReader(f):
                key = (r["condition"], int(r["rollout"]))
                if key in out:
                    sys.exit(f"error: {path} has two rollouts {key} (several models pooled?)")
                out[key] = r
            return out
    except (OSError, KeyError, ValueError) as e:
        sys.exit(f"error: {path}: not a readable rollouts CSV ({e})")


if len(sys.argv) != 3:
    sys.exit("usage: same_rollouts.py KEPT.csv NEW.csv")
kept, new = rows(sys.argv[1]), rows(sys.argv[2])
skip = {"label", "model", "training_seed", "wall_s"}
differ = 0
for key, r in sorted(kept.items()):
    n = new.get(key)
    if n is None:
        print("missing in NEW:", key)
        differ += 1
        continue
    cols = [c for c in r if c not in skip and r[c] != n.get(c)]
    if cols:
        differ += 1
        print("differs:", key, [(c, r[c], n.get(c)) for c in cols])
print(f"{sys.argv[2]}: {len(kept) - differ} of {len(kept)} rollouts identical to {sys.argv[1]}")
sys.exit(1 if differ else 0)
