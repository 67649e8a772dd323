#!/usr/bin/python3
"""How the soil flows under the free surface above the trapdoor's centre, for each done run of a
study of the theta-psi kind (default paper_theta_psi), from its final snapshot: what the 25 %
extent fit takes in there besides the two bands.

    /usr/bin/python3 analysis/surface_flow.py CATALOG [STUDY]

The patch is the soil within 0.05 B of the trapdoor's centre line and 0.15 H of the surface
(1 cm by 3 cm in the paper's box). One row per run:
- es/max: the patch's mean accumulated shear strain over the largest on the left side above
  the base (the side the fits take), the quantity the extent fit thresholds at 0.25;
- n_ext: the patch's particles on the left side above that threshold (of n_left in the fit);
- exx, eyy: the patch's mean accumulated strain (on the centre line exy vanishes by symmetry,
  so these are its principal strains);
- dil/sh: (exx + eyy) / |eyy - exx|, the dilation over the shear of that strain, beside sin psi,
  the ratio of plastic flow at the dilatancy angle psi in plane strain;
- vy_top, vy_mid: the patch's mean vertical speed and the column's at mid-depth (within 0.05 B
  of the centre line and 0.1 H of y = H/2), beside the trapdoor's speed;
- vx_in: the largest speed towards the centre line among the soil within 0.05 H of the surface.
Needs Debian's python3-h5py and python3-numpy (hence /usr/bin/python3).
"""
import argparse
import math
import os
import sys

import h5py
import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from catalogue import done_runs  # noqa: E402
from fields import results_file  # noqa: E402


def surface_flow(path, params):
    """The row's figures (module docstring) from the last snapshot of one results file."""
    length, width, height = (float(params[k]) for k in ("scene.L", "scene.B", "scene.H"))
    with h5py.File(path, "r") as f:
        g = f["snapshots"][sorted(f["snapshots"].keys())[-1]]
        soil = np.asarray(g["kind"]) == 0
        x, y, es, exx, eyy, vx, vy = (np.asarray(g[k])[soil]
                                      for k in ("x", "y", "shear_strain", "exx", "eyy", "vx", "vy"))
    centre = 0.5 * length
    top = y.max()
    near_axis = np.abs(x - centre) < 0.05 * width
    patch = near_axis & (y > top - 0.15 * height)
    middle = near_axis & (np.abs(y - 0.5 * height) < 0.1 * height)
    # The fits' side: soil above the base y = 0 (below it, soil that followed the trapdoor into
    # its slot shears along the slot walls, not in the band), as the analysis takes it.
    left = (x < centre) & (y >= 0.0)
    threshold = float(params.get("analysis.extent_fraction", 0.25)) * es[left].max()
    mean_exx, mean_eyy = float(exx[patch].mean()), float(eyy[patch].mean())
    shallow = y > top - 0.05 * height
    inward = np.where(x < centre, vx, -vx)[shallow]
    return {"ratio": float(es[patch].mean()) / es[left].max(), "n_ext": int((patch & left & (es > threshold)).sum()),
            "n_left": int((left & (es > threshold)).sum()), "exx": mean_exx, "eyy": mean_eyy,
            "dil": (mean_exx + mean_eyy) / abs(mean_eyy - mean_exx), "vy_top": float(vy[patch].mean()),
            "vy_mid": float(vy[middle].mean()), "vx_in": float(inward.max())}


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("catalog")
    ap.add_argument("study", nargs="?", default="paper_theta_psi")
    args = ap.parse_args()
    runs = done_runs(args.catalog, args.study)
    if not runs:
        sys.exit(f"{args.catalog}: no done run of study {args.study}")
    rows = []
    for rid, run in runs.items():
        p = run["params"]
        phi, psi = float(p["material.phi0"]), float(p["material.psi0"])
        rows.append((phi != psi, psi, phi, rid, p, surface_flow(results_file(args.catalog, rid), p)))
    rows.sort(key=lambda r: r[:3])
    print(f"{'phi0':>5} {'psi0':>5} {'es/max':>6} {'n_ext':>5} {'n_left':>6} {'exx':>7} {'eyy':>7} {'dil/sh':>6} "
          f"{'sin_psi':>7} {'vy_top':>7} {'vy_mid':>7} {'V':>6} {'vx_in':>6}  run")
    for _, psi, phi, rid, p, s in rows:
        print(f"{phi:5.1f} {psi:5.1f} {s['ratio']:6.2f} {s['n_ext']:5d} {s['n_left']:6d} {s['exx']:7.3f} "
              f"{s['eyy']:7.3f} {s['dil']:6.3f} {math.sin(math.radians(psi)):7.3f} {s['vy_top']:7.4f} "
              f"{s['vy_mid']:7.4f} {float(p['stages.lowering.speed']):6.3f} {s['vx_in']:6.4f}  {rid}")


if __name__ == "__main__":
    main()
