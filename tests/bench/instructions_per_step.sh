#!/usr/bin/env bash
# Instructions per control step of the library runner (mosaic_pendulum --jobs 1)
# and of the single-process container (launch_scripts/pendulum_single_process.yaml),
# counted by valgrind's callgrind: a figure a busy or noisy machine does not
# move, beside the CPU times of container_vs_library.sh.
#
#   tests/bench/instructions_per_step.sh [--build DIR] [--short T] [--long T] [--cache] [--d1 SIZE,ASSOC,LINE] [--lines]
#                                        [--keep DIR] [--domain D] [--learner-step fused|learners|messages]
#
# As in container_vs_library.sh, each runner does two --quick --seeds 1 runs
# whose schedules differ only in trials per block (--short, default 20;
# --long, default 40); the difference in instructions over the difference in
# control steps is a step's cost, with start-up, pretraining and module
# loading taken out. --cache adds callgrind's cache simulation (first-level
# instruction and data misses per step; valgrind models the caches of the
# machine it runs on; --d1 sets the first-level data cache it models instead,
# e.g. 65536,64,64 for a fully associative 64 KB one, and implies --cache).
# --lines also counts the code every step runs through,
# in 64-byte cache lines per object (tests/bench/code_lines.py; needs python3).
# --keep DIR keeps the callgrind files there (for callgrind_annotate).
# About a minute per run under valgrind. Needs a build (launch_scripts/mosaic
# build) and valgrind (Debian package valgrind). --learner-step goes to the
# container (default fused, framework/fused_step.hpp).
set -euo pipefail
. "$(dirname "${BASH_SOURCE[0]}")/quick_runs.sh"

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
BUILD="$ROOT/build" SHORT=20 LONG=40 CACHE=no LINES=no KEEP="" DOMAIN=96 STEP=fused D1=""
while [ $# -gt 0 ]; do
  case "$1" in
    --build) BUILD="$2"; shift 2 ;;
    --short) SHORT="$2"; shift 2 ;;
    --long) LONG="$2"; shift 2 ;;
    --cache) CACHE=yes; shift ;;
    --d1) D1="$2"; CACHE=yes; shift 2 ;;
    --lines) LINES=yes; shift ;;
    --keep) KEEP="$2"; shift 2 ;;
    --domain) DOMAIN="$2"; shift 2 ;;
    --learner-step) STEP="$2"; shift 2 ;;
    -h|--help) sed -n '2,23p' "$0" | sed 's/^# \{0,1\}//'; exit 0 ;;
    *) echo "instructions_per_step.sh: unknown option '$1' (see --help)" >&2; exit 2 ;;
  esac
done
for v in "$SHORT" "$LONG" "$DOMAIN"; do
  case "$v" in ''|*[!0-9]*) echo "instructions_per_step.sh: --short, --long and --domain take non-negative integers" >&2; exit 2 ;; esac
done
[ -z "$D1" ] || [[ "$D1" =~ ^[0-9]+,[0-9]+,[0-9]+$ ]] || { echo "instructions_per_step.sh: --d1 takes SIZE,ASSOC,LINE in bytes and ways (e.g. 32768,8,64), not '$D1'" >&2; exit 2; }
[ "$LONG" -gt "$SHORT" ] || { echo "instructions_per_step.sh: --long must exceed --short" >&2; exit 2; }
command -v valgrind >/dev/null || { echo "instructions_per_step.sh: needs valgrind (apt-get install valgrind)" >&2; exit 2; }
for b in mosaic_pendulum mosaic_container; do
  [ -x "$BUILD/bin/$b" ] || { echo "instructions_per_step.sh: no $BUILD/bin/$b (launch_scripts/mosaic build)" >&2; exit 2; }
done

