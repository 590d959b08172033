#!/usr/bin/env bash
# Two whole commands timed in turn, pair by pair (A B A B ...), with GNU time:
# wall, user + system CPU and peak RSS of each run, their medians, and the
# median of the per-pair ratios A/B (pairing keeps the ratio meaningful when
# a shared machine's speed drifts during the measurement).
#
#   tests/bench/ab.sh [-n PAIRS] [--warmup W] 'COMMAND_A' 'COMMAND_B'
#
# Each command is one string run by sh -c (so it may set variables, remove an
# output folder first, or redirect); its output goes to /dev/null. A run that
# exits non-zero stops the measurement with its output shown. Needs GNU time
# (/usr/bin/time, Debian package time). The README's whole-run figures
# ("container / library", the walker's, the security cost) are of this kind.
set -euo pipefail

PAIRS=5 WARMUP=1
while [ $# -gt 0 ]; do
  case "$1" in
    -n) PAIRS="$2"; shift 2 ;;
    --warmup) WARMUP="$2"; shift 2 ;;
    -h|--help) sed -n '2,13p' "$0" | sed 's/^# \{0,1\}//'; exit 0 ;;
    --) shift; break ;;
    -*) echo "ab.sh: unknown option '$1' (see --help)" >&2; exit 2 ;;
    *) break ;;
  esac
done
[ $# -eq 2 ] || { echo "ab.sh: give two commands, A and B, each as one string (see --help)" >&2; exit 2; }
for v in "$PAIRS" "$WARMUP"; do
  case "$v" in ''|*[!0-9]*) echo "ab.sh: -n and --warmup take non-negative integers" >&2; exit 2 ;; esac
done
[ "$PAIRS" -ge 1 ] || { echo "ab.sh: -n must be at least 1" >&2; exit 2; }
[ -x /usr/bin/time ] || { echo "ab.sh: needs GNU time (apt-get install time)" >&2; exit 2; }
A="$1" B="$2"
WORK="$(mktemp -d /tmp/mosaic-ab.XXXXXX)"
trap 'rm -rf "$WORK"' EXIT

# run NAME CMD: one timed run; appends "wall cpu peak_mb" to $WORK/NAME.
run() {
  if ! /usr/bin/time -f "%e %U %S %M" -o "$WORK/t" sh -c "$2" >"$WORK/log" 2>&1; then
    cat "$WORK/log" >&2
    echo "ab.sh: command $1 failed: $2" >&2
    exit 1
  fi
  awk '{printf "%.3f %.3f %.1f\n", $1, $2 + $3, $4 / 1024}' "$WORK/t" >>"$WORK/$1"
}
for _ in $(seq 1 "$WARMUP"); do run warmA "$A"; run warmB "$B"; done
for _ in $(seq 1 "$PAIRS"); do run A "$A"; run B "$B"; done

paste -d' ' "$WORK/A" "$WORK/B" | awk '
  function median(v, n,   i, j, t) {
    for (i = 2; i <= n; i++) for (j = i; j > 1 && v[j - 1] > v[j]; j--) { t = v[j]; v[j] = v[j - 1]; v[j - 1] = t }
    return n % 2 ? v[(n + 1) / 2] : (v[n / 2] + v[n / 2 + 1]) / 2
  }
  { n++; aw[n] = $1; ac[n] = $2; am[n] = $3; bw[n] = $4; bc[n] = $5; bm[n] = $6
    rw[n] = $4 > 0 ? $1 / $4 : 0; rc[n] = $5 > 0 ? $2 / $5 : 0
    printf "pair %d: A wall %.3f s cpu %.3f s peak %.1f MB | B wall %.3f s cpu %.3f s peak %.1f MB\n", n, $1, $2, $3, $4, $5, $6 }
  END {
    printf "median: A wall %.3f s, cpu %.3f s, peak %.1f MB; B wall %.3f s, cpu %.3f s, peak %.1f MB\n",
      median(aw, n), median(ac, n), median(am, n), median(bw, n), median(bc, n), median(bm, n)
    printf "A/B (median of the %d pairs): wall %.3f, cpu %.3f\n", n, median(rw, n), median(rc, n)
  }'
