#!/usr/bin/env bash
# Per-control-step cost of the single-process container (the components of
# launch_scripts/pendulum_single_process.yaml in one mosaic_container, in-process
# delivery) against the library runner (mosaic_pendulum --jobs 1), side by side
# in the same run.
#
#   tests/bench/container_vs_library.sh [--build DIR] [--reps N] [--short T] [--long T] [--domain D]
#                                       [--learner-step fused|learners|messages]
#
# Each runner does two --quick --seeds 1 runs whose schedules differ only in
# trials per block (--short, default 2; --long, default 60): the difference in
# CPU time (user + system, GNU time) over the difference in control steps
# (counted from trials.csv) is the cost of a control step with start-up,
# pretraining or module loading, and discovery taken out. The runners take
# turns (library, container, library, ...), so a drift of the shared machine
# hits both; it prints every repetition and the medians, and the ratio of the
# medians. The container loads the pretrained modules from a cache folder of
# its own (made by a first run of each schedule that is not counted). Needs a build
# (launch_scripts/mosaic build) and GNU time (/usr/bin/time, Debian package time).
# --learner-step goes to the container (default fused: the four learner
# components pass each step's numbers in one call, which the plant drives;
# learners: the plant on messages; framework/fused_step.hpp).
set -euo pipefail
. "$(dirname "${BASH_SOURCE[0]}")/quick_runs.sh"

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
BUILD="$ROOT/build" REPS=5 SHORT=2 LONG=60 DOMAIN=97 STEP=fused
while [ $# -gt 0 ]; do
  case "$1" in
    --build) BUILD="$2"; shift 2 ;;
    --reps) REPS="$2"; shift 2 ;;
    --short) SHORT="$2"; shift 2 ;;
    --long) LONG="$2"; shift 2 ;;
    --domain) DOMAIN="$2"; shift 2 ;;
    --learner-step) STEP="$2"; shift 2 ;;
    -h|--help) sed -n '2,24p' "$0" | sed 's/^# \{0,1\}//'; exit 0 ;;
    *) echo "container_vs_library.sh: unknown option '$1' (see --help)" >&2; exit 2 ;;
  esac
done
for v in "$REPS" "$SHORT" "$LONG" "$DOMAIN"; do
  case "$v" in ''|*[!0-9]*) echo "container_vs_library.sh: --reps, --short, --long and --domain take non-negative integers" >&2; exit 2 ;; esac
done
[ "$LONG" -gt "$SHORT" ] || { echo "container_vs_library.sh: --long must exceed --short" >&2; exit 2; }
[ -x /usr/bin/time ] || { echo "container_vs_library.sh: needs GNU time (apt-get install time)" >&2; exit 2; }
for b in mosaic_pendulum mosaic_container; do
  [ -x "$BUILD/bin/$b" ] || { echo "container_vs_library.sh: no $BUILD/bin/$b (launch_scripts/mosaic build)" >&2; exit 2; }
done

WORK="$(mktemp -d /tmp/mosaic-cvl.XXXXXX)"
trap 'rm -rf "$WORK"' EXIT
export MOSAIC_MODULES_DIR="$WORK/modules"
# Two experiment files: the shipped one with the quick schedule's trials per block replaced.
quick_schedules "$ROOT" "$WORK" "$SHORT" "$LONG" || { echo "container_vs_library.sh: could not write the experiment files" >&2; exit 1; }

# cpu_seconds OUT CMD...: runs CMD, prints its user + system seconds; OUT/trials.csv must appear.
cpu_seconds() {
  local out="$1"; shift
  /usr/bin/time -f "%U %S" -o "$WORK/time" "$@" >"$WORK/log" 2>&1 || { cat "$WORK/log" >&2; echo "container_vs_library.sh: $1 failed" >&2; exit 1; }
  [ -f "$out/trials.csv" ] || { echo "container_vs_library.sh: $1 wrote no trials.csv" >&2; exit 1; }
  awk '{printf "%.3f", $1 + $2}' "$WORK/time"
}
library() {  # library T OUT
  cpu_seconds "$2" "$BUILD/bin/mosaic_pendulum" --config "$WORK/pendulum_$1.yaml" --quick --seeds 1 --jobs 1 --out "$2"
}
container() {  # container T OUT
  cpu_seconds "$2" "$BUILD/bin/mosaic_container" --launch "$ROOT/launch_scripts/pendulum_single_process.yaml" --process all \
    --ns "cvl_$$" --domain "$DOMAIN" --config "$WORK/pendulum_$1.yaml" --quick --seeds 1 --learner-step "$STEP" --out "$2"
}

# Pretrains into the cache, not counted: once per schedule, since the cache key
# covers the experiment file's text (modules_key). (Until 2026-12-22 only the
# short schedule was warmed, so the first repetition's long container run
# also pretrained and counted that against the container.)
container "$SHORT" "$WORK/warm-s" >/dev/null
container "$LONG" "$WORK/warm-l" >/dev/null
median() { sort -g | awk '{v[NR] = $1} END {print (NR % 2) ? v[(NR + 1) / 2] : (v[NR / 2] + v[NR / 2 + 1]) / 2}'; }
: >"$WORK/lib" && : >"$WORK/con"
printf "%-4s %-28s %-28s %s\n" rep "library us/step (steps)" "container us/step (steps)" ratio
for r in $(seq 1 "$REPS"); do
  ls_="$(library "$SHORT" "$WORK/l$r-s")" ll="$(library "$LONG" "$WORK/l$r-l")"
  cs="$(container "$SHORT" "$WORK/c$r-s")" cl="$(container "$LONG" "$WORK/c$r-l")"
  ldn=$(( $(steps "$WORK/l$r-l") - $(steps "$WORK/l$r-s") )) cdn=$(( $(steps "$WORK/c$r-l") - $(steps "$WORK/c$r-s") ))
  cmp -s "$WORK/l$r-l/trials.csv" "$WORK/c$r-l/trials.csv" || { echo "container_vs_library.sh: the container's trials.csv differs from the library's" >&2; exit 1; }
  lu=$(awk -v a="$ll" -v b="$ls_" -v n="$ldn" 'BEGIN {printf "%.3f", (a - b) / n * 1e6}')
  cu=$(awk -v a="$cl" -v b="$cs" -v n="$cdn" 'BEGIN {printf "%.3f", (a - b) / n * 1e6}')
  echo "$lu" >>"$WORK/lib" && echo "$cu" >>"$WORK/con"
  printf "%-4s %-28s %-28s %.2fx\n" "$r" "$lu ($ldn)" "$cu ($cdn)" "$(awk -v a="$cu" -v b="$lu" 'BEGIN {print a / b}')"
done
lm="$(median <"$WORK/lib")" cm="$(median <"$WORK/con")"
echo "median: library $lm us per control step, container $cm us: $(awk -v a="$cm" -v b="$lm" 'BEGIN {printf "%.2f", a / b}')x (CPU time, user + system)"
