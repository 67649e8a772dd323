#!/usr/bin/python3
"""How the soil flows under the free surface above the trapdoor's centre, for each done run of a
study of the theta-psi kind (default paper_theta_psi), from its final snapshot: what the 25 %
extent fit takes in there besides the two bands.

    /usr/bin/python3 analysis/surface_flow.py CATALOG [STUDY] [--figure OUT.png [--psi 10 15 20 25]]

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
--figure draws, for the associative runs at the --psi angles, the left half of the box above
the trapdoor: each soil particle's accumulated shear strain, the particles the 25 % extent fit
takes in outlined, the patch, the velocity as arrows, and the lines theta = psi and the extent
fit from the trapdoor's edge. Needs Debian's python3-h5py and python3-numpy, and
python3-matplotlib for the figure (hence /usr/bin/python3).
"""
import argparse
import math
import os
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from catalogue import check_output, done_runs, fail, open_results, require_metrics, save_figure  # noqa: E402
from fields import results_file  # noqa: E402


def surface_flow(path, params):
    """The row's figures (module docstring) from the last snapshot of one results file."""
    length, width, height = (float(params[k]) for k in ("scene.L", "scene.B", "scene.H"))
    with open_results(path) as f:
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
    threshold = float(params["analysis.extent_fraction"]) * es[left].max()

    def mean(a):  # NaN for a region the box is too small to hold (no particle within 0.05 B of the axis)
        return float(a.mean()) if a.size else float("nan")

    mean_exx, mean_eyy = mean(exx[patch]), mean(eyy[patch])
    shallow = y > top - 0.05 * height
    inward = np.where(x < centre, vx, -vx)[shallow]
    spread = abs(mean_eyy - mean_exx)
    return {"ratio": mean(es[patch]) / es[left].max(), "n_ext": int((patch & left & (es > threshold)).sum()),
            "n_left": int((left & (es > threshold)).sum()), "exx": mean_exx, "eyy": mean_eyy,
            "dil": (mean_exx + mean_eyy) / spread if spread > 0 else float("nan"), "vy_top": mean(vy[patch]),
            "vy_mid": mean(vy[middle]), "vx_in": float(inward.max()) if inward.size else float("nan")}


def draw(db, chosen, out):
    """The figure of --figure (module docstring): one panel a run."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.patches import Rectangle

    from fields import square_markers

    columns = min(2, len(chosen))
    rows = math.ceil(len(chosen) / columns)
    fig, axes = plt.subplots(rows, columns, figsize=(6.0 * columns, 7.4 * rows + 0.6), squeeze=False)
    for ax in axes.flat:
        ax.set_axis_off()
    placed = []
    for ax, (rid, p, metrics) in zip(axes.flat, chosen):
        ax.set_axis_on()
        length, width, height, dx = (float(p[k]) for k in ("scene.L", "scene.B", "scene.H", "scene.dx"))
        psi = float(p["material.psi0"])
        with open_results(results_file(db, rid)) as f:
            g = f["snapshots"][sorted(f["snapshots"].keys())[-1]]
            soil = np.asarray(g["kind"]) == 0
            x, y, es, vx, vy = (np.asarray(g[k])[soil] for k in ("x", "y", "shear_strain", "vx", "vy"))
        centre, edge = 0.5 * length, 0.5 * (length - width)
        left = (x < centre) & (y >= 0.0)
        extent = left & (es > float(p["analysis.extent_fraction"]) * es[left].max())
        shown = (x > edge - 0.25 * width) & (x < centre + dx) & (y > -2 * dx)
        sc = ax.scatter(x[shown], y[shown], c=es[shown], s=1, marker="s", cmap="magma",
                        vmin=0.0, vmax=float(np.percentile(es[left], 99.5)), linewidths=0)
        ax.set_facecolor("black")  # where stretched soil leaves gaps between the markers
        ax.scatter(x[extent & shown], y[extent & shown], s=14, facecolors="none", edgecolors="tab:cyan",
                   linewidths=0.7)
        top = y.max()
        ax.add_patch(Rectangle((centre - 0.05 * width, top - 0.15 * height), 0.05 * width, 0.15 * height,
                               fill=False, ec="white", lw=1.2, ls="--"))
        # Every third particle in each direction's worth of arrows, by id, so the field stays legible.
        ids = np.asarray(np.nonzero(shown & (np.arange(soil.sum()) % 3 == 0))[0])
        # 5 cm/s, the trapdoor's speed in these studies, draws as 1 cm.
        ax.quiver(x[ids], y[ids], vx[ids], vy[ids], color="tab:green", angles="xy", scale_units="xy", scale=5.0,
                  width=0.004)
        for angle, style, colour, label in ((psi, "--", "tab:cyan", "θ = ψ"),
                                            (metrics["theta_extent"], ":", "white", "extent fit")):
            ax.plot([edge, edge + height * math.tan(math.radians(angle))], [0.0, height], style, color=colour,
                    lw=1.4, label=f"{label} ({angle:.1f}°)")
        ax.set_aspect("equal")
        ax.set_xlim(edge - 0.25 * width, centre + dx)
        ax.set_ylim(-2 * dx, height + 2 * dx)
        ax.tick_params(labelsize=8)
        ax.set_xlabel("x (m)", fontsize=8)
        ax.set_ylabel("y (m)", fontsize=8)
        ax.set_title(f"φ = ψ = {psi:g}°: shear strain, the extent fit's particles (rings), velocity (arrows)",
                     fontsize=9)
        ax.legend(loc="lower left", fontsize=8, framealpha=0.7)
        placed.append((ax, sc, dx))
    fig.suptitle("The flow under the surface at the run's end: the patch (dashed box) that the extent fit "
                 "takes in above the trapdoor's centre", fontsize=10)
    fig.tight_layout(rect=(0.0, 0.0, 1.0, 0.975))
    for ax, sc, dx in placed:
        square_markers(fig, ax, sc, dx)
    save_figure(fig, out, dpi=90)
    plt.close(fig)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("catalog")
    ap.add_argument("study", nargs="?", default="paper_theta_psi")
    ap.add_argument("--figure", metavar="OUT.png", help="also draw the associative runs at --psi")
    ap.add_argument("--psi", type=float, nargs="+", default=[10.0, 15.0, 20.0, 25.0],
                    help="the associative runs' psi0 to draw (degrees)")
    args = ap.parse_args()
    if args.figure:
        check_output(args.figure, "figure")
    runs = done_runs(args.catalog, args.study)
    if not runs:
        fail(f"{args.catalog}: no done run of study {args.study}")
    require_metrics(args.catalog, runs, ("theta_extent",))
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
    if args.figure:
        chosen = [(rid, p, runs[rid]["metrics"]) for assoc, psi, phi, rid, p, _ in rows
                  if not assoc and psi in args.psi]
        if not chosen:
            fail(f"{args.catalog}: study {args.study} has no done associative run at psi0 = {args.psi}")
        draw(args.catalog, chosen, args.figure)


if __name__ == "__main__":
    main()
