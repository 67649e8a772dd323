#!/bin/bash
# The series scripts against catalogues of short runs of the small box. analysis/speed_series.py,
# on three runs at 1, 2.5 and 4 cm/s and one of them from a start off the lattice: its estimate
# column, its own arithmetic, is `caldera estimate --along stages.lowering.speed`'s, its held-out
# column is what `caldera estimate` gives once the slowest run is gone from the catalogue, its
# mean shift is the one computed here, it draws its figure, and it refuses a series whose runs
# differ in more than the speed. analysis/stiffness_series.py,
# on two runs at one viscous number and a start of the stiffer: the stiffer run is the
# reference, the start is set against its own E's run, and a run at another viscous number is
# refused. Fails on a script that no longer reads what the runs write.
#
#   tests/analysis/series_scripts.sh CALDERA SOURCE_DIR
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
stages.lowering.speed = [0.01, 0.025, 0.04]
TOML
"$caldera" run series.toml --catalog c.db --output runs --no-progress > /dev/null || fail "the series failed"
sed -e 's/^name = "series_smoke"/name = "series_smoke_starts"/' -e '/^\[sweep\]/,$d' series.toml > starts.toml
printf '[sweep]\nstages.lowering.speed = [0.01, 0.025]\nscene.jitter = [0.1]\nscene.jitter_seed = [1]\n' >> starts.toml
"$caldera" run starts.toml --catalog c.db --output runs --no-progress > /dev/null || fail "the starts' runs failed"

/usr/bin/python3 "$source_dir/analysis/speed_series.py" c.db series.png --study series.toml --starts starts.toml \
  > series.md 2> series.err || fail "speed_series.py failed: $(cat series.err)"
[[ -s series.png ]] || fail "speed_series.py drew no figure"
rows() { grep -E '^\| [0-9a-f]{16} \| ' "$1"; }
[[ $(rows series.md | wc -l) == 5 ]] || fail "expected three series rows and two start rows: $(cat series.md)"
# cell FILE ID N: the Nth column (1: the id) of the run's first row.
cell() { awk -F' \\| ' -v id="$2" -v n="$3" '$1 == "| " id { print $n; exit }' "$1"; }
# The estimate column is caldera's, each run's F_error in per cent (2.5 cm/s is the slowest's
# partner, at a factor of 1/1.5).
"$caldera" estimate 'study = series_smoke' --along stages.lowering.speed --catalog c.db --format csv > est.csv \
  || fail "caldera estimate failed"
[[ $(tail -n +2 est.csv | wc -l) == 3 ]] || fail "caldera estimate gave no three rows: $(cat est.csv)"
tail -n +2 est.csv | while IFS=, read -r id study speed series partner error vs rest; do
  [[ $partner == 0.025 ]] || fail "run $id: the partner is $partner, not 0.025: $(cat est.csv)"
  want=$(awk -v e="$error" 'BEGIN { printf "%.2f", 100 * e }')
  [[ $(cell series.md "$id" 14) == "$want" ]] || fail "run $id: the estimate column is not $want: $(cat series.md)"
done
# The held-out column: caldera's estimate of the same run once the slowest is not in the catalogue.
slowest=$(awk -F, '$3 == "0.01" { print $1 }' est.csv)
middle=$(awk -F, '$3 == "0.025" { print $1 }' est.csv)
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
  [[ -n $want && $(cell series.md "$id" 15) == "$want" ]] \
    || fail "run $id: the held-out column is not $want: $(cat series.md) $(cat held.csv)"
done
# The middle run's mean shift, computed here from the catalogue: its F/F0 (interpolated) less the
# slowest's, over the slowest's samples past the longest ramp, the fastest's (pi V^2 / (0.4 g) at
# 4 cm/s; the middle run's own is shorter).
lo=$(awk 'BEGIN { printf "%.17g", 3.141592653589793 * 0.04 * 0.04 / (0.4 * 9.81) }')
shift=$(python3 "$source_dir/tests/analysis/curve_difference.py" c.db "$slowest" "$middle" --from "$lo" \
  | awk '{ printf "%.2f", 100 * $1 }') || fail "could not compute the mean shift"
[[ $(cell series.md "$middle" 5) == "$shift" ]] || fail "the middle run's mean shift is not $shift: $(cat series.md)"
# Each start's estimate from its own start's runs is caldera's for that series (the two starts,
# at 1 and 2.5 cm/s, are one series along the speed).
"$caldera" estimate 'study = series_smoke_starts' --along stages.lowering.speed --catalog c.db --format csv \
  > starts_est.csv || fail "caldera estimate of the starts failed"
