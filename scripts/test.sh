#!/usr/bin/env bash
# Installs what is missing, builds, and runs the whole test suite with ctest.
# CALDERA_SANITIZE=1 runs it on the AddressSanitizer + UndefinedBehaviorSanitizer build.
set -euo pipefail
cd "$(dirname "$0")/.."
build=$(bash scripts/setup.sh)
# Tests run one at a time: each may use every core, and OpenMP threads of two test processes
# spinning on the same two cores slow both by orders of magnitude.
exec ctest --test-dir "$build" --output-on-failure "$@"
