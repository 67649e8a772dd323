#!/bin/bash
# The analysis scripts on bad input: a missing, folder, empty, non-SQLite or foreign catalogue,
# an unknown study, an output path in a missing folder or under a file, and a results file or
# report that is not one. Each must exit with status 1 and one line "error: ..." that names the
# file and what was expected, print no Python traceback, and write nothing.
#
#   tests/analysis/bad_input.sh CALDERA SOURCE_DIR
set -euo pipefail
caldera=$1
source_dir=$2
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
cd "$work"
export CALDERA=$caldera
fail() { echo "FAIL: $*" >&2; exit 1; }

mkdir folder out
printf 'not a database\n' > text.db
: > empty.db
/usr/bin/python3 -c 'import sqlite3; c = sqlite3.connect("foreign.db"); c.execute("CREATE TABLE t (x)"); c.commit()'
/usr/bin/python3 -c 'import json; json.dump({"metrics": {}}, open("report.json", "w"))'

# expect_refused EXPECTED SCRIPT ARGS...: status 1, stderr one line with EXPECTED, no traceback,
# and the folder out/ (where every output below would go) still empty.
expect_refused() {
  local expected=$1 script=$2
  shift 2
  local status=0
  /usr/bin/python3 "$source_dir/analysis/$script" "$@" > stdout.txt 2> stderr.txt || status=$?
  [[ $status == 1 ]] || fail "$script $*: exit status $status, expected 1: $(cat stderr.txt)"
  ! grep -q Traceback stderr.txt || fail "$script $*: a traceback: $(cat stderr.txt)"
  [[ $(grep -c . stderr.txt) == 1 ]] || fail "$script $*: expected one line on stderr: $(cat stderr.txt)"
  grep -qF -- "$expected" stderr.txt || fail "$script $*: expected '$expected', got: $(cat stderr.txt)"
  [[ -z $(ls -A out) ]] || fail "$script $*: wrote $(ls -A out)"
}

for script in theta_psi.py scaling.py eq36.py speed_series.py stiffness_series.py; do
  expect_refused "error: nothing.db: no catalogue here" "$script" nothing.db out/f.png
  expect_refused "error: folder: is a folder; expected the catalogue's file" "$script" folder out/f.png
  expect_refused "error: empty.db: an empty file, not a catalogue yet" "$script" empty.db out/f.png
  expect_refused "error: text.db: not a catalogue (not an SQLite database)" "$script" text.db out/f.png
  expect_refused "error: foreign.db: not a caldera catalogue (no such table: runs" "$script" foreign.db out/f.png
done
# A real catalogue (one geostatic run, a fraction of a second) and a study that is not there.
printf '[scene]\nL = 0.1\nH = 0.05\nB = 0.04\ndx = 0.005\n[stages.lowering]\nenabled = false\n' > s.toml
"$caldera" run s.toml --catalog c.db --output runs --no-progress > /dev/null || fail "the run failed"
expect_refused "error: no_such_study: no such study (expected a study file, or the name of one in" \
  theta_psi.py c.db out/f.png no_such_study
# A study file caldera refuses: its own message comes through, naming the file and the key.
printf '[scene]\ndz = 0.004\n' > bad.toml
expect_refused "error: caldera run bad.toml --dry-run --catalog c.db: caldera: error: bad.toml:2: unknown key 'scene.dz'" \
  theta_psi.py c.db out/f.png bad.toml
# Output paths are checked before anything is read or drawn.
expect_refused "error: out/missing/f.png: the folder $work/out/missing does not exist; create it first" \
  theta_psi.py nothing.db out/missing/f.png
expect_refused "error: text.db/f.png: $work/text.db is a file, not a folder" theta_psi.py nothing.db text.db/f.png
expect_refused "error: out/missing/t.md: the folder $work/out/missing does not exist" \
  speed_accuracy.py nothing.db out/f.png --table out/missing/t.md
