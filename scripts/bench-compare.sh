#!/bin/bash
# Compares two builds' step benchmarks side by side, for a machine whose speed drifts: the two
# binaries run in alternation, ROUNDS times each (each invocation the median of 3 repetitions),
# and the script prints every round's figures and their ratio, then the medians over the
# rounds. Read the ratio; the absolute figures move with the machine.
#
#   bash scripts/bench-compare.sh OLD/caldera_bench NEW/caldera_bench [FILTER] [ROUNDS]
#
# FILTER is a --benchmark_filter (default: the critical-state box on one thread with the Verlet
# list), ROUNDS defaults to 5. Prefix a binary with `taskset -c N` (quoted) to pin it to a core.
# CALDERA_BENCH_CACHE (default /tmp/caldera-bench-cache) keeps the lowered box between
# invocations; each binary checks that the cache was made for its scene and remakes it if not.
set -euo pipefail
[[ $# -ge 2 ]] || { sed -n 2,13p "$0" >&2; exit 2; }
old=$1
new=$2
filter=${3:-CriticalStateLowering/1/1/}
rounds=${4:-5}
export CALDERA_BENCH_CACHE=${CALDERA_BENCH_CACHE:-/tmp/caldera-bench-cache}
export OMP_WAIT_POLICY=${OMP_WAIT_POLICY:-ACTIVE}

# The median ns per particle-step of one invocation (the first benchmark the filter matches).
figure() {
  $1 --benchmark_filter="$filter" --benchmark_repetitions=3 --benchmark_report_aggregates_only=true 2>&1 |
    grep -m1 '_median' | grep -o 'ns_per_particle_step=[0-9.]*' | cut -d= -f2 || true
}
median() { printf '%s\n' "$@" | sort -g | awk '{a[NR] = $1} END {print (NR % 2 ? a[(NR + 1) / 2] : (a[NR / 2] + a[NR / 2 + 1]) / 2)}'; }

olds=() news=() ratios=()
for r in $(seq "$rounds"); do
  a=$(figure "$old")
  b=$(figure "$new")
  [[ -n $a && -n $b ]] || { echo "bench-compare: no figure for '$filter' (is it a step benchmark?)" >&2; exit 1; }
  ratio=$(awk -v a="$a" -v b="$b" 'BEGIN {printf "%.3f", b / a}')
  olds+=("$a") news+=("$b") ratios+=("$ratio")
  echo "round $r: old $a  new $b ns per particle-step  new/old $ratio"
done
echo "median over $rounds rounds: old $(median "${olds[@]}")  new $(median "${news[@]}")  new/old $(median "${ratios[@]}")"
