#!/bin/sh
# run_fuzz.sh BIN SECONDS SEEDS WORK [libFuzzer options...]
# One fuzz target for SECONDS seconds, starting from the checked-in seed
# corpus SEEDS (only read). What libFuzzer adds goes to WORK/corpus, emptied
# first, so that a run depends on the checked-in corpus alone; a finding's
# input is saved as WORK/findings/crash-* (or leak-, timeout-, oom-) and the
# exit status is non-zero. Rerun one input: BIN WORK/findings/crash-...
set -eu
bin=$1 seconds=$2 seeds=$3 work=$4
shift 4
[ -d "$seeds" ] || { echo "run_fuzz.sh: no seed corpus $seeds" >&2; exit 2; }
rm -rf "$work/corpus"
mkdir -p "$work/corpus" "$work/findings"
exec "$bin" -max_total_time="$seconds" -rss_limit_mb=2048 -timeout=10 -print_final_stats=1 \
  -artifact_prefix="$work/findings/" "$@" "$work/corpus" "$seeds"
