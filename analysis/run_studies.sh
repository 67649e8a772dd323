#!/bin/bash
# Runs every study of the paper's figures and the stability maps, then regenerates their
# figures (docs/figures/) and tables (analysis/results/) from the catalogue. Rerun it after an
# interruption: done runs are cache hits, interrupted ones resume from their checkpoints.
#
#   bash analysis/run_studies.sh [CATALOG]      (default caldera.db; BUILD=build-dir, default build)
#
# The stability maps', the speed-accuracy chart's, Fig. 9's (both series), Fig. 10's, Fig. 11's,
# Eq. 36's, the load ringing's, the shallow, 2 mm, 1 mm, stiffer, viscosity and off-lattice
# theta-psi and the dilatancy cut-off runs use one thread each and run as many at once as there
# are cores (so their wall times are comparable); the other paper-resolution runs use every core
# one at a time.
# Only the figures (not the runs) are redone with ONLY_FIGURES=1.
set -euo pipefail
cd "$(dirname "$0")/.."
build=${BUILD:-build}
# The figure scripts find a study's runs with this binary (analysis/catalogue.py).
export CALDERA=${CALDERA:-$(realpath "$build")/caldera}
db=${1:-caldera.db}
cores=$(nproc)
# A table or listing is written under a temporary name and moved over the old one only when its
# script succeeds: a script that fails leaves the shipped file as it was.
into() {
  local target=$1 tmp="$1.tmp"
  shift
  if "$@" > "$tmp"; then mv "$tmp" "$target"; else rm -f "$tmp"; return 1; fi
}
if [[ -z ${ONLY_FIGURES:-} ]]; then
  status=0
  for study in stability_numerics stability_symplectic stability_material stability_material_separating \
      stability_material_symplectic \
      speed_accuracy_cs speed_accuracy_kilauea \
      paper_smoothing_eta paper_smoothing_ell paper_smoothing_dx_eta paper_smoothing_dx_ell paper_scaling \
      paper_kilauea paper_eq36 load_ringing load_ringing_ell paper_theta_psi_shallow paper_theta_psi_dx2 \
      paper_theta_psi_e5 paper_theta_psi_e20 paper_theta_psi_e100 paper_theta_psi_e100_slow theta_psi_viscosity \
      theta_psi_viscosity_dx2 dilatancy_cutoff dilatancy_cutoff_kilauea paper_theta_psi_dx2_half paper_theta_psi_dx1 \
      paper_theta_psi_dx1_full \
      theta_psi_jitter theta_psi_jitter_small theta_psi_jitter_dx2 speed_accuracy_cs_starts speed_series_cs \
      speed_series_cs_starts stiffness_series_cs; do
    "$build/caldera" run "workflows/$study.toml" --catalog "$db" --jobs "$cores" --set numerics.threads=1 \
      --no-progress > /dev/null || status=1
  done
  for study in paper_critical_state_box paper_trapdoor_load paper_theta_psi paper_load_depths paper_half_box; do
    "$build/caldera" run "workflows/$study.toml" --catalog "$db" --no-progress > /dev/null || status=1
  done
  # A failed stability run is a result of the map, not an error of this script.
  (( status == 0 )) || echo "some runs failed; the maps show why (caldera status --catalog $db)" >&2
fi
mkdir -p analysis/results docs/figures
/usr/bin/python3 analysis/stability_map.py "$db" docs/figures analysis/results > /dev/null
for spec in theta_psi theta_psi_e5 theta_psi_e20 theta_psi_e100 theta_psi_e100_slow theta_psi_shallow theta_psi_dx2 \
    theta_psi_viscosity theta_psi_viscosity_dx2 load_depths half_box theta_psi_dx2_half theta_psi_dx1 theta_psi_dx1_full \
    trapdoor_load; do
  into "analysis/results/$spec.md" \
    "$build/caldera" table "analysis/tables/$spec.toml" --catalog "$db" --format markdown
