#!/usr/bin/python3
"""F/F0 against delta at several depths H (Mullet, Segall & Favero Neto 2023, Fig. 8), from the
run catalogue alone: one panel per material (constant parameters, and critical state by its
residual friction), one curve per H, and Terzaghi's ultimate load for an active trapdoor,
(1 - exp(-x))/x with x = 2 tan(phi) H/B (K = 1), as dashed lines for phi0 and, where the
material softens, dotted for phir.

    /usr/bin/python3 analysis/load_depths.py CATALOG OUT.png [STUDY]

STUDY defaults to paper_load_depths: its runs are those workflows/STUDY.toml expands into, as
`caldera run --dry-run` lists them (CALDERA names the binary, default build/caldera). Only runs that are done
are drawn. Prints Fy_min/F0, the delta at the minimum, Fy_final/F0 and the wall time of each.
"""
import math
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from catalogue import check_output, done_runs, exit_on_help, fail, save_figure  # noqa: E402


def terzaghi(phi_degrees, h, b):
    x = 2.0 * math.tan(math.radians(phi_degrees)) * h / b
    return (1.0 - math.exp(-x)) / x


def main():
    exit_on_help(__doc__)
    if len(sys.argv) < 3:
        sys.exit(__doc__)
    db, out = sys.argv[1], sys.argv[2]
    study = sys.argv[3] if len(sys.argv) > 3 else "paper_load_depths"
    check_output(out, "figure")
    if not out.endswith(".png"):
        fail(f"{out}: expected the figure's file name, ending in .png")
    runs = [{"id": rid, "p": r["params"], "m": r["metrics"], "curve": r["curve"]}
            for rid, r in done_runs(db, study).items()]
    if not runs:
        fail(f"{db}: no run of study {study} is done")

    def material(r):
        return (0.0, r["p"]["material.phi0"]) if not r["p"]["material.softening"] else (1.0, r["p"].get("material.phir", r["p"]["material.phi0"]))

    groups = sorted({material(r) for r in runs})
    heights = sorted({r["p"]["scene.H"] for r in runs})
    colours = dict(zip(heights, plt.cm.viridis([i / max(1, len(heights) - 1) * 0.85 for i in range(len(heights))])))
    fig, axes = plt.subplots(1, len(groups), figsize=(5.0 * len(groups), 4.3), sharey=True, squeeze=False)
    print(f"{'material':>22} {'H_m':>5} {'Fy_min/F0':>9} {'at_mm':>6} {'Fy_final/F0':>11} {'wall_s':>7}  run")
    for ax, g in zip(axes[0], groups):
        for r in sorted((r for r in runs if material(r) == g), key=lambda r: r["p"]["scene.H"]):
            p, m = r["p"], r["m"]
            h, b, f0 = p["scene.H"], p["scene.B"], m["F0"]
            c = colours[h]
            ax.plot([1e3 * d for d, _ in r["curve"]], [fy / f0 for _, fy in r["curve"]], color=c, lw=1.4,
                    label=f"H = {h:g} m")
            ax.axhline(terzaghi(p["material.phi0"], h, b), color=c, ls="--", lw=0.8)
            if p["material.softening"]:
                ax.axhline(terzaghi(p.get("material.phir", p["material.phi0"]), h, b), color=c, ls=":", lw=0.8)
            name = "constant" if not p["material.softening"] else f"critical state, phir {p.get('material.phir', p['material.phi0']):g}"
            print(f"{name:>22} {h:5.2f} {m['Fy_min_ratio']:9.3f} {1e3 * m['delta_at_Fy_min']:6.2f} "
                  f"{m['Fy_final_ratio']:11.3f} {m.get('wall_seconds', float('nan')):7.0f}  {r['id']}")
        soft, phi = g
        cutoff = {r["p"].get("material.dilatancy_cutoff") for r in runs if material(r) == g}
        title = ("constant parameters, φ = 49°, ψ = 30°" if not soft else
                 f"critical state, φ0 = 49° → φr = {phi:g}°, ψ0 = 30°")
        if cutoff != {None}:
            title += ", dilatancy cut-off " + ", ".join(f"{c:g}" for c in sorted(c for c in cutoff if c is not None))
        ax.set_title(title, fontsize=10)
        ax.set_xlabel("trapdoor displacement δ (mm)")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8, loc="lower right")
    axes[0][0].set_ylabel("F / F0")
    axes[0][0].set_ylim(0.0, 1.05)
    fig.text(0.5, 0.01, "dashed: Terzaghi's ultimate load with φ0; dotted: with φr", ha="center", fontsize=8)
    fig.tight_layout(rect=(0, 0.04, 1, 1))
    save_figure(fig, out, dpi=140)
    print(out)


if __name__ == "__main__":
    main()
