#!/usr/bin/python3
"""Fig. 10 of the paper from the catalogue: F/F0 against delta/H at the caldera and the sandbox
scales over a range of Young's moduli (study paper_scaling), with the points where the
elastoplastic regime number Lambda_ep = G delta / (rho g H^2 tan phi) (Eq. 4) equals 1 marked,
as PNG; and two figures of merit:

- convergence in E: the largest spread (largest - smallest) / mean of F/F0 across the moduli of
  one scale over delta/H from 0.005 to 0.05, from 0.05 to --to (default 0.1), from 0.05 to
  the end (the paper: the curves converge past 0.05) and from --late (default 0.07) to the end;
- collapse: for each caldera run and the sandbox run of the same scaled modulus, the RMS over
  delta/H of the difference of their F/F0 curves (the paper: the scales give similar curves).

    /usr/bin/python3 analysis/scaling.py CATALOG OUT.png [STUDY]

Needs Debian's python3-matplotlib and python3-numpy (hence /usr/bin/python3).
"""
import argparse
import math
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from catalogue import check_output, done_runs, fail, save_figure  # noqa: E402


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("catalog")
    ap.add_argument("out")
    ap.add_argument("study", nargs="?", default="paper_scaling")
    ap.add_argument("--to", type=float, default=0.1,
                    help="also give the spread over delta/H from 0.05 to this (default 0.1)")
    ap.add_argument("--late", type=float, default=0.07,
                    help="and the spread from this delta/H to the end (default 0.07, past the stiffest "
                         "curve's Lambda_ep = 1)")
    args = ap.parse_args()
    check_output(args.out, "figure")
    runs = done_runs(args.catalog, args.study)
    if not runs:
        fail(f"{args.catalog}: study {args.study} has no done runs")
    scales = {}
    for rid, r in runs.items():
        p = r["params"]
        H, rho, E, nu, phi = (float(p[k]) for k in ("scene.H", "material.rho", "material.E", "material.nu",
                                                   "material.phi0"))
        g = float(p["scene.g"])
        c = np.asarray(r["curve"], dtype=float)
        G = E / (2.0 * (1.0 + nu))
        # The modulus in units of rho g H: equal for a caldera run and its scaled sandbox run.
        scaled = E / (rho * g * H)
        scales.setdefault("caldera" if H > 1.0 else "sandbox", []).append({
            "id": rid, "E": E, "scaled": scaled, "x": c[:, 0] / H, "f": c[:, 1] / r["metrics"]["F0"],
            "x_ep": rho * g * H * H * math.tan(math.radians(phi)) / G / H,  # delta/H where Lambda_ep = 1
        })
    fig, ax = plt.subplots(figsize=(7.5, 4.8))
    colours = plt.get_cmap("viridis")
    all_scaled = sorted({round(r["scaled"], 1) for rs in scales.values() for r in rs})
    for name, style in (("caldera", "-"), ("sandbox", "--")):
        for r in sorted(scales.get(name, []), key=lambda r: r["E"]):
            col = colours(all_scaled.index(round(r["scaled"], 1)) / max(1, len(all_scaled) - 1))
            unit = f"{r['E'] / 1e9:g} GPa" if name == "caldera" else f"{r['E'] / 1e3:.3g} kPa"
            ax.plot(r["x"], r["f"], style, color=col, lw=1.3, label=f"{name}, E = {unit}")
            ax.plot([r["x_ep"]], [np.interp(r["x_ep"], r["x"], r["f"])], "o", color=col, ms=5, mec="k", mew=0.5)
    ax.axvline(0.05, color="gray", lw=0.8, ls=":")
    ax.set_xlabel("δ / H")
    ax.set_ylabel("F / F0")
    ax.set_xscale("log")
    ax.set_xlim(1e-3, 0.2)
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=7)
    ax.set_title("caldera (solid) and sandbox (dashed) scales; dots: Λ_ep = 1 (Fig. 10)", fontsize=10)
    fig.tight_layout()
    save_figure(fig, args.out, dpi=130)
    plt.close(fig)
    for name, rs in sorted(scales.items()):
        if len(rs) < 2:
            continue
        end = min(r["x"].max() for r in rs)
        grid = np.linspace(0.05, end, 200)
        v = np.array([np.interp(grid, r["x"], r["f"]) for r in rs])
        s = (v.max(axis=0) - v.min(axis=0)) / v.mean(axis=0)
        mid = np.linspace(0.05, min(args.to, end), 200)
        vm = np.array([np.interp(mid, r["x"], r["f"]) for r in rs])
        sm = (vm.max(axis=0) - vm.min(axis=0)) / vm.mean(axis=0)
        early = np.linspace(0.005, 0.05, 100)
        ve = np.array([np.interp(early, r["x"], r["f"]) for r in rs])
        se = (ve.max(axis=0) - ve.min(axis=0)) / ve.mean(axis=0)
        late = np.linspace(min(args.late, end), end, 200)
        vl = np.array([np.interp(late, r["x"], r["f"]) for r in rs])
        sl = (vl.max(axis=0) - vl.min(axis=0)) / vl.mean(axis=0)
        print(f"{name}: {len(rs)} moduli; spread of F/F0 across E: largest {100 * se.max():.1f} % for delta/H in "
              f"0.005-0.05, {100 * sm.max():.1f} % in 0.05-{min(args.to, end):g}, {100 * s.max():.1f} % in 0.05-{end:.3g} "
              f"(at delta/H = {grid[int(np.argmax(s))]:.3f}), {100 * sl.max():.1f} % in "
              f"{min(args.late, end):g}-{end:.3g}")
    for r in sorted(scales.get("caldera", []), key=lambda r: r["E"]):
        match = [s for s in scales.get("sandbox", []) if abs(s["scaled"] / r["scaled"] - 1.0) < 1e-3]
        if not match:
            continue
        s = match[0]
        end = min(r["x"].max(), s["x"].max())
        grid = np.linspace(0.0, end, 400)
        rms = float(np.sqrt(np.mean((np.interp(grid, r["x"], r["f"]) - np.interp(grid, s["x"], s["f"])) ** 2)))
        print(f"E = {r['E'] / 1e9:g} GPa (caldera) against {s['E'] / 1e3:.4g} kPa (sandbox), E/(rho g H) = "
              f"{r['scaled']:.1f}: RMS difference of F/F0 over delta/H = {rms:.4f}")
    print(args.out)


if __name__ == "__main__":
    main()
