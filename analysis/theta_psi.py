#!/usr/bin/python3
"""theta against psi from the run catalogue (Mullet, Segall & Favero Neto 2023, Fig. 5): the
top-20 fit (dots) and the 25 % extent fit (open squares), and the kinematic band (triangles:
where the soil moves at half the trapdoor's speed; runs that recorded theta_velocity), associative
runs (phi = psi) and runs at fixed phi apart, beside the line theta = psi; with --fields, the
paper's Fig. 4 too: each run's accumulated shear strain with the fitted angles and psi drawn from
the trapdoor's edges.

    /usr/bin/python3 analysis/theta_psi.py CATALOG OUT.png [STUDY [DELTA]] [--fields FIELDS.png]

STUDY defaults to paper_theta_psi (its runs are those workflows/STUDY.toml expands into, as
`caldera run --dry-run` lists them; CALDERA names the binary, default build/caldera); DELTA (m) picks the
snapshot nearest that displacement instead of the end of the run. Only runs that are done
count. Prints one row per run (phi0, psi0, delta, theta, theta_extent, theta_velocity and their
differences from psi, the wedge angle of the final load, the artificial viscosity's work as a
percentage of what gravity released, wall time) and writes OUT.png. The viscous work is NaN for
runs catalogued before lowering.viscous_work_ratio existed.

The wedge angle is that of the rigid block, bounded by straight bands from the trapdoor's edges,
whose weight is the run's final load Fy_final (Fy_final_ratio = 1 - (H/B) tan theta while the
bands reach the surface, B / (4 H tan theta) once they meet below it). It is given for
associative, cohesionless runs only: there the plastic work vanishes (sigma : dep = k_c dl = 0),
so a quasi-static load is the power of gravity over the trapdoor's speed, which a rigid block
at theta = psi would make its weight.

The fields figure draws each fitted angle as a line from the trapdoor's edge: the fits give an
angle and an intercept, and the catalogue keeps the angle only, so a line shows the angle, not
where the fitted particles lie. A half box (scene.symmetry = "half") is drawn whole, its right
half the mirror image of the left. Needs Debian's python3-h5py, python3-matplotlib and
python3-numpy (hence /usr/bin/python3).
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
from catalogue import check_output, done_runs, fail, open_results, require_metrics, save_figure, snapshot_keys  # noqa: E402
from fields import results_file, square_markers  # noqa: E402


def nearest_snapshot(metrics, at):
    """The number of the snapshot whose delta is nearest `at`, or None when the run has none."""
    snaps = sorted({int(k.split(".")[0][9:]) for k in metrics if k.startswith("snapshot_") and k.endswith(".delta")})
    return min(snaps, key=lambda k: abs(metrics[f"snapshot_{k}.delta"] - at)) if snaps else None


def nan_if_none(value):
    """A metric's value, NaN where the run did not record it (runs older than the metric) or
    recorded no value (the catalogue keeps NaN as NULL)."""
    return float("nan") if value is None else float(value)


def wedge_angle(params, metrics):
    """The angle (degrees) of the rigid wedge whose weight is the final load, for associative
    cohesionless runs (module docstring); NaN for any other run."""
    if params["material.phi0"] != params["material.psi0"] or float(params["material.c"]) != 0.0:
        return float("nan")
    ratio, aspect = metrics.get("Fy_final_ratio"), float(params["scene.H"]) / float(params["scene.B"])
    if ratio is None or not 0.0 < ratio < 1.0:
        return float("nan")
    # The bands meet at the surface when tan theta = B / (2 H), where the block's weight is half
    # the column's: heavier blocks are trapezoids, lighter ones triangles.
    tan = (1.0 - ratio) / aspect if ratio >= 0.5 else 1.0 / (4.0 * aspect * ratio)
    return math.degrees(math.atan(tan))


def read(db, study, at):
    runs = []
    done = done_runs(db, study)
    require_metrics(db, done, ("theta", "theta_extent"))
    for rid, run in done.items():
        p, m = run["params"], run["metrics"]
        r = {"id": rid, "phi0": p["material.phi0"], "psi0": p["material.psi0"], "params": p, "snapshot": None,
             "delta": p["stages.lowering.delta_max"], "theta": m["theta"], "theta_extent": m["theta_extent"],
             "theta_velocity": nan_if_none(m.get("theta_velocity")), "wedge": wedge_angle(p, m),
             "viscous_percent": 100.0 * nan_if_none(m.get("lowering.viscous_work_ratio")),
             "wall_seconds": m.get("wall_seconds", float("nan"))}
        k = nearest_snapshot(m, at) if at is not None else None
        if k is not None:
            # The wedge angle and the viscous work are of the whole run only: at a snapshot they
            # are not given.
            r.update(snapshot=k, delta=m[f"snapshot_{k}.delta"], theta=m[f"snapshot_{k}.theta"],
                     theta_extent=m[f"snapshot_{k}.theta_extent"],
                     theta_velocity=nan_if_none(m.get(f"snapshot_{k}.theta_velocity")), wedge=float("nan"),
                     viscous_percent=float("nan"))
        runs.append(r)
    return runs


def draw_fields(db, runs, out, study):
    """Fig. 4: one panel per run (associative runs first, then by psi), its shear strain at the
    displacement the table reports, with the fitted angles and psi drawn from both edges."""
    columns = 5
    series = [[r for r in runs if r["phi0"] == r["psi0"]], [r for r in runs if r["phi0"] != r["psi0"]]]
    rows = sum(math.ceil(len(s) / columns) for s in series)
    fig, axes = plt.subplots(rows, columns, figsize=(4.2 * columns, 1.9 * rows + 0.8), squeeze=False)
    for ax in axes.flat:
        ax.set_axis_off()
    placed, row = [], 0
    for s in series:
        for i, r in enumerate(s):
            placed.append((axes[row + i // columns][i % columns], r))
        row += math.ceil(len(s) / columns)
    markers = []
    for ax, r in placed:
        p = r["params"]
        length, width, height, dx = (float(p[k]) for k in ("scene.L", "scene.B", "scene.H", "scene.dx"))
        path = results_file(db, r["id"])
        with open_results(path) as f:
            keys = snapshot_keys(f, path)
            # Snapshot k of the metrics is the k-th group; without one the table reports the end.
            g = f["snapshots"][keys[r["snapshot"]] if r["snapshot"] is not None else keys[-1]]
            soil = np.asarray(g["kind"]) == 0
            x, y, e = (np.asarray(g[k])[soil] for k in ("x", "y", "shear_strain"))
        if str(p["scene.symmetry"]) == "half":
            # A half box models the left half; the right is its mirror image about x = L/2.
            x, y, e = np.concatenate([x, length - x]), np.concatenate([y, y]), np.concatenate([e, e])
        ax.set_axis_on()
        sc = ax.scatter(x, y, c=e, s=1, marker="s", cmap="magma", vmin=0, vmax=float(np.percentile(e, 99.5)),
                        linewidths=0)
        for edge, inward in ((0.5 * (length - width), 1.0), (0.5 * (length + width), -1.0)):
            for angle, style, colour in ((r["psi0"], "--", "tab:cyan"), (r["theta"], "-", "tab:green"),
                                         (r["theta_extent"], ":", "white"), (r["theta_velocity"], "-.", "tab:orange")):
                if math.isnan(angle):
                    continue
                ax.plot([edge, edge + inward * height * math.tan(math.radians(angle))], [0.0, height], style,
                        color=colour, lw=1.2)
        ax.set_aspect("equal")
        ax.set_xlim(0.5 * length - width, 0.5 * length + width)
        ax.set_ylim(-3 * dx, height + 2 * dx)
        ax.tick_params(labelsize=6)
        kinematic = "" if math.isnan(r["theta_velocity"]) else f", {r['theta_velocity']:.1f}° (velocity)"
        ax.set_title(f"φ = {r['phi0']:g}°, ψ = {r['psi0']:g}°: θ {r['theta']:.1f}° (top-20), "
                     f"{r['theta_extent']:.1f}° (extent){kinematic}", fontsize=8)
        markers.append((ax, sc, dx))
    delta = sorted({round(r["delta"], 4) for r in runs})
    fig.suptitle(f"{study}: shear strain at δ = {', '.join(f'{d * 100:g}' for d in delta)} cm (the paper's Fig. 4); "
                 "lines from the trapdoor's edges: ψ (dashed), top-20 fit (solid), 25 % extent fit (dotted), "
                 "kinematic band (dash-dot)",
                 fontsize=10)
    fig.tight_layout()
    for ax, sc, dx in markers:
        square_markers(fig, ax, sc, dx)
    save_figure(fig, out, dpi=110)
    plt.close(fig)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("catalog")
    ap.add_argument("out")
    ap.add_argument("study", nargs="?", default="paper_theta_psi")
    ap.add_argument("delta", nargs="?", type=float, default=None,
                    help="report the snapshot nearest this displacement (m) instead of the end of the run")
    ap.add_argument("--fields", metavar="FIELDS.png", help="also draw each run's shear strain (Fig. 4)")
    args = ap.parse_args()
    check_output(args.out, "figure")
    if args.fields:
        check_output(args.fields, "figure")
    for name in [args.out] + ([args.fields] if args.fields else []):
        if not name.endswith(".png"):
            fail(f"{name}: expected the figure's file name, ending in .png")
    runs = read(args.catalog, args.study, args.delta)
    if not runs:
        fail(f"{args.catalog}: no run of study {args.study} is done")
    runs.sort(key=lambda r: (r["phi0"] != r["psi0"], r["phi0"], r["psi0"]))
    if args.fields:
        for r in runs:  # every results file the fields need, read before anything is drawn
            path = results_file(args.catalog, r["id"])
            with open_results(path) as f:
                snapshot_keys(f, path)
    print(f"{'phi0':>6} {'psi0':>6} {'delta_m':>8} {'theta':>7} {'d_top20':>7} {'extent':>7} {'d_ext':>6} "
          f"{'velocity':>8} {'d_vel':>6} {'wedge':>6} {'visc_%':>6} {'wall_s':>7}  run")
    for r in runs:
        print(f"{r['phi0']:6.1f} {r['psi0']:6.1f} {r['delta']:8.4f} {r['theta']:7.1f} {r['theta'] - r['psi0']:+7.1f} "
              f"{r['theta_extent']:7.1f} {r['theta_extent'] - r['psi0']:+6.1f} {r['theta_velocity']:8.1f} "
              f"{r['theta_velocity'] - r['psi0']:+6.1f} {r['wedge']:6.1f} {r['viscous_percent']:6.2f} "
              f"{r['wall_seconds']:7.1f}  {r['id']}")
    fig, axes = plt.subplots(1, 2, figsize=(10, 4.5), sharey=True)
    groups = [("associative, φ = ψ", [r for r in runs if r["phi0"] == r["psi0"]]),
              ("non-associative, fixed φ", [r for r in runs if r["phi0"] != r["psi0"]])]
    for ax, (title, rs) in zip(axes, groups):
        ax.plot([0, 50], [0, 50], color="tab:blue", lw=1.5, label="θ = ψ")
        if rs:
            ax.plot([r["psi0"] for r in rs], [r["theta"] for r in rs], "o", color="tab:red",
                    label="top-20 fit")
            ax.plot([r["psi0"] for r in rs], [r["theta_extent"] for r in rs], "s", mfc="none",
                    color="k", label="25 % extent fit")
            kin = [r for r in rs if not math.isnan(r["theta_velocity"])]
            if kin:
                ax.plot([r["psi0"] for r in kin], [r["theta_velocity"] for r in kin], "^", mfc="none",
                        color="tab:orange", label="kinematic band (v = V/2)")
            phis = sorted({r["phi0"] for r in rs})
            if title.startswith("non") and len(phis) == 1:
                title += f" = {phis[0]:g}°"
        ax.set_title(title)
        ax.set_xlabel("dilatancy angle ψ (degrees)")
        ax.set_xlim(-2, 50)
        ax.set_ylim(-20, 60)
        ax.grid(alpha=0.3)
        ax.legend(loc="upper left")
    axes[0].set_ylabel("shear-band angle θ (degrees)")
    fig.tight_layout()
    save_figure(fig, args.out, dpi=150)
    print(args.out)
    if args.fields:
        draw_fields(args.catalog, runs, args.fields, args.study)
        print(args.fields)


if __name__ == "__main__":
    main()
