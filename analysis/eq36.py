#!/usr/bin/python3
"""Eq. 36 of the paper from the catalogue: where the two shear bands of each run meet, against
the prediction H/B > 1/(2 tan psi0) for meeting below the surface, with each run's shear strain
as PNG (study paper_eq36).

    /usr/bin/python3 analysis/eq36.py CATALOG OUT.png [STUDY]

Two straight bands that leave the trapdoor's edges leaning theta over it meet at the height
(B/2)/tan(theta) above the base; below the surface when that is less than H, which is Eq. 36's
H/B > 1/(2 tan theta). The table gives that height for both fits of theta, and Eq. 36's verdict
with theta = psi0, as the paper takes it. Bands that meet below the surface also leave a peak of
shear strain on the centre line below it: the table gives the largest shear strain of the
particles within dx of the centre line and below 0.8 of its top (the surface there), as a share
of the run's largest shear strain, and its height.
Needs Debian's python3-h5py, python3-matplotlib and python3-numpy (hence /usr/bin/python3).
"""
import argparse
import math
import os
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from catalogue import check_output, fail, load_runs, open_results, study_ids  # noqa: E402
from kilauea import draw_strain_panels, results_file  # noqa: E402


def meeting(B, theta):
    return (B / 2.0) / math.tan(math.radians(theta)) if theta > 0 else math.inf


def centre_peak(db, rid, params):
    """(largest shear strain within dx of the centre line below 0.8 of its top, as a share of the
    run's largest; its height) at the run's last snapshot."""
    L, dx = float(params["scene.L"]), float(params["scene.dx"])
    with open_results(results_file(db, rid)) as f:
        g = f["snapshots"][sorted(f["snapshots"].keys())[-1]]
        soil = np.asarray(g["kind"]) == 0
        x, y, e = (np.asarray(g[k])[soil] for k in ("x", "y", "shear_strain"))
    line = np.abs(x - L / 2) < dx
    below = line & (y < 0.8 * y[line].max())
    if not below.any():
        return 0.0, float("nan")
    k = np.flatnonzero(below)[np.argmax(e[below])]
    return float(e[k] / e.max()), float(y[k])


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("catalog")
    ap.add_argument("out")
    ap.add_argument("study", nargs="?", default="paper_eq36")
    args = ap.parse_args()
    check_output(args.out, "figure")
    runs = {k: r for k, r in load_runs(args.catalog, study_ids(args.catalog, args.study)).items() if r["status"] == "done"}
    if not runs:
        fail(f"{args.catalog}: study {args.study} has no done runs")
    order = sorted(runs, key=lambda k: float(runs[k]["params"]["scene.H"]))

    def describe(r):
        H, B = float(r["params"]["scene.H"]), float(r["params"]["scene.B"])
        return f"H/B = {H / B:g}"

    draw_strain_panels(args.catalog, runs, order, args.out, f"{args.study}: Eq. 36, bands meeting below the surface?",
                       describe)
    psi0 = float(runs[order[0]]["params"]["material.psi0"])
    # Eq. 36: bands from the trapdoor's edges at psi0 from the vertical meet at H/B = 1/(2 tan psi0);
    # vertical ones (psi0 = 0) never do.
    limit = 1 / (2 * math.tan(math.radians(psi0))) if psi0 > 0 else math.inf
    if math.isinf(limit):
        print(f"Eq. 36 with theta = psi0 = {psi0:g} degrees: vertical bands never meet below the surface.")
    else:
        print(f"Eq. 36 with theta = psi0 = {psi0:g} degrees: the bands meet below the surface for H/B > {limit:.3f}.")
    print("")
    print("| run | H/B | θ top-20 (°) | meet at (top-20) | θ extent (°) | meet at (extent) | below the surface (top-20 / extent) | Eq. 36 with θ = ψ0 | centre-line peak below 0.8 of the surface (share of the largest strain, at) |")
    print("|---|---|---|---|---|---|---|---|---|")
    for rid in order:
        r = runs[rid]
        H, B = float(r["params"]["scene.H"]), float(r["params"]["scene.B"])
        t20, tex = r["metrics"]["theta"], r["metrics"]["theta_extent"]
        m20, mex = meeting(B, t20), meeting(B, tex)
        pred = H / B > limit
        share, at = centre_peak(args.catalog, rid, r["params"])
        print(f"| {rid} | {H / B:g} | {t20:.1f} | {m20 / H:.2f} H | {tex:.1f} | {mex / H:.2f} H | "
              f"{'yes' if m20 < H else 'no'} / {'yes' if mex < H else 'no'} | {'yes' if pred else 'no'} | "
              f"{share:.2f} at {at / H:.2f} H |")
    print(args.out)


if __name__ == "__main__":
    main()
