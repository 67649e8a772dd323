#!/usr/bin/python3
"""Eq. 36 of the paper from the catalogue: where the two shear bands of each run meet, against
the prediction H/B > 1/(2 tan psi0) for meeting below the surface, with each run's shear strain
as PNG (study paper_eq36).

    /usr/bin/python3 analysis/eq36.py CATALOG OUT.png [STUDY]

Two straight bands that leave the trapdoor's edges leaning theta over it meet at the height
(B/2)/tan(theta) above the base; below the surface when that is less than H, which is Eq. 36's
H/B > 1/(2 tan theta). The table gives that height for both fits of theta, and Eq. 36's verdict
with theta = psi0, as the paper takes it, and with the run's own theta.
Needs Debian's python3-h5py, python3-matplotlib and python3-numpy (hence /usr/bin/python3).
"""
import argparse
import math
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from catalogue import load_runs, study_ids  # noqa: E402
from kilauea import draw_strain_panels  # noqa: E402


def meeting(B, theta):
    return (B / 2.0) / math.tan(math.radians(theta)) if theta > 0 else math.inf


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("catalog")
    ap.add_argument("out")
    ap.add_argument("study", nargs="?", default="paper_eq36")
    args = ap.parse_args()
    runs = {k: r for k, r in load_runs(args.catalog, study_ids(args.catalog, args.study)).items() if r["status"] == "done"}
    if not runs:
        sys.exit(f"{args.catalog}: study {args.study} has no done runs")
    order = sorted(runs, key=lambda k: float(runs[k]["params"]["scene.H"]))

    def describe(r):
        H, B = float(r["params"]["scene.H"]), float(r["params"]["scene.B"])
        return f"H/B = {H / B:g}"

    draw_strain_panels(args.catalog, runs, order, args.out, f"{args.study}: Eq. 36, bands meeting below the surface?",
                       describe)
    psi0 = float(runs[order[0]]["params"]["material.psi0"])
    print(f"Eq. 36 with theta = psi0 = {psi0:g} degrees: the bands meet below the surface for H/B > "
          f"{1 / (2 * math.tan(math.radians(psi0))):.3f}.")
    print("")
    print("| run | H/B | θ top-20 (°) | meet at (top-20) | θ extent (°) | meet at (extent) | below the surface (top-20 / extent) | Eq. 36 with θ = ψ0 |")
    print("|---|---|---|---|---|---|---|---|")
    for rid in order:
        r = runs[rid]
        H, B = float(r["params"]["scene.H"]), float(r["params"]["scene.B"])
        t20, tex = r["metrics"]["theta"], r["metrics"]["theta_extent"]
        m20, mex = meeting(B, t20), meeting(B, tex)
        pred = H / B > 1 / (2 * math.tan(math.radians(psi0)))
        print(f"| {rid} | {H / B:g} | {t20:.1f} | {m20 / H:.2f} H | {tex:.1f} | {mex / H:.2f} H | "
              f"{'yes' if m20 < H else 'no'} / {'yes' if mex < H else 'no'} | {'yes' if pred else 'no'} |")
    print(args.out)


if __name__ == "__main__":
    main()
