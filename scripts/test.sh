#!/usr/bin/env bash
# Installs what is missing, builds, and runs the whole test suite with ctest.
# CALDERA_SANITIZE=1 runs it on the AddressSanitizer + UndefinedBehaviorSanitizer build.
#
# The tests of `caldera submit` need a Slurm: as root this script installs Debian's slurm-wlm
# and munge when they are missing and starts a single-node Slurm on this host
# (scripts/slurm-local.sh), which it stops again at the end unless it was up before; those tests
# then fail, rather than skip, if Slurm stops answering. Where Slurm cannot start (not root, no
# packages) they are skipped with a message saying so. CALDERA_NO_SLURM=1 leaves Slurm alone.
set -euo pipefail
cd "$(dirname "$0")/.."
build=$(bash scripts/setup.sh)

started_slurm=
if [[ -z ${CALDERA_NO_SLURM:-} ]]; then
  if [[ $(id -u) -eq 0 ]]; then
    missing=()
    for p in slurm-wlm munge; do
      dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
    done
    if ((${#missing[@]})); then
      echo "test: installing ${missing[*]} for the Slurm tests" >&2
      DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends "${missing[@]}" > /dev/null ||
        { apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends "${missing[@]}" > /dev/null; } ||
        echo "test: could not install ${missing[*]}; the Slurm tests will be skipped" >&2
    fi
  fi
  was_up=
  bash scripts/slurm-local.sh status && was_up=1
  if conf=$(bash scripts/slurm-local.sh start 2> slurm-start.log); then
    export "${conf?}"
    export CALDERA_REQUIRE_SLURM=1
    [[ -n $was_up ]] || started_slurm=1  # one that ran before the tests keeps running after them
    rm -f slurm-start.log
  else
    echo "test: no Slurm could start here, so the Slurm tests will be skipped:" >&2
    cat slurm-start.log >&2
    rm -f slurm-start.log
  fi
fi

# Tests run one at a time: each may use every core, and OpenMP threads of two test processes
# spinning on the same two cores slow both by orders of magnitude.
status=0
ctest --test-dir "$build" --output-on-failure "$@" || status=$?
if [[ -n $started_slurm ]]; then bash scripts/slurm-local.sh stop || true; fi
exit $status