[[ $(tail -n +2 starts_est.csv | wc -l) == 2 ]] || fail "caldera estimate gave no two start rows: $(cat starts_est.csv)"
tail -n +2 starts_est.csv | while IFS=, read -r id study speed series partner error vs rest; do
  want=$(awk -v e="$error" 'BEGIN { printf "%.2f", 100 * e }')
  [[ $(cell series.md "$id" 6) == "$want" ]] || fail "start run $id: its estimate is not $want: $(cat series.md)"
done
[[ $(cell series.md "$slowest" 15) == "—" && $(cell series.md "$slowest" 5) == "0.00" ]] \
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

# stiffness_series.py: E = 1 and 4 MPa at 2 and 1 cm/s (one viscous number), and the 1 MPa run
# from a start off the lattice, which is set against the 1 MPa lattice run, not the stiffest.
sed -e 's/^name = "series_smoke"/name = "stiffness_smoke"/' -e '/^\[sweep\]/,$d' series.toml > stiff.toml
printf '[[sweep.zip]]\nmaterial.E = [1.0e6, 4.0e6, 1.0e6]\nstages.lowering.speed = [0.02, 0.01, 0.02]\n' >> stiff.toml
printf 'scene.jitter = [0.0, 0.0, 0.1]\nscene.jitter_seed = [1, 1, 1]\n' >> stiff.toml
"$caldera" run stiff.toml --catalog c.db --output runs --no-progress > /dev/null || fail "the stiffness series failed"
/usr/bin/python3 "$source_dir/analysis/stiffness_series.py" c.db stiff.png --study stiff.toml > stiff.md 2> stiff.err \
  || fail "stiffness_series.py failed: $(cat stiff.err)"
[[ -s stiff.png ]] || fail "stiffness_series.py drew no figure"
[[ $(rows stiff.md | wc -l) == 3 ]] || fail "expected two lattice rows and one start row: $(cat stiff.md)"
stiff_ids=($("$caldera" run stiff.toml --dry-run --catalog c.db | grep -oE "^[0-9a-f]{16} "))
[[ ${#stiff_ids[@]} == 3 ]] || fail "no three ids in the stiffness series' dry run"
# The stiffer lattice run is its own reference: every window zero.
[[ $(cell stiff.md "${stiff_ids[1]}" 4) == "lattice" && $(cell stiff.md "${stiff_ids[1]}" 6) == "+0.00, 0.00" ]] \
  || fail "the stiffest run is not the reference: $(cat stiff.md)"
[[ $(cell stiff.md "${stiff_ids[0]}" 6) != "+0.00, 0.00" ]] || fail "the softer run equals the stiffer: $(cat stiff.md)"
[[ $(cell stiff.md "${stiff_ids[2]}" 4) == "0.1 dx, seed 1" ]] || fail "the start's row is missing: $(cat stiff.md)"
# The start's last window (delta 1.5-3 mm), computed here: its F/F0 less the 1 MPa lattice run's.
window=$(python3 "$source_dir/tests/analysis/curve_difference.py" c.db "${stiff_ids[0]}" "${stiff_ids[2]}" \
  --from-fraction 0.5 | awk '{ printf "%+.2f, %.2f", 100 * $1, 100 * $2 }') || fail "could not compute the start's window"
[[ $(cell stiff.md "${stiff_ids[2]}" 9) == "$window" ]] \
  || fail "the start's last window is not $window against its own E's run: $(cat stiff.md)"
# theta at each snapshot is the catalogue's.
want=$("$caldera" query "study = stiffness_smoke" --catalog c.db --columns snapshot_0.theta --format csv \
  | awk -F, -v id="${stiff_ids[0]}" '$1 == id { printf "%.2f", $4 }')
[[ -n $want && $(cell stiff.md "${stiff_ids[0]}" 10) == "$want" ]] \
  || fail "the softer run's first theta is not the catalogue's $want: $(cat stiff.md)"
# A run at another viscous number is refused, naming it.
sed -e 's/^name = "series_smoke"/name = "stiffness_mixed"/' -e '/^\[sweep\]/,$d' series.toml > stiff_mixed.toml
printf '[[sweep.zip]]\nmaterial.E = [1.0e6, 4.0e6]\nstages.lowering.speed = [0.02, 0.02]\n' >> stiff_mixed.toml
"$caldera" run stiff_mixed.toml --catalog c.db --output runs --no-progress > /dev/null || fail "the mixed stiffness series failed"
if /usr/bin/python3 "$source_dir/analysis/stiffness_series.py" c.db stiff_mixed.png --study stiff_mixed.toml \
  > /dev/null 2> stiff_mixed.err; then
  fail "stiffness_series.py took runs at two viscous numbers"
fi
grep -q "viscous_number is .*, the stiffest run's .*; the series keeps one" stiff_mixed.err \
  || fail "stiffness_series.py refused the runs without saying why: $(cat stiff_mixed.err)"
echo "speed_series.py read the series $slowest $middle $fastest; stiffness_series.py ${stiff_ids[*]}"
