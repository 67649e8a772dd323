#!/usr/bin/env bash
# Installs what is missing, builds, runs the quickstart study (printing its results into the
# terminal and its results file into runs/quickstart/), then draws its figures as PNG.
set -euo pipefail
cd "$(dirname "$0")/.."
build=$(bash scripts/setup.sh)
"$build/caldera" run workflows/quickstart.toml --output runs/quickstart "$@"
echo
echo "figures:"
/usr/bin/python3 analysis/plot_run.py runs/quickstart/results.h5
