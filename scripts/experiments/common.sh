# Shared helpers of the experiment scripts (sourced). Every step skips what already exists, so a
# script can be re-run after an interruption and resumes.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
cd "$ROOT"
BUILD="${DPGA_BUILD:-build/host}"
DPGA="$BUILD/bin/dpga"
RUNS="${DPGA_RUNS:-runs/experiments}"
SEEDS="${SEEDS:-0 1 2}"
STEPS="${STEPS:-20000}"
ROLLOUTS="${ROLLOUTS:-10}"
THREADS="${THREADS:-2}"
CONFIG="${CONFIG:-models/configs/m7.json}"

build() {
  [ -x "$DPGA" ] || { cmake -S . -B "$BUILD" -G Ninja -DCMAKE_BUILD_TYPE=Release -DDPGA_BUILD_TESTS=OFF >/dev/null &&
                      cmake --build "$BUILD" -j2 --target dpga; }
}
# dataset TASK -> $RUNS/data/TASK.h5 (30 expert demos at the two demo positions, oracle annotation)
dataset() {
  local t=$1 f="$RUNS/data/$1.h5"
  mkdir -p "$RUNS/data"
  [ -f "$f" ] || { "$DPGA" record --task "$t" --condition demo --episodes 30 --seed 0 --out "$f.raw.h5" &&
                   "$DPGA" annotate "$f.raw.h5" --oracle --click-noise 1 --out "$f" && rm -f "$f.raw.h5"; }
}
# train TASK VARIANT SEED -> $RUNS/TASK/VARIANT_sSEED/final.ckpt
train() {
  local d="$RUNS/$1/$2_s$3"
  [ -f "$d/final.ckpt" ] || "$DPGA" train --config "$CONFIG" --variant "$2" --data "$RUNS/data/$1.h5" --out "$d" \
                              --steps "$STEPS" --seed "$3" $([ -f "$d/last.ckpt" ] && echo --resume)
}
# quantize TASK VARIANT SEED -> $RUNS/TASK/VARIANT_sSEED/model.dpga
quantize() {
  local d="$RUNS/$1/$2_s$3"
  [ -f "$d/model.dpga" ] || "$DPGA" quantize --ckpt "$d/final.ckpt" --data "$RUNS/data/$1.h5" --out "$d/model.dpga"
}
# evaluate NAME TASK KIND(ckpt|dpga) VARIANT CORRECT [extra eval args...] -> $RUNS/eval/NAME/rollouts.csv
evaluate() {
  local name=$1 t=$2 kind=$3 v=$4 corr=$5; shift 5
  local out="$RUNS/eval/$name" files=()
  for s in $SEEDS; do
    if [ "$kind" = dpga ]; then files+=("$RUNS/$t/${v}_s$s/model.dpga"); else files+=("$RUNS/$t/${v}_s$s/final.ckpt"); fi
  done
  [ -f "$out/rollouts.csv" ] || "$DPGA" eval --policy "${files[@]}" --task "$t" --rollouts "$ROLLOUTS" \
                                  --threads "$THREADS" --correct "$corr" --out "$out" --quiet "$@"
}
