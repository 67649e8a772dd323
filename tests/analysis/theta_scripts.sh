#!/bin/bash
# The theta-psi analysis scripts against a catalogue of one short run: theta_psi.py draws its
# figure and fields and prints the run's row, surface_flow.py prints the run's row with its
# figures in range and the extent region the fit itself took (caldera measure), viscous_where.py
# its viscous power's shares, and
# theta_measures.py counts the run at every setting, run_health.py says how each of three runs
# ended, theta_readings.py fits the run under each of its readings, and theta_jitter.py and
# start_spread.py set the run beside the same run from off-lattice starts. Fails on a script that
# no longer reads what the runs write.
#
#   tests/analysis/theta_scripts.sh CALDERA SOURCE_DIR
set -euo pipefail
caldera=$1
source_dir=$2
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
cd "$work"
cat > study.toml <<'TOML'
[study]
name = "analysis_smoke"
description = "one coarse associative run for the analysis scripts' test"

[scene]
L = 0.3
H = 0.1
B = 0.1
dx = 0.005
wall = "no-slip"

[material]
model = "drucker-prager"
rho = 1800.0
E = 1.0e6
nu = 0.3
phi0 = 20.0
psi0 = 20.0

[stages.geostatic]
init = "k0"

[stages.lowering]
speed = 0.05
delta_max = 0.004

[output]
snapshots = [0.002]
TOML
fail() { echo "FAIL: $*" >&2; exit 1; }
"$caldera" run study.toml --catalog c.db --output runs --no-progress > run.txt || fail "the run failed"
id=$("$caldera" run study.toml --dry-run --catalog c.db | grep -oE "^[0-9a-f]{16} " | tr -d " ")
[[ -n $id ]] || fail "no run id in the dry run"
export CALDERA=$caldera

/usr/bin/python3 "$source_dir/analysis/theta_psi.py" c.db out.png study.toml --fields fields.png > theta.txt \
  || fail "theta_psi.py failed"
[[ -s out.png && -s fields.png ]] || fail "theta_psi.py wrote no figure"
grep -q " $id\$" theta.txt || fail "theta_psi.py printed no row for $id: $(cat theta.txt)"

/usr/bin/python3 "$source_dir/analysis/surface_flow.py" c.db study.toml --figure surface.png --psi 20 > surface.txt \
  || fail "surface_flow.py failed"
[[ -s surface.png ]] || fail "surface_flow.py wrote no figure"
row=$(grep " $id\$" surface.txt) || fail "surface_flow.py printed no row for $id: $(cat surface.txt)"
# phi0 psi0 es/max n_ext n_left exx eyy dil/sh sin_psi vy_top vy_mid V vx_in run
read -r phi psi ratio n_ext n_left _ _ _ sin_psi _ _ speed _ _ <<< "$row"
[[ $phi == 20.0 && $psi == 20.0 && $sin_psi == 0.342 && $speed == 0.050 ]] \
  || fail "surface_flow.py's row does not give the run's parameters: $row"
awk -v r="$ratio" -v e="$n_ext" -v n="$n_left" 'BEGIN { exit !(r >= 0 && r <= 1 && e <= n && n > 0) }' \
  || fail "surface_flow.py's shares are out of range: $row"
# The script's side is the extent fit's own: as many particles above the threshold as the fit took.
fit_n=$("$caldera" measure "$id" --catalog c.db --format csv | tail -1 | cut -d, -f7)
[[ $n_left == "$fit_n" ]] || fail "surface_flow.py counts $n_left particles in the extent region, the fit took $fit_n"
# viscous_where.py: the three shares of the viscous power add up to one, the weights are positive.
/usr/bin/python3 "$source_dir/analysis/viscous_where.py" c.db study.toml > where.txt || fail "viscous_where.py failed"
row=$(grep " $id\$" where.txt) || fail "viscous_where.py printed no row for $id: $(cat where.txt)"
read -r phi psi s_patch s_band s_rest w_patch w_band _ <<< "$row"
[[ $phi == 20.0 && $psi == 20.0 ]] || fail "viscous_where.py's row does not give the run's parameters: $row"
awk -v a="$s_patch" -v b="$s_band" -v c="$s_rest" -v p="$w_patch" -v q="$w_band" \
  'BEGIN { s = a + b + c; exit !(a >= 0 && b > 0 && c >= 0 && s > 0.998 && s < 1.002 && p > 0 && q > 0) }' \
  || fail "viscous_where.py's shares or weights are out of range: $row"