done
for study in paper_theta_psi paper_theta_psi_e5 paper_theta_psi_e20 paper_theta_psi_e100 paper_theta_psi_e100_slow \
    paper_theta_psi_shallow paper_theta_psi_dx2 paper_theta_psi_dx1_full; do
  name=${study#paper_}
  into "analysis/results/${name}_runs.txt" \
    /usr/bin/python3 analysis/theta_psi.py "$db" "docs/figures/$name.png" "$study" --fields "docs/figures/${name}_fields.png"
  into "analysis/results/${name}_surface.txt" /usr/bin/python3 analysis/surface_flow.py "$db" "$study"
done
# Where the artificial viscosity dissipates, at the study's and at 100 MPa's alpha c_s V.
for study in paper_theta_psi paper_theta_psi_e100; do
  into "analysis/results/${study#paper_}_viscous_where.txt" \
    /usr/bin/python3 analysis/viscous_where.py "$db" "$study"
done
# What the half box cost the critical-state box, against its full run (README, "The half box").
into analysis/results/half_box_against.md \
  "$build/caldera" estimate 'study = paper_half_box' --against scene.symmetry --catalog "$db" --format markdown \
  --metrics Fy_min_ratio,Fy_final_ratio,snapshot_0.theta,snapshot_1.theta,snapshot_2.theta,theta,snapshot_0.theta_extent,snapshot_1.theta_extent,snapshot_2.theta_extent,theta_extent
# The half boxes: their rows, to set beside the full boxes' (README, "The half box").
for study in paper_theta_psi_dx2_half paper_theta_psi_dx1; do
  into "analysis/results/${study#paper_}_runs.txt" \
    /usr/bin/python3 analysis/theta_psi.py "$db" "docs/figures/${study#paper_}.png" "$study"
done
# How each theta-psi run ended: the failures' depths and checks, the full boxes' asymmetry.
into analysis/results/theta_psi_health.txt \
  /usr/bin/python3 analysis/run_health.py "$db" paper_theta_psi paper_theta_psi_e5 paper_theta_psi_e20 paper_theta_psi_e100 \
  paper_theta_psi_e100_slow \
  paper_theta_psi_shallow paper_theta_psi_dx2 paper_theta_psi_dx2_half paper_theta_psi_dx1_full paper_theta_psi_dx1
/usr/bin/python3 analysis/surface_flow.py "$db" paper_theta_psi --figure docs/figures/theta_psi_surface.png > /dev/null
into analysis/results/theta_measures.md \
  /usr/bin/python3 analysis/theta_measures.py "$db" paper_theta_psi paper_theta_psi_e5 paper_theta_psi_e20 \
  paper_theta_psi_dx2 paper_theta_psi_dx1_full paper_theta_psi_shallow \
  --runs analysis/results/theta_measures_runs.txt
into analysis/results/theta_readings.md \
  /usr/bin/python3 analysis/theta_readings.py "$db" paper_theta_psi paper_theta_psi_e5 paper_theta_psi_e20 \
  paper_theta_psi_dx2 paper_theta_psi_dx1_full paper_theta_psi_shallow \
  --runs analysis/results/theta_readings_runs.txt
# theta from off-lattice starts beside the lattice's (README, "Where the particles started").
into analysis/results/theta_psi_jitter.md \
  /usr/bin/python3 analysis/theta_jitter.py "$db" --figure docs/figures/theta_psi_jitter.png
into analysis/results/theta_psi_jitter_small.md \
  /usr/bin/python3 analysis/theta_jitter.py "$db" --jitter theta_psi_jitter_small \
  --figure docs/figures/theta_psi_jitter_small.png
into analysis/results/theta_psi_jitter_dx2.md \
  /usr/bin/python3 analysis/theta_jitter.py "$db" --jitter theta_psi_jitter_dx2 --lattice paper_theta_psi_dx2 \
  --figure docs/figures/theta_psi_jitter_dx2.png
# The speed-accuracy chart's 4 mm run from off-lattice starts (README, "The speed-accuracy chart").
into analysis/results/speed_accuracy_cs_starts.md \
  /usr/bin/python3 analysis/start_spread.py "$db" speed_accuracy_cs_starts --theta-at 1
into analysis/results/speed_accuracy_cs_starts_final.md \
  /usr/bin/python3 analysis/start_spread.py "$db" speed_accuracy_cs_starts
into analysis/results/theta_psi_viscosity_runs.txt \
  /usr/bin/python3 analysis/theta_viscosity.py "$db" docs/figures/theta_psi_viscosity.png theta_psi_viscosity \
  theta_psi_viscosity_dx2
into analysis/results/load_depths_runs.txt \
  /usr/bin/python3 analysis/load_depths.py "$db" docs/figures/load_depths.png
into analysis/results/load_ringing.txt \
  /usr/bin/python3 analysis/ringing.py "$db" docs/figures/load_ringing.png --fields docs/figures/load_ringing_fields.png
into analysis/results/load_ringing_acoustic.txt /usr/bin/python3 analysis/acoustic.py "$db"
into analysis/results/load_ringing_ell.txt \
  /usr/bin/python3 analysis/ringing.py "$db" docs/figures/load_ringing_ell.png load_ringing_ell \
  --fields docs/figures/load_ringing_ell_fields.png
into analysis/results/load_depths_ringing.txt /usr/bin/python3 analysis/ringing.py "$db" - paper_load_depths
into analysis/results/load_depths_cutoff_runs.txt \
  /usr/bin/python3 analysis/load_depths.py "$db" docs/figures/load_depths_cutoff.png dilatancy_cutoff
# The load at the paper's step (README, "Results at the paper's resolution"), and two fields of
# its critical-state run: psi at 1 cm and the shear strain at the final 4 cm.
into analysis/results/trapdoor_load_runs.txt \
  /usr/bin/python3 analysis/load_curves.py docs/figures/load_curves.png --catalog "$db" --study paper_trapdoor_load \
    --at 0.01
/usr/bin/python3 analysis/plot_run.py paper_critical_state_box --catalog "$db" --snapshot 1 --field psi \
  --png docs/figures/critical_state_psi_1cm.png > /dev/null
/usr/bin/python3 analysis/plot_run.py paper_critical_state_box --catalog "$db" --snapshot -1 --field shear_strain \
  --png docs/figures/critical_state_shear_strain_4cm.png > /dev/null
into analysis/results/critical_state_fields.txt \
  /usr/bin/python3 analysis/fields.py "$db" docs/figures/critical_state_fields.png
into analysis/results/critical_state_fields_symplectic.txt \
  /usr/bin/python3 analysis/fields.py "$db" docs/figures/critical_state_fields_symplectic.png paper_half_box --symmetry full
into analysis/results/smoothing.txt \
  /usr/bin/python3 analysis/smoothing.py "$db" docs/figures/smoothing.png --recovery 0.001 0.01
into analysis/results/smoothing_dx.txt \
  /usr/bin/python3 analysis/smoothing.py "$db" docs/figures/smoothing_dx.png --series dx --recovery 0.001 0.01
# F/F0 over every displacement; theta at delta/H = 0.05 in both charts (1 cm in the sandbox, the
# paper's Fig. 4 displacement, and 50 m at Kilauea), and at the final displacement beside it
# (README, "The speed-accuracy chart").
/usr/bin/python3 analysis/speed_accuracy.py "$db" docs/figures/speed_accuracy_cs.png --theta-at 1 \
  --table analysis/results/speed_accuracy_cs.md > /dev/null
/usr/bin/python3 analysis/speed_accuracy.py "$db" /dev/null \
  --table analysis/results/speed_accuracy_cs_final.md > /dev/null
/usr/bin/python3 analysis/speed_accuracy.py "$db" docs/figures/speed_accuracy_kilauea.png speed_accuracy_kilauea \
  --theta-at 0 --table analysis/results/speed_accuracy_kilauea.md > /dev/null
/usr/bin/python3 analysis/speed_accuracy.py "$db" /dev/null speed_accuracy_kilauea \
  --table analysis/results/speed_accuracy_kilauea_final.md > /dev/null
# The trapdoor's speed as a series towards the quasi-static load (README, "The trapdoor's speed").
into analysis/results/speed_series_cs.md \
  /usr/bin/python3 analysis/speed_series.py "$db" docs/figures/speed_series_cs.png --starts speed_series_cs_starts
into analysis/results/speed_series_cs_estimate.md \
  "$build/caldera" estimate 'study = speed_series_cs' --along stages.lowering.speed --catalog "$db" --format markdown \
  --metrics snapshot_1.theta,snapshot_1.theta_extent,Fy_final_ratio
# Where a softer E stops mattering, at one viscous number (README, "A softer E").
into analysis/results/stiffness_series_cs.md \
  /usr/bin/python3 analysis/stiffness_series.py "$db" docs/figures/stiffness_series_cs.png
into analysis/results/scaling.txt /usr/bin/python3 analysis/scaling.py "$db" docs/figures/scaling.png
# The psi = 30 Kilauea run fails before 500 m (README, "Kilauea"): drawn at the last snapshot it
# wrote. The second figure is every run at 200 m, its second snapshot.
into analysis/results/kilauea.txt \
  /usr/bin/python3 analysis/kilauea.py "$db" docs/figures/kilauea.png --include-failed
into analysis/results/kilauea_200m.txt \
  /usr/bin/python3 analysis/kilauea.py "$db" docs/figures/kilauea_200m.png --include-failed --snapshot 1
into analysis/results/kilauea_cutoff.txt \
  /usr/bin/python3 analysis/kilauea.py "$db" docs/figures/kilauea_cutoff.png dilatancy_cutoff_kilauea --snapshot 1
into analysis/results/eq36.md /usr/bin/python3 analysis/eq36.py "$db" docs/figures/eq36.png
ls docs/figures analysis/results
