#!/usr/bin/python3
"""Where the artificial viscosity dissipates, for each done run of a study of the theta-psi kind
(default paper_theta_psi), from its final snapshot's viscous_dissipation field (README,
"Results files"): in the patch under the surface above the trapdoor's centre, in the band the
25 % extent fit takes in, and in the rest of the soil, on the left side above the base (the
side the fits take).

    /usr/bin/python3 analysis/viscous_where.py CATALOG [STUDY]

The patch is surface_flow.py's: the soil within 0.05 B of the centre line and 0.15 H of the
surface. The band is the left side's soil above analysis.extent_fraction of its largest
accumulated shear strain eps_s, outside the patch. One row per run:
- share_patch, share_band, share_rest: each region's part of the left side's viscous power in
  the snapshot's last step (the field times each particle's volume m/rho, summed);
- visc/work in the patch and the band: the region's mean viscous power per volume over its mean
  p eps_s / t, with p the mean stress's magnitude and t the time since the lowering began. The
  latter is a scale of the stress power the region's soil has carried, on average, to shear as
  far as it has; the ratio is how much the viscosity weighs in that region's work.
Runs whose snapshots predate the field are listed as lacking it. Needs Debian's python3-h5py and
python3-numpy (hence /usr/bin/python3).
"""
import argparse
import os
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from catalogue import done_runs, fail, open_results  # noqa: E402
from fields import results_file  # noqa: E402


def viscous_where(path, params):
    """The row's figures (module docstring) from the last snapshot of one results file, or None
    when that snapshot has no viscous_dissipation."""
    length, width, height = (float(params[k]) for k in ("scene.L", "scene.B", "scene.H"))
    with open_results(path) as f:
        g = f["snapshots"][sorted(f["snapshots"].keys())[-1]]
        if "viscous_dissipation" not in g:
            return None
        # The final snapshot is the lowering's end, the load curve's last sample.
        t = float(f["load_curve"]["time"][-1])
        soil = np.asarray(g["kind"]) == 0
        x, y, es, rho, visc, sxx, syy, szz = (np.asarray(g[k])[soil] for k in (
            "x", "y", "shear_strain", "rho", "viscous_dissipation", "sxx", "syy", "szz"))
    mass = float(params["material.rho"]) * float(params["scene.dx"]) ** 2
    power = visc * mass / rho
    pressure = np.abs(sxx + syy + szz) / 3.0
    centre = 0.5 * length
    top = y.max()
    left = (x < centre) & (y >= 0.0)
    patch = left & (np.abs(x - centre) < 0.05 * width) & (y > top - 0.15 * height)
    band = left & ~patch & (es > float(params["analysis.extent_fraction"]) * es[left].max())
    rest = left & ~patch & ~band
    total = power[left].sum()

    def weight(region):
        if not region.any():  # a box too small for the region (the patch wants a particle within 0.05 B of the axis)
            return float("nan")
        return float(visc[region].mean() / ((pressure[region] * es[region]).mean() / t))

    return {"share_patch": power[patch].sum() / total, "share_band": power[band].sum() / total,
            "share_rest": power[rest].sum() / total, "weight_patch": weight(patch), "weight_band": weight(band)}


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("catalog")
    parser.add_argument("study", nargs="?", default="paper_theta_psi")
    args = parser.parse_args()
    runs = done_runs(args.catalog, args.study)
    if not runs:
        fail(f"{args.catalog}: no run of study {args.study} is done")
    print(f"{'phi0':>6} {'psi0':>6} {'share_patch':>11} {'share_band':>10} {'share_rest':>10} "
          f"{'visc/work_patch':>15} {'visc/work_band':>14}  run")
    for rid, run in sorted(runs.items(), key=lambda kv: (kv[1]["params"]["material.phi0"] != kv[1]["params"]["material.psi0"],
                                                         kv[1]["params"]["material.phi0"], kv[1]["params"]["material.psi0"])):
        p = run["params"]
        row = viscous_where(results_file(args.catalog, rid), p)
        head = f"{p['material.phi0']:6.1f} {p['material.psi0']:6.1f}"
        if row is None:
            print(f"{head}   (its snapshots predate viscous_dissipation)  {rid}")
            continue
        print(f"{head} {row['share_patch']:11.3f} {row['share_band']:10.3f} {row['share_rest']:10.3f} "
              f"{row['weight_patch']:15.4f} {row['weight_band']:14.4f}  {rid}")


if __name__ == "__main__":
    main()
