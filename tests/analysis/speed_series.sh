#!/bin/bash
# analysis/speed_series.py against a catalogue of three short runs of the small box at 1, 2 and
# 4 cm/s, and one of them from a start off the lattice: its estimate column is `caldera estimate
# --along stages.lowering.speed`'s, its held-out column is what `caldera estimate` gives once the
# slowest run is gone from the catalogue, it draws its figure, and it refuses a series whose runs
# differ in more than the speed. Fails on a script that no longer reads what the runs write.
#
#   tests/analysis/speed_series.sh CALDERA SOURCE_DIR
set -euo pipefail
caldera=$1
source_dir=$2
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
cd "$work"
export CALDERA=$caldera
fail() { echo "FAIL: $*" >&2; exit 1; }
cat > series.toml <<'TOML'
[study]
name = "series_smoke"
description = "the small box at three speeds"
[scene]
L = 0.1
H = 0.05
B = 0.04
dx = 0.005
[material]
model = "drucker-prager"
E = 1.0e6
softening = true
phi0 = 40.0
phir = 30.0
psi0 = 10.0
[stages.lowering]
delta_max = 0.003
[numerics]
threads = 1
[output]
snapshots = [0.001, 0.002]
[sweep]
stages.lowering.speed = [0.01, 0.02, 0.04]
TOML
"$caldera" run series.toml --catalog c.db --output runs --no-progress > /dev/null || fail "the series failed"
sed -e 's/^name = "series_smoke"/name = "series_smoke_starts"/' -e '/^\[sweep\]/,$d' series.toml > starts.toml
printf '[sweep]\nstages.lowering.speed = [0.01]\nscene.jitter = [0.1]\nscene.jitter_seed = [1]\n' >> starts.toml
"$caldera" run starts.toml --catalog c.db --output runs --no-progress > /dev/null || fail "the start's run failed"

/usr/bin/python3 "$source_dir/analysis/speed_series.py" c.db series.png --study series.toml --starts starts.toml \
  > series.md 2> series.err || fail "speed_series.py failed: $(cat series.err)"
[[ -s series.png ]] || fail "speed_series.py drew no figure"
rows() { grep -E '^\| [0-9a-f]{16} \| ' "$1"; }
[[ $(rows series.md | wc -l) == 4 ]] || fail "expected three series rows and one start row: $(cat series.md)"
# cell FILE ID N: the Nth column (1: the id) of the run's first row.
cell() { awk -F' \\| ' -v id="$2" -v n="$3" '$1 == "| " id { print $n; exit }' "$1"; }
# The estimate column is caldera's, each run's F_error in per cent.
"$caldera" estimate 'study = series_smoke' --along stages.lowering.speed --catalog c.db --format csv > est.csv \
  || fail "caldera estimate failed"
[[ $(tail -n +2 est.csv | wc -l) == 3 ]] || fail "caldera estimate gave no three rows: $(cat est.csv)"
tail -n +2 est.csv | while IFS=, read -r id study speed series partner error vs rest; do
  want=$(awk -v e="$error" 'BEGIN { printf "%.2f", 100 * e }')
  [[ $(cell series.md "$id" 12) == "$want" ]] || fail "run $id: the estimate column is not $want: $(cat series.md)"
done
# The held-out column: caldera's estimate of the same run once the slowest is not in the catalogue.
slowest=$(awk -F, '$3 == "0.01" { print $1 }' est.csv)
middle=$(awk -F, '$3 == "0.02" { print $1 }' est.csv)
fastest=$(awk -F, '$3 == "0.04" { print $1 }' est.csv)
[[ -n $slowest && -n $middle && -n $fastest ]] || fail "no run at each speed: $(cat est.csv)"
cp c.db held.db
python3 - held.db "$slowest" <<'PY'
import sqlite3, sys
con = sqlite3.connect(sys.argv[1])
con.execute("PRAGMA foreign_keys = ON")
assert con.execute("DELETE FROM runs WHERE id = ?", (sys.argv[2],)).rowcount == 1
con.commit()
PY
"$caldera" estimate 'study = series_smoke' --along stages.lowering.speed --catalog held.db --format csv > held.csv \
  || fail "caldera estimate without the slowest run failed"
for id in "$middle" "$fastest"; do
  want=$(awk -F, -v id="$id" '$1 == id { printf "%.2f", 100 * $6 }' held.csv)
  [[ -n $want && $(cell series.md "$id" 13) == "$want" ]] \
    || fail "run $id: the held-out column is not $want: $(cat series.md) $(cat held.csv)"
done
[[ $(cell series.md "$slowest" 13) == "—" && $(cell series.md "$slowest" 4) == "0.00" ]] \
  || fail "the slowest run's row is not its own reference: $(cat series.md)"
grep -q "^- at 1 cm/s the 2 starts' mean F/F0 differ by up to " series.md \
  || fail "speed_series.py's starts summary is missing: $(cat series.md)"
# A series whose runs differ in E as well is refused, naming the key.
sed -e 's/^name = "series_smoke"/name = "series_mixed"/' -e '/^\[sweep\]/,$d' series.toml > mixed.toml
printf '[[sweep.zip]]\nstages.lowering.speed = [0.01, 0.02, 0.04]\nmaterial.E = [1.0e6, 1.0e6, 2.0e6]\n' >> mixed.toml
"$caldera" run mixed.toml --catalog c.db --output runs --no-progress > /dev/null || fail "the mixed series failed"
if /usr/bin/python3 "$source_dir/analysis/speed_series.py" c.db mixed.png --study mixed.toml > mixed.md 2> mixed.err; then
  fail "speed_series.py took a series that differs in E"
fi
grep -q "differs from run .* in material.E, not only the speed" mixed.err \
  || fail "speed_series.py refused the series without naming material.E: $(cat mixed.err)"
[[ ! -e mixed.png ]] || fail "speed_series.py drew the refused series"
echo "speed_series.py read the series $slowest $middle $fastest"