/usr/bin/python3 "$source_dir/analysis/theta_measures.py" c.db study.toml --runs measures.txt > measures.md \
  || fail "theta_measures.py failed"
grep -q "^| extent, 0.25 of the largest strain | [01] | 0 | [01] |\$" measures.md \
  || fail "theta_measures.py printed no count for the target's fit: $(cat measures.md)"
grep -q "^| extent, 0.25 of the largest \\\\|ε_xy\\\\| | [01] | 0 | [01] |\$" measures.md \
  || fail "theta_measures.py printed no count for the |exy| extent fit: $(cat measures.md)"
grep -q " $id\$" measures.txt || fail "theta_measures.py wrote no angles for $id"
# The |exy| columns are caldera measure --strain xy's angles at the run's end: the extent fit's
# (csv field 11, theta_extent) and the top-20 fit's (field 6, theta).
last=$("$caldera" measure "$id" --catalog c.db --strain xy --format csv | tail -1)
for pair in extent0.25_xy:11 top20_xy:6; do
  name=${pair%:*}
  xy=$(cut -d, -f"${pair#*:}" <<< "$last")
  col=$(awk -v id="$id" -v name="$name" '$1 == "phi0" { for (i = 1; i <= NF; ++i) if ($i == name) c = i }
                                          $NF == id && c { printf "%.2f", $c }' measures.txt)
  [[ -n $col ]] || fail "theta_measures.py wrote no $name column: $(cat measures.txt)"
  [[ $col == "$(printf '%.2f' "$xy")" ]] || fail "theta_measures.py's $name angle is $col, caldera measure's $xy"
done

# A half box's fields are drawn whole, its right half the mirror of its left.
sed -e 's/^name = "analysis_smoke"/name = "analysis_smoke_half"/' -e 's/^dx = 0.005$/dx = 0.005\nsymmetry = "half"/' \
  study.toml > half.toml
grep -q '^symmetry = "half"$' half.toml || fail "the half box's study was not written"
"$caldera" run half.toml --catalog c.db --output runs_half --no-progress > half.txt || fail "the half box's run failed"
half_id=$("$caldera" run half.toml --dry-run --catalog c.db | grep -oE "^[0-9a-f]{16} " | tr -d " ")
/usr/bin/python3 "$source_dir/analysis/theta_psi.py" c.db half.png half.toml --fields half_fields.png > half_theta.txt \
  || fail "theta_psi.py failed on a half box"
[[ -s half_fields.png ]] || fail "theta_psi.py drew no half box's fields"
grep -q " $half_id\$" half_theta.txt || fail "theta_psi.py printed no row for the half box $half_id: $(cat half_theta.txt)"
# run_health.py: the done full box with its asymmetry, the half box without one, and a run that
# fails at once (a time step twenty times the stable one) with the check and place it failed.
sed -e 's/^name = "analysis_smoke"/name = "analysis_smoke_fail"/' study.toml > fail.toml
printf '\n[numerics]\ncfl = 2.0\n' >> fail.toml
if "$caldera" run fail.toml --catalog c.db --output runs_fail --no-progress > fail.txt 2>&1; then
  fail "the run with cfl = 2 did not fail"
fi
fail_id=$("$caldera" run fail.toml --dry-run --catalog c.db | grep -oE "^[0-9a-f]{16} " | tr -d " ")
/usr/bin/python3 "$source_dir/analysis/run_health.py" c.db study.toml half.toml fail.toml > health.txt \
  || fail "run_health.py failed"
asym=$("$caldera" query "id = '$id'" --columns asymmetry --catalog c.db --format csv | tail -1 | cut -d, -f4)
grep -qE "^  20\.0   20\.0        done   0\.00400 +- +- +- +[-+0-9.e]+ +[0-9.]+  $id\$" health.txt \
  || fail "run_health.py printed no done row with an asymmetry for $id: $(cat health.txt)"
awk -v id="$id" -v a="$asym" '$NF == id { found = 1; same = sprintf("%.2e", a) == $8 } END { exit !(found && same) }' \
  health.txt \
  || fail "run_health.py's asymmetry for $id is not the catalogue's $asym: $(cat health.txt)"
grep -qE "^  20\.0   20\.0        done   0\.00400 +- +- +- +- +-  $half_id\$" health.txt \
  || fail "run_health.py gave the half box $half_id an asymmetry: $(cat health.txt)"
grep -qE "^  20\.0   20\.0      failed   0\.00000 +speed +[0-9.]+ +[0-9.]+ +- +-  $fail_id\$" health.txt \
  || fail "run_health.py printed no failed row with its check for $fail_id: $(cat health.txt)"
grep -qx "1 failed" health.txt || fail "run_health.py did not count the failed run: $(cat health.txt)"

# theta_readings.py: its own reading is the run's theta, each reading gives a row, and a half box
# (one side only) is refused.
/usr/bin/python3 "$source_dir/analysis/theta_readings.py" c.db study.toml --runs readings.txt > readings.md \
  || fail "theta_readings.py failed"
# The one run is associative: each count of all the runs is the associative one.
for reading in eps_s plastic plastic_xy two_legs principal start; do
  grep -qE "^\| $reading \| ([01]) \| 0 \| \1 \| ([01]) \| 0 \| \2 \|\$" readings.md \
    || fail "theta_readings.py printed no $reading row: $(cat readings.md)"
done
# Every reading gives an angle: two_legs needs the snapshot at 2 mm as well as the final one.
awk -v id="$id" '$NF == id { found = 1; for (k = 3; k < NF; ++k) if ($k !~ /^-?[0-9]+\.[0-9]+$/) bad = 1 }
                 END { exit !(found && !bad) }' readings.txt \
  || fail "theta_readings.py gave $id a reading without an angle: $(cat readings.txt)"
theta=$("$caldera" query "id = '$id'" --columns theta --catalog c.db --format csv | tail -1 | cut -d, -f4)
awk -v id="$id" -v t="$theta" '$NF == id { found = 1; same = sprintf("%.2f", t) == $3 } END { exit !(found && same) }' \
  readings.txt || fail "theta_readings.py's own top-20 fit for $id is not the catalogue's theta $theta: $(cat readings.txt)"
if /usr/bin/python3 "$source_dir/analysis/theta_readings.py" c.db half.toml > half_readings.md \
  2> half_readings.err; then
  fail "theta_readings.py took a half box"
fi
grep -q "is a half box" half_readings.err || fail "theta_readings.py refused the half box without saying why"

# theta_jitter.py: the run from two off-lattice starts beside the run on the lattice; each
# column is the catalogue's angle, the mean and spread are theirs.
sed -e 's/^name = "analysis_smoke"/name = "analysis_smoke_jitter"/' -e 's/^dx = 0.005$/dx = 0.005\njitter = 0.1/' \
  study.toml > jitter.toml
printf '\n[sweep]\nscene.jitter_seed = [1, 2]\n' >> jitter.toml
grep -q '^jitter = 0.1$' jitter.toml || fail "the off-lattice study was not written"
"$caldera" run jitter.toml --catalog c.db --output runs_jitter --no-progress > jitter.txt || fail "the jittered runs failed"
mapfile -t jitter_ids < <("$caldera" run jitter.toml --dry-run --catalog c.db | grep -oE "^[0-9a-f]{16} " | tr -d " ")
(( ${#jitter_ids[@]} == 2 )) || fail "the off-lattice study has ${#jitter_ids[@]} runs, not 2"
/usr/bin/python3 "$source_dir/analysis/theta_jitter.py" c.db --jitter jitter.toml --lattice study.toml \
  --figure jitter.png > jitter.md || fail "theta_jitter.py failed"
[[ -s jitter.png ]] || fail "theta_jitter.py wrote no figure"
angle() { "$caldera" query "id = '$1'" --columns "$2" --catalog c.db --format csv | tail -1 | cut -d, -f4; }
for metric in theta theta_extent; do
  base=$(angle "$id" "$metric")
  a=$(angle "${jitter_ids[0]}" "$metric")
  b=$(angle "${jitter_ids[1]}" "$metric")
  want=$(awk -v l="$base" -v a="$a" -v b="$b" 'function abs(x) { return x < 0 ? -x : x }
    BEGIN { printf "| 20 | 20 | %.1f | %.1f | %.1f | %.1f | %.1f |", l, a, b, (a + b) / 2, abs(a - b) }')
  awk -v m="(\`$metric\`," -v w="$want" 'index($0, m) { on = 1; next } on && /^\| 20 \| 20 \|/ { found = ($0 == w); exit }
    END { exit !found }' jitter.md || fail "theta_jitter.py's $metric row is not $want: $(cat jitter.md)"
done
# The start and the seed both reach the box: each run's angle is its own.
awk -v a="$(angle "${jitter_ids[0]}" theta)" -v b="$(angle "${jitter_ids[1]}" theta)" -v l="$(angle "$id" theta)" \
  'BEGIN { exit !(a != l && b != l && a != b) }' \
  || fail "the lattice run and the two seeds do not give three top-20 angles"

# start_spread.py: the lattice run and one off-lattice start in one study (both cache hits of
# the runs above); each row's angles and differences are the catalogue's.
sed -e 's/^name = "analysis_smoke"/name = "analysis_smoke_starts"/' study.toml > starts.toml
printf '\n[[sweep.zip]]\nscene.jitter = [0.0, 0.1]\nscene.jitter_seed = [1, 1]\n' >> starts.toml
"$caldera" run starts.toml --dry-run --catalog c.db | grep -q "^2 runs of .*, 0 to execute$" \
  || fail "the starts study's runs are not the runs above: $("$caldera" run starts.toml --dry-run --catalog c.db)"
# The F/F0 curves' RMS difference, computed here on its own from the catalogue's load curves:
# each over its own F0, the off-lattice curve interpolated onto the lattice run's samples.
rms=$(python3 "$source_dir/tests/analysis/curve_difference.py" c.db "$id" "${jitter_ids[0]}" \
  | awk '{ printf "%.2f", 100 * $2 }') || fail "could not compute the F/F0 difference"
awk -v r="$rms" 'BEGIN { exit !(r > 0) }' || fail "the off-lattice run's F/F0 curve is the lattice run's ($rms %)"
# At the end and at the snapshot (2 mm): every cell of both rows, and the summary's distances.
for at in final 0; do
  if [[ $at == final ]]; then prefix=""; args=(); else prefix="snapshot_0."; args=(--theta-at 0); fi
  /usr/bin/python3 "$source_dir/analysis/start_spread.py" c.db starts.toml "${args[@]}" > starts.md \
    || fail "start_spread.py ${args[*]} failed"
  e=$(angle "$id" "${prefix}theta_extent"); t=$(angle "$id" "${prefix}theta"); f=$(angle "$id" Fy_final_ratio)
  je=$(angle "${jitter_ids[0]}" "${prefix}theta_extent"); jt=$(angle "${jitter_ids[0]}" "${prefix}theta")
  jf=$(angle "${jitter_ids[0]}" Fy_final_ratio)
  want=$(awk -v e="$e" -v t="$t" -v f="$f" -v id="$id" \
    'BEGIN { printf "| %s | 0 | – | %.2f | +0.00 | %.2f | +0.00 | 0.00 %% | %.4f |", id, e, t, f }')
  grep -qxF "$want" starts.md || fail "start_spread.py's lattice row ($at) is not $want: $(cat starts.md)"
  want=$(awk -v e="$je" -v t="$jt" -v f="$jf" -v le="$e" -v lt="$t" -v r="$rms" -v id="${jitter_ids[0]}" \
    'BEGIN { printf "| %s | 0.1 | 1 | %.2f | %+.2f | %.2f | %+.2f | %s %% | %.4f |", id, e, e - le, t, t - lt, r, f }')
  grep -qxF "$want" starts.md || fail "start_spread.py's off-lattice row ($at) is not $want: $(cat starts.md)"
  want=$(awk -v je="$je" -v e="$je" -v le="$e" -v jt="$jt" -v lt="$t" -v r="$rms" 'function abs(x) { return x < 0 ? -x : x }
    BEGIN { printf "lies at most %.2f° from the lattice run\x27s; θ top-20 spreads 0.00° and lies at most %.2f° from it; the F/F0 curve differs from the lattice run\x27s by at most %s %% RMS", abs(je - le), abs(jt - lt), r }')
  grep -q "^Over the 1 off-lattice run: " starts.md && grep -qF "$want" starts.md \
    || fail "start_spread.py's summary ($at) does not say: $want: $(cat starts.md)"
done

# A lattice run catalogued before scene.wall existed has no row for it and counts at its default
# (caldera params --format json): theta_jitter.py gives the same table. A parameter that really
# differs is refused, by name.
cp c.db old.db
python3 - old.db "$id" <<'PY'
import sqlite3, sys
con = sqlite3.connect(sys.argv[1])
assert con.execute("DELETE FROM parameters WHERE run_id = ? AND key = 'scene.wall'", (sys.argv[2],)).rowcount == 1
con.commit()
PY
/usr/bin/python3 "$source_dir/analysis/theta_jitter.py" old.db --jitter jitter.toml --lattice study.toml > old.md \
  || fail "theta_jitter.py refused a lattice run without the scene.wall row"
cmp -s jitter.md old.md || fail "theta_jitter.py's table changed without the row: $(diff jitter.md old.md)"
python3 - old.db "$id" <<'PY'
import sqlite3, sys
con = sqlite3.connect(sys.argv[1])
con.execute("INSERT INTO parameters (run_id, key, value, kind) VALUES (?, 'scene.wall', 'free-slip', 'text')", (sys.argv[2],))
con.commit()
PY
if /usr/bin/python3 "$source_dir/analysis/theta_jitter.py" old.db --jitter jitter.toml --lattice study.toml \
  > old.md 2> old.err; then
  fail "theta_jitter.py took a lattice run with other walls"
fi
grep -q "differs from .* in scene.wall, not only in where it started" old.err \
  || fail "theta_jitter.py refused the run without naming scene.wall: $(cat old.err)"

# Every script reads a run's parameters through load_runs, which takes a missing physics row at
# its default: without the rows of three parameters the scripts index (scene.symmetry,
# material.c, analysis.extent_fraction) theta_psi.py, surface_flow.py and run_health.py print
# what they printed with them.
cp c.db bare.db
python3 - bare.db "$id" <<'PY'
import sqlite3, sys
con = sqlite3.connect(sys.argv[1])
for key in ("scene.symmetry", "material.c", "analysis.extent_fraction"):
    assert con.execute("DELETE FROM parameters WHERE run_id = ? AND key = ?", (sys.argv[2], key)).rowcount == 1
con.commit()
PY
/usr/bin/python3 "$source_dir/analysis/theta_psi.py" bare.db out.png study.toml --fields fields.png > bare_theta.txt \
  || fail "theta_psi.py failed on a run without three parameters' rows"
cmp -s theta.txt bare_theta.txt || fail "theta_psi.py's output changed without the rows: $(diff theta.txt bare_theta.txt)"
/usr/bin/python3 "$source_dir/analysis/surface_flow.py" bare.db study.toml --psi 20 > bare_surface.txt \
  || fail "surface_flow.py failed on a run without three parameters' rows"
cmp -s <(grep " $id\$" surface.txt) <(grep " $id\$" bare_surface.txt) \
  || fail "surface_flow.py's row changed without the rows: $(diff surface.txt bare_surface.txt)"
/usr/bin/python3 "$source_dir/analysis/run_health.py" bare.db study.toml half.toml fail.toml > bare_health.txt \
  || fail "run_health.py failed on a run without three parameters' rows"
cmp -s health.txt bare_health.txt || fail "run_health.py's output changed without the rows: $(diff health.txt bare_health.txt)"

echo "theta_psi.py, surface_flow.py, theta_measures.py, run_health.py, theta_readings.py, theta_jitter.py and start_spread.py read run $id," \
  "theta_psi.py the half box $half_id"