WORK="$(mktemp -d /tmp/mosaic-ips.XXXXXX)"
trap 'rm -rf "$WORK"' EXIT
[ -z "$KEEP" ] || mkdir -p "$KEEP"
export MOSAIC_MODULES_DIR="$WORK/modules"
quick_schedules "$ROOT" "$WORK" "$SHORT" "$LONG" || { echo "instructions_per_step.sh: could not write the experiment files" >&2; exit 1; }
# The container's module cache, made outside the count (one entry per schedule: the key covers the experiment file's text).
for t in "$SHORT" "$LONG"; do
  "$BUILD/bin/mosaic_container" --launch "$ROOT/launch_scripts/pendulum_single_process.yaml" --process all \
    --ns "ips_$$" --domain "$DOMAIN" --config "$WORK/pendulum_$t.yaml" --quick --seeds 1 --learner-step "$STEP" --out "$WORK/warm$t" >"$WORK/log" 2>&1 ||
    { cat "$WORK/log" >&2; echo "instructions_per_step.sh: the container's first run failed" >&2; exit 1; }
done

# counts NAME T CMD...: runs CMD under callgrind; prints "Ir I1mr D1mr" of the whole run.
counts() {
  local name="$1" t="$2"; shift 2
  local out="$WORK/$name$t.cg"
  local per_instruction=()
  [ "$LINES" = no ] || per_instruction=(--dump-instr=yes --compress-pos=no --compress-strings=no)
  [ -z "$D1" ] || per_instruction+=(--D1="$D1")
  valgrind --tool=callgrind --cache-sim="$CACHE" "${per_instruction[@]}" --callgrind-out-file="$out" "$@" >"$WORK/log" 2>&1 ||
    { cat "$WORK/log" >&2; echo "instructions_per_step.sh: $name ($t trials per block) failed under valgrind" >&2; exit 1; }
  [ -z "$KEEP" ] || cp "$out" "$KEEP/"
  awk '/^events:/ {for (i = 2; i <= NF; i++) col[$i] = i - 1}
       /^(summary|totals):/ {ir = $(col["Ir"] + 1); i1 = col["I1mr"] ? $(col["I1mr"] + 1) : 0; d1 = col["D1mr"] ? $(col["D1mr"] + 1) : 0}
       END {print ir, i1, d1}' "$out"
}

runner_name() { [ "$1" = lib ] && echo "library runner" || echo "single-process container"; }
declare -A R
for t in "$SHORT" "$LONG"; do
  R[lib$t]="$(counts lib "$t" "$BUILD/bin/mosaic_pendulum" --config "$WORK/pendulum_$t.yaml" --quick --seeds 1 --jobs 1 --out "$WORK/lib$t")"
  R[con$t]="$(counts con "$t" "$BUILD/bin/mosaic_container" --launch "$ROOT/launch_scripts/pendulum_single_process.yaml" --process all \
    --ns "ips_$$" --domain "$DOMAIN" --config "$WORK/pendulum_$t.yaml" --quick --seeds 1 --learner-step "$STEP" --out "$WORK/con$t")"
  cmp -s "$WORK/lib$t/trials.csv" "$WORK/con$t/trials.csv" ||
    { echo "instructions_per_step.sh: the two runners' trials.csv differ ($t trials per block)" >&2; exit 1; }
done
dsteps=$(( $(steps "$WORK/lib$LONG") - $(steps "$WORK/lib$SHORT") ))
echo "control steps apart: $dsteps (trials.csv equal for both runners)"
for who in lib con; do
  read -r a1 b1 c1 <<<"${R[$who$SHORT]}"
  read -r a2 b2 c2 <<<"${R[$who$LONG]}"
  name=$(runner_name "$who")
  if [ "$CACHE" = yes ]; then
    awk -v n="$name" -v s="$dsteps" -v a=$((a2 - a1)) -v b=$((b2 - b1)) -v c=$((c2 - c1)) \
      'BEGIN {printf "%s: %.0f instructions, %.0f I1 misses, %.0f D1 read misses per control step\n", n, a / s, b / s, c / s}'
  else
    awk -v n="$name" -v s="$dsteps" -v a=$((a2 - a1)) 'BEGIN {printf "%s: %.0f instructions per control step\n", n, a / s}'
  fi
done
if [ "$LINES" = yes ]; then
  for who in lib con; do
    echo "$(runner_name "$who"):"
    python3 "$ROOT/tests/bench/code_lines.py" "$WORK/$who$SHORT.cg" "$WORK/$who$LONG.cg" "$dsteps" | sed 's/^/  /'
  done
fi
