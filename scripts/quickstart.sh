#!/usr/bin/env bash
# Installs what is missing, builds, runs the quickstart study (printing its results; a second
# time it is a cache hit and prints what the catalogue holds), then draws its figures as PNG
# beside its results file.
set -euo pipefail
cd "$(dirname "$0")/.."
build=$(bash scripts/setup.sh)
report=$(mktemp)
trap 'rm -f "$report"' EXIT
"$build/caldera" run workflows/quickstart.toml "$@" | tee "$report"
results=$(awk '$1 == "results" { print $2 }' "$report" | tail -n 1)
if [[ -n $results ]]; then
  echo
  echo "figures:"
  /usr/bin/python3 analysis/plot_run.py "$results"
fi
