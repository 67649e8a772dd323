#!/usr/bin/env bash
# Installs what is missing, builds, and runs the quickstart study, printing its results.
set -euo pipefail
cd "$(dirname "$0")/.."
build=$(bash scripts/setup.sh)
exec "$build/caldera" run workflows/quickstart.toml "$@"
