# Shared helpers of the experiment scripts (sourced). Every step skips what already exists, so a
# script can be re-run after an interruption and resumes; a training or an evaluation also leaves
# the arguments it ran with (the model's checksum for an evaluation) in its folder and refuses to
# reuse an output made with others (`same_run`).
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
cd "$ROOT"
BUILD="${DPGA_BUILD:-build/host}"
DPGA="$BUILD/bin/dpga"
RUNS="${DPGA_RUNS:-runs/experiments}"
SEEDS="${SEEDS:-0 1 2}"
STEPS="${STEPS:-6000}"
ROLLOUTS="${ROLLOUTS:-10}"
THREADS="${THREADS:-2}"
CONFIG="${CONFIG:-models/configs/m7.json}"
# Every evaluation under $RUNS/eval is also kept in the repository, STORE/NAME.csv with its stamp
# in NAME.args (NAME: its folder under $RUNS/eval), because runs/ does not outlive the machine:
# a table that grows seed by seed over several sessions pools these copies (`evaluate_model`).
STORE="${DPGA_STORE:-docs/results/evals}"

build() {
  [ -x "$DPGA" ] || { cmake -S . -B "$BUILD" -G Ninja -DCMAKE_BUILD_TYPE=Release -DDPGA_BUILD_TESTS=OFF >/dev/null &&
                      cmake --build "$BUILD" -j2 --target dpga; }
}
# same_run DIR STAMP: true if DIR holds nothing made with other arguments (records STAMP in
#   DIR/run.args when it has none: a folder from before the stamps is taken as it is); else one
#   error line and the script stops, so a changed STEPS, recipe or model never reuses stale output.
same_run() {
  local f="$1/run.args"
  mkdir -p "$1"
  if [ ! -f "$f" ]; then printf '%s\n' "$2" > "$f"; return 0; fi
  [ "$(cat "$f")" = "$2" ] && return 0
  echo "error: $1 was made with other arguments ($(cat "$f")) than now ($2); remove it to redo it" >&2
  exit 1
}
# dataset TASK -> $RUNS/data/TASK.h5: 30 expert demos at the two demo positions, oracle labels.
#   ring: the session-6 recipe (docs/results/sim.md "Label coverage"): the pole within +-3 cm of
#     each demo position (`--target-jitter 0.03`) and labels in every frame (the occlusion check
#     off: training then routes the override path wherever a corrected rollout uses it);
#   cable, particle: projected truth + 1 px click noise, LK tracking with its checks (without them
#     the cable end drifts, docs/tracker.md "Session 6").
# Only successful demonstrations (`record --successful-only`; Ring's 30 all succeed at seed 0, so
# its dataset is the one recorded before the flag). Recorded to a raw file first: an interrupted
# annotation leaves no unlabelled dataset behind.
dataset() {
  local t=$1 f="$RUNS/data/$1.h5" rec="" ann="--click-noise 1"
  if [ "$t" = ring ]; then rec="--target-jitter 0.03"; ann="--min-ncc 0 --drift-radius 0 --reacquire-ncc 0"; fi
  mkdir -p "$RUNS/data"
  [ -f "$f" ] || { "$DPGA" record --task "$t" --condition demo --episodes 30 --seed 0 --successful-only $rec \
                     --out "$f.raw.h5" &&
                   "$DPGA" annotate "$f.raw.h5" --oracle $ann --out "$f" && rm -f "$f.raw.h5"; }
}
# correct_keypoints TASK -> the --override selection of the corrected rows. Ring: all (its labels
#   cover every frame, so training routes the override path wherever a rollout uses it). Cable,
#   particle: static only, a plan not yet measured: their datasets drop the dynamic keypoint's
#   label once the fingers / particles hide it (the checks stay on there, docs/tracker.md
#   "Session 6"), so its override path is not trained from then on, while the target's tracker
#   at rollout has no occlusion check and would feed a drifted override in.
correct_keypoints() {
  if [ "$1" = ring ]; then echo all; else echo static; fi
}
# corrections VARIANT -> its correction rows: DP and ACT none (they have no keypoints), a marker baseline
#   oracle (the markers are its prompt), every other variant none and oracle
corrections() {
  case $1 in dp | act) echo none ;; mop-*) echo oracle ;; *) echo none oracle ;; esac
}
# model_kinds VARIANT -> the models a table row evaluates: the float checkpoint and its .dpga
#   through the target library; act only the float one (a float-only baseline: no .dpga format)
model_kinds() {
  if [ "$1" = act ]; then echo float; else echo float target; fi
}
# correction_args TASK CORRECTION -> sets the array `sel`: the eval arguments of that row (for
#   oracle, --override with the task's selection of `correct_keypoints`; none else)
correction_args() {
  sel=()
  if [ "$2" = oracle ]; then sel=(--override "$(correct_keypoints "$1")"); fi
}
# study_names TASK VARIANT -> sets `pre`, the prefix of an eval-only study's folders under eval/
#   ("" for Ring default, the names from before the studies took TASK / VARIANT; else
#   TASK_VARIANT_), and `res`, the prefix of its reports (docs/results/ring_ for Ring default,
#   else docs/results/TASK_VARIANT_): click_noise.sh, overrides.sh
study_names() {
  if [ "$1/$2" = ring/default ]; then pre="" res="docs/results/ring_"; else pre="$1_$2_" res="docs/results/$1_$2_"; fi
}
# train TASK VARIANT SEED -> $RUNS/TASK/VARIANT_sSEED/final.ckpt (every 10th episode held out,
# checkpoints every 500 steps; TRAIN_THREADS (1) so that two trainings can run side by side; a
# thread count changes the float summation order, not the recipe)
train() {
  train_named "$1" "$2" "$3" "$2_s$3"
}
# train_runs "TASK:VARIANT:SEED ..." -> train each (their datasets first), TRAIN_JOBS (2) side by
#   side, each with its output in $RUNS/TASK/VARIANT_sSEED/train.log (TRAIN_JOBS=1: one after
#   the other, on the terminal). On 2 cores, 3 side by side gave 2.6 steps/s in all (session 11)
#   and 2.4 (session 16); 2 gave 2.5 (session 11) and 3.4 for DP-GA default, 4.0 for DP
#   (session 17, an otherwise idle machine). Waits for every training; fails if one failed.
train_runs() {
  local r t v s d st rc=0 dirs=()
  for r in $1; do IFS=: read -r t v s <<< "$r"; dataset "$t"; done
  for r in $1; do
    IFS=: read -r t v s <<< "$r"
    if [ "${TRAIN_JOBS:-2}" -le 1 ]; then train "$t" "$v" "$s"; continue; fi
    while [ "$(jobs -rp | wc -l)" -ge "${TRAIN_JOBS:-2}" ]; do wait -n || true; done
    d="$RUNS/$t/${v}_s$s"
    mkdir -p "$d" && rm -f "$d/train.status"
    echo "training $t $v seed $s (log: $d/train.log)"
    # each run leaves its status in a file: a run that ends before the loop looks at it (wait -n
    # sees only the jobs still running) is still counted
    (
      st=0
      train "$t" "$v" "$s" > "$d/train.log" 2>&1 || st=$?
      echo "$st" > "$d/train.status"
    ) &
    dirs+=("$d")
  done
  wait
  for d in "${dirs[@]}"; do
    st=$(cat "$d/train.status" 2> /dev/null || echo 1)
    if [ "$st" -ne 0 ]; then rc=$st; fi
  done
  if [ "$rc" -ne 0 ]; then echo "error: a training failed (status $rc); see its train.log" >&2; fi
  return "$rc"
}
# train_named TASK VARIANT SEED NAME [extra train args...] -> $RUNS/TASK/NAME/final.ckpt: train's
#   recipe with extra arguments (a study's; the stamp records them). KEEP_EVERY=N also keeps the
#   models at every N steps (`--keep-every`; like the thread count not part of the stamp: it does
#   not change the training)
train_named() {
  local t=$1 v=$2 s=$3 d="$RUNS/$1/$4"; shift 4
  same_run "$d" "train --config $CONFIG --variant $v --data $RUNS/data/$t.h5 --steps $STEPS --seed $s${*:+ $*}"
  [ -f "$d/final.ckpt" ] || "$DPGA" train --config "$CONFIG" --variant "$v" --data "$RUNS/data/$t.h5" --out "$d" \
                              --steps "$STEPS" --seed "$s" --threads "${TRAIN_THREADS:-1}" --checkpoint-every 500 \
                              --val-interval 0 $([ -f "$d/last.ckpt" ] && echo --resume) \
                              ${KEEP_EVERY:+--keep-every "$KEEP_EVERY"} "$@"
}
# blob TASK VARIANT SEED -> the .dpga path: the int16 U-Net for dp (its int8 U-Net misses the 0.03
# action goal, docs/quantization.md section 3), int8 otherwise; UNET_INT16=1: the int16 U-Net for
# every variant (a study's setting: paired.sh)
blob() {
  if unet_int16 "$2"; then echo "$RUNS/$1/$2_s$3/model_s16.dpga"; else echo "$RUNS/$1/$2_s$3/model.dpga"; fi
}
unet_int16() { [ "$1" = dp ] || [ -n "${UNET_INT16:-}" ]; }
# quantize TASK VARIANT SEED -> blob TASK VARIANT SEED (nothing for act)
quantize() {
  local d="$RUNS/$1/$2_s$3" b extra=""
  if [ "$2" = act ]; then return 0; fi  # float only (model_kinds)
  b=$(blob "$@")
  if unet_int16 "$2"; then extra="--unet-int16"; fi
  # a checkpoint newer than its blob (retrained) is quantized again
  [ -f "$b" ] && [ "$b" -nt "$d/final.ckpt" ] ||
    "$DPGA" quantize --ckpt "$d/final.ckpt" --data "$RUNS/data/$1.h5" --out "$b" --calib 160 --heldout 64 $extra
}
# model_id FILE -> the 16-hex sha256 prefix that stamps and kept_blobs_same name a model by
model_id() { sha256sum < "$1" | cut -c1-16; }
# model_ids FILE... -> "FILE (sha256 prefix) " per file: an evaluation's stamp names its models'
#   contents, so a retrained or re-quantized model is not taken for the one evaluated before.
model_ids() {
  local m
  for m in "$@"; do printf '%s (%s) ' "$m" "$(model_id "$m")"; done
}
# evaluate NAME TASK KIND(ckpt|dpga) VARIANT CORRECT [extra eval args...] -> $RUNS/eval/NAME/rollouts.csv
# (the models of every seed in $SEEDS, ROLLOUTS per condition per seed)
evaluate() {
  local name=$1 t=$2 kind=$3 v=$4 corr=$5; shift 5
  local out="$RUNS/eval/$name" files=()
  for s in $SEEDS; do
    if [ "$kind" = dpga ]; then files+=("$(blob "$t" "$v" "$s")"); else files+=("$RUNS/$t/${v}_s$s/final.ckpt"); fi
  done
  same_run "$out" "eval --policy $(model_ids "${files[@]}")--task $t --rollouts $ROLLOUTS --seed ${EVAL_SEED:-0} --correct $corr $*"
  [ -f "$out/rollouts.csv" ] || "$DPGA" eval --policy "${files[@]}" --task "$t" --rollouts "$ROLLOUTS" --seed "${EVAL_SEED:-0}" \
                                  --threads "$THREADS" --correct "$corr" --out "$out" --quiet "$@"
  keep_result "$out"
}
# evaluate_model OUTDIR MODEL TASK CORRECT [extra eval args...] -> OUTDIR/rollouts.csv
#   (ROLLOUTS per condition, evaluation seed EVAL_SEED (0), THREADS)
#   A model that is not on this machine (trained on an earlier one: EVAL_ONLY) is not evaluated;
#   its kept copy (STORE) is restored into OUTDIR instead when one was made with these arguments,
#   else OUTDIR gets no CSV (`add_csv` then leaves it out of the table).
#   REUSE_KEPT=1: the kept copy stands in also when the model is here, if made with these
#   arguments but for the checksum. For a model trained again whose rollouts reproduce.sh has
#   shown identical to the kept ones (a checkpoint's checksum changes with every training: its
#   metadata holds the wall time), so a study that spans sessions does not evaluate again what
#   it kept. A run folder restored so holds the kept stamp; a later call with REUSE_KEPT=1 takes it
#   as it is (it is still its kept copy), one without stops at its stamp (same_run).
evaluate_model() {
  local out=$1 model=$2 t=$3 corr=$4; shift 4
  local args="--task $t --rollouts $ROLLOUTS --seed ${EVAL_SEED:-0} --correct $corr $*"  # the stamp as before the store
  if [ ! -f "$model" ]; then restore_result "$out" "eval --policy $model $args" || true; return 0; fi
  if [ -n "${REUSE_KEPT:-}" ]; then
    if [ -f "$out/rollouts.csv" ] && is_kept_copy "$out" "eval --policy $model $args"; then
      echo "reused: $out (kept, REUSE_KEPT, restored before)"; return 0
    fi
    if [ ! -f "$out/rollouts.csv" ] && restore_result "$out" "eval --policy $model $args" > /dev/null; then
      echo "reused: $out (kept, REUSE_KEPT)"; return 0
    fi
  fi
  same_run "$out" "eval --policy $(model_ids "$model")$args"
  [ -f "$out/rollouts.csv" ] || "$DPGA" eval --policy "$model" --task "$t" --rollouts "$ROLLOUTS" --seed "${EVAL_SEED:-0}" \
                                  --threads "$THREADS" --correct "$corr" --out "$out" --quiet "$@"
  keep_result "$out"
}
# keep_result OUTDIR: copies OUTDIR's CSV and stamp to STORE (written to a temporary file and
#   renamed: an interrupted copy leaves the kept one whole). Nothing for a folder outside $RUNS/eval.
keep_result() {
  local name=${1#"$RUNS/eval/"} f
  [ "$name" != "$1" ] || return 0
  f="$STORE/$name"
  mkdir -p "$(dirname "$f")"
  cp "$1/rollouts.csv" "$f.csv.tmp" && mv "$f.csv.tmp" "$f.csv"
  cp "$1/run.args" "$f.args.tmp" && mv "$f.args.tmp" "$f.args"
}
# stamp_without_ids FILE: the stamp in FILE without its models' checksums (" (ID)" after each path)
stamp_without_ids() { sed -E 's/ \([^()]*\)//g' "$1"; }
# restore_result OUTDIR STAMP: OUTDIR's kept copy, if its stamp is STAMP but for the model
#   checksums (the model itself is gone, so they cannot be compared); else a line saying why not
#   and status 1.
restore_result() {
  local name=${1#"$RUNS/eval/"} f
  f="$STORE/$name"
  if [ "$name" = "$1" ] || [ ! -f "$f.csv" ] || [ ! -f "$f.args" ]; then
    echo "skipped: $1 (its model is not here and no evaluation of it is kept)"; return 1
  fi
  if [ "$(stamp_without_ids "$f.args")" != "$2" ]; then
    echo "skipped: $1 (its kept evaluation was made with other arguments: $(cat "$f.args"))"; return 1
  fi
  mkdir -p "$1"
  cp "$f.csv" "$1/rollouts.csv" && cp "$f.args" "$1/run.args"
}
# is_kept_copy OUTDIR STAMP: OUTDIR's CSV and stamp are those of its kept copy, and that was made
#   with STAMP but for the model checksums (a folder restore_result made earlier).
is_kept_copy() {
  local f="$STORE/${1#"$RUNS/eval/"}"
  [ "$1" != "${1#"$RUNS/eval/"}" ] && cmp -s "$f.csv" "$1/rollouts.csv" && cmp -s "$f.args" "$1/run.args" &&
    [ "$(stamp_without_ids "$f.args")" = "$2" ]
}
# kept_blobs_same TASK VARIANT SEED: this machine's blob against the stamp of every kept evaluation
#   of that seed's target (Table I's TASK/VARIANT_target_*_sSEED, paired.sh's ..._nN*), a line each;
#   status 1 if one names other bytes. A stamp names its blob "--policy DIR/NAME.dpga (ID)": NAME
#   (model, model_s16) is the blob's kind, DIR the runs folder of the session that made it.
kept_blobs_same() {
  local t=$1 v=$2 s=$3 f kept b id rc=0
  for f in "$STORE/$t/${v}_target_"*"_s$s.args" "$STORE/paired/$t/${v}_target_"*"_s${s}_n"*.args; do
    [ -f "$f" ] || continue
    kept=$(sed -nE 's/.*--policy [^ ]*\/([^/ ]*\.dpga) \(([0-9a-f]*)\).*/\1 \2/p' "$f")
    b="$RUNS/$t/${v}_s$s/${kept% *}"
    if [ -z "$kept" ] || [ ! -f "$b" ]; then echo "$f: its blob is not here: not compared"; continue; fi
    id=$(model_id "$b")
    if [ "$id" = "${kept#* }" ]; then echo "$f: the same blob ($b, $id)"
    else echo "$f: another blob: $b is $id, the kept evaluation's ${kept#* }"; rc=1; fi
  done
  return $rc
}
# add_csv NAME: appends evaluation NAME's CSV to the caller's `csvs`: the one in $RUNS/eval, else
#   its kept copy in STORE (a row another script made on an earlier machine), else none (neither
#   made here nor kept: the table leaves it out)
add_csv() {
  if [ -f "$RUNS/eval/$1/rollouts.csv" ]; then csvs+=("$RUNS/eval/$1/rollouts.csv")
  elif [ -f "$STORE/$1.csv" ]; then csvs+=("$STORE/$1.csv"); fi
}
# evaluate_one NAME TASK KIND(ckpt|dpga) VARIANT SEED CORRECT [extra eval args...]
#   -> $RUNS/eval/NAME/rollouts.csv: one training seed's model (a table grows seed by seed;
#   `dpga eval --report` pools the seeds' files)
evaluate_one() {
  local name=$1 t=$2 kind=$3 v=$4 s=$5 corr=$6 model; shift 6
  if [ "$kind" = dpga ]; then model=$(blob "$t" "$v" "$s"); else model="$RUNS/$t/${v}_s$s/final.ckpt"; fi
  evaluate_model "$RUNS/eval/$name" "$model" "$t" "$corr" "$@"
}
