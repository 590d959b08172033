# Sourced by the side-by-side scripts of tests/bench (not run alone): what
# they share about the runs they compare.
#
# quick_schedules ROOT WORK T...: for each T, WORK/pendulum_T.yaml, the shipped
# experiment file with the quick schedule's trials per block set to T (the
# runs of two such files differ only in their number of control steps).
quick_schedules() {
  local root="$1" work="$2" t
  shift 2
  for t in "$@"; do
    awk -v t="$t" '/^quick_schedule:/ {q = 1} q && /^  trials_per_block:/ {sub(/[0-9]+/, t); q = 0} {print}' \
      "$root/launch_scripts/pendulum.yaml" >"$work/pendulum_$t.yaml"
    grep -q "^  trials_per_block: $t\b" "$work/pendulum_$t.yaml" || { echo "could not set trials_per_block to $t" >&2; return 1; }
  done
}
# steps OUT: the control steps of a run (the sum of trials.csv's column "steps").
steps() {
  awk -F, 'NR == 1 {for (i = 1; i <= NF; i++) if ($i == "steps") c = i; next} {s += $c} END {print s}' "$1/trials.csv"
}