expect_refused "error: text.db/fig: $work/text.db is a file, not a folder" stability_map.py nothing.db text.db/fig out
# Results files and reports.
expect_refused "error: nothing.h5: no results file here" plot_run.py nothing.h5 --out out
expect_refused "error: text.db: not a results file" plot_run.py text.db --out out
expect_refused "error: text.db: not a results file" load_curves.py out/f.png text.db
expect_refused "error: report.json: missing key 'parameters'; expected a \`caldera run --format json\` report" \
  geostatic_table.py report.json
expect_refused "error: text.db: cannot read a \`caldera run --format json\` report" geostatic_table.py text.db
# The scripts that read their arguments themselves answer --help as argparse does: usage, status 0.
for script in geostatic_table.py load_depths.py run_health.py stability_map.py; do
  status=0
  /usr/bin/python3 "$source_dir/analysis/$script" --help > stdout.txt 2> stderr.txt || status=$?
  [[ $status == 0 ]] || fail "$script --help: exit status $status: $(cat stderr.txt)"
  grep -q . stdout.txt || fail "$script --help: no usage printed"
done
# Settings a figure script must take though its paper study does not use them: a residual friction
# angle left to its derived default (phi0), and psi0 = 0, whose bands Eq. 36 never has meet.
printf '[scene]\nL = 0.1\nH = 0.05\nB = 0.04\ndx = 0.005\n[material]\nmodel = "drucker-prager"\n[stages.lowering]\ndelta_max = 0.001\n[numerics]\nthreads = 1\n' > dp.toml
"$caldera" run dp.toml --catalog c.db --output dp_runs --no-progress > /dev/null || fail "the Drucker-Prager run failed"
/usr/bin/python3 "$source_dir/analysis/eq36.py" c.db out/eq36.png dp.toml > stdout.txt 2> stderr.txt ||
  fail "eq36.py at psi0 = 0: $(cat stderr.txt)"
grep -q "vertical bands never meet" stdout.txt || fail "eq36.py at psi0 = 0: $(cat stdout.txt)"
/usr/bin/python3 "$source_dir/analysis/acoustic.py" c.db dp.toml > stdout.txt 2> stderr.txt ||
  fail "acoustic.py without material.phir: $(cat stderr.txt)"
grep -q "φr = 30°" stdout.txt || fail "acoustic.py: the residual angle is not phi0's: $(cat stdout.txt)"
# A study's runs from the catalogue: the options refused when half given or at odds, then drawn.
rm -f out/*
expect_refused "error: --catalog and --study go together" load_curves.py out/f.png --catalog c.db
printf '[scene]\nL = 0.1\nH = 0.05\nB = 0.04\ndx = 0.005\n[material]\nnu = 0.25\n[stages.lowering]\nenabled = false\n' > none.toml
expect_refused "error: c.db: holds no run of study none.toml" load_curves.py out/f.png --catalog c.db --study none.toml
expect_refused "error: c.db: study none.toml has 0 done runs" plot_run.py none.toml --catalog c.db --png out/f.png
expect_refused "error: --png names the one file written" plot_run.py dp.toml --catalog c.db --png out/f.png --out out
mkdir drawn
/usr/bin/python3 "$source_dir/analysis/load_curves.py" drawn/curves.png --catalog c.db --study dp.toml --at 0.0005 \
  > stdout.txt 2> stderr.txt || fail "load_curves.py --study: $(cat stderr.txt)"
[[ -s drawn/curves.png ]] || fail "load_curves.py --study drew nothing"
grep -q "F/F0 at 0.05 cm" stdout.txt || fail "load_curves.py --at: no column: $(cat stdout.txt)"
[[ $(grep -c "dp_runs/results.h5" stdout.txt) == 1 ]] || fail "load_curves.py --study: $(cat stdout.txt)"
/usr/bin/python3 "$source_dir/analysis/plot_run.py" dp.toml --catalog c.db --field psi --png drawn/psi.png \
  > stdout.txt 2> stderr.txt || fail "plot_run.py --png: $(cat stderr.txt)"
[[ $(ls drawn) == $'curves.png\npsi.png' ]] || fail "plot_run.py --png: wrote $(ls drawn)"
echo "every bad input refused"
