#!/usr/bin/python3
"""Figs. 6-7 of the paper from the catalogue: the rotation rate omega_xy, the dilatancy angle psi
and the deformation of horizontal colour bands of one critical-state run at each of its
snapshots (for workflows/paper_critical_state_box.toml: delta = 0.5, 1 and 2 cm and the final
4 cm), as one PNG with a row per displacement.

    /usr/bin/python3 analysis/fields.py CATALOG OUT.png [STUDY]

STUDY (default paper_critical_state_box) must hold one done run. Its results file is found from
the catalogue (a relative path is taken from the catalogue's folder, where `caldera run` wrote
it, or else from the working directory). The colour bands are the soil's lattice rows at the
start (a soil particle's id gives its row: the scene lays the soil out row by row), in bands of
`--band` rows (default 5, 2 cm at dx = 4 mm), so the picture shows how the material that started
level has moved, as the paper's coloured sand layers do.
Needs Debian's python3-h5py, python3-matplotlib and python3-numpy (hence /usr/bin/python3).
"""
import argparse
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from catalogue import check_catalogue, check_output, connect, done_runs, fail, open_results, save_figure  # noqa: E402


def results_file(db, rid):
    check_catalogue(db)
    con = connect(db)
    row = con.execute("SELECT results_file, run_dir FROM runs WHERE id = ?", (rid,)).fetchone()
    con.close()
    # A run that did not finish has no results file in the catalogue, but its run directory keeps
    # the one it wrote (marked failed or interrupted, with its snapshots).
    path = row[0] or (os.path.join(row[1], "results.h5") if row and row[1] else None) if row else None
    if not path:
        fail(f"{db}: run {rid} has no results file")
    if os.path.isabs(path):
        if not os.path.isfile(path):
            fail(f"{db}: run {rid}: its results file {path} is not there")
        return path
    for base in (os.path.dirname(os.path.abspath(db)), os.getcwd()):
        if os.path.isfile(os.path.join(base, path)):
            return os.path.join(base, path)
    fail(f"{db}: run {rid}: {path} is in neither the catalogue's folder nor the working directory")


def square_markers(fig, ax, sc, dx):
    """Markers of side dx in data units (a little more, so that neighbours leave no seam)."""
    fig.canvas.draw()
    pts_per_m = ax.transData.transform((1.0, 0.0))[0] - ax.transData.transform((0.0, 0.0))[0]
    sc.set_sizes([(1.1 * dx * pts_per_m * 72.0 / fig.dpi) ** 2])


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("catalog")
    ap.add_argument("out")
    ap.add_argument("study", nargs="?", default="paper_critical_state_box")
    ap.add_argument("--band", type=int, default=5, help="lattice rows per colour band")
    ap.add_argument("--symmetry", choices=("full", "half"),
                    help="only the study's runs with this scene.symmetry (paper_half_box has one of each)")
    args = ap.parse_args()
    check_output(args.out, "figure")
    runs = done_runs(args.catalog, args.study)
    if args.symmetry:
        runs = {k: r for k, r in runs.items() if r["params"]["scene.symmetry"] == args.symmetry}
    if len(runs) != 1:
        fail(f"{args.catalog}: study {args.study} has {len(runs)} done runs; this figure needs exactly one")
    rid = next(iter(runs))
    path = results_file(args.catalog, rid)
    with open_results(path) as f:
        prm = f["parameters"].attrs
        dx, length = float(prm["scene.dx"]), float(prm["scene.L"])
        half = str(prm.get("scene.symmetry", "full")) == "half"
        columns = int(round(length / dx)) // (2 if half else 1)
        keys = sorted(f["snapshots"].keys())
        snaps = []
        for key in keys:
            g = f["snapshots"][key]
            soil = np.asarray(g["kind"]) == 0
            ids = np.asarray(g["id"])[soil]
            snaps.append({
                "delta": float(g.attrs["delta"]),
                "x": np.asarray(g["x"])[soil], "y": np.asarray(g["y"])[soil],
                "omega": np.asarray(g["omega_xy"])[soil], "psi": np.asarray(g["psi"])[soil],
                "row": ids // columns,
            })
    if not snaps:
        fail(f"{path}: no snapshots")
    # One colour scale per column over all rows, symmetric for the rotation rate.
    w = max(float(np.percentile(np.abs(s["omega"]), 99.5)) for s in snaps) or 1.0
    psi_max = max(float(s["psi"].max()) for s in snaps)
    xmin = min(float(s["x"].min()) for s in snaps) - dx
    xmax = max(float(s["x"].max()) for s in snaps) + dx
    ymin = min(float(s["y"].min()) for s in snaps) - dx
    ymax = max(float(s["y"].max()) for s in snaps) + dx
    aspect = (ymax - ymin) / (xmax - xmin)
    fig, axes = plt.subplots(len(snaps), 3, figsize=(15, len(snaps) * 5 * aspect + 1.5), squeeze=False)
    band_cmap = plt.get_cmap("tab10")
    scatters = []
    for r, s in enumerate(snaps):
        panels = [
            (s["omega"], "RdBu_r", -w, w, "ω_xy (1/s)"),
            (s["psi"], "viridis", 0.0, psi_max, "ψ (degrees)"),
            ((s["row"] // args.band) % 2 + 2 * ((s["row"] // (2 * args.band)) % 2), None, 0, 3, None),
        ]
        for c, (value, cmap, lo, hi, label) in enumerate(panels):
            ax = axes[r][c]
            if cmap is None:
                colours = band_cmap(np.asarray(value, dtype=int))
                sc = ax.scatter(s["x"], s["y"], c=colours, s=1, marker="s", linewidths=0)
            else:
                sc = ax.scatter(s["x"], s["y"], c=value, s=1, marker="s", cmap=cmap, vmin=lo, vmax=hi, linewidths=0)
            ax.set_aspect("equal")
            ax.set_xlim(xmin, xmax)
            ax.set_ylim(ymin, ymax)
            scatters.append((ax, sc))
            if label is not None:
                fig.colorbar(sc, ax=ax, label=label, shrink=0.8)
            title = ["rotation rate ω_xy", "dilatancy angle ψ", f"colour bands ({args.band} rows each)"][c]
            ax.set_title(f"{title}, δ = {s['delta'] * 100:.1f} cm", fontsize=10)
            ax.tick_params(labelsize=8)
    fig.suptitle(f"{args.study} (run {rid}): Figs. 6-7 of Mullet, Segall & Favero Neto (2023)")
    fig.tight_layout()
    for ax, sc in scatters:  # sized once the layout has settled the axes
        square_markers(fig, ax, sc, dx)
    save_figure(fig, args.out, dpi=110)
    plt.close(fig)
    for s in snaps:
        print(f"delta {s['delta'] * 100:5.2f} cm: |omega_xy| 99.5th percentile {np.percentile(np.abs(s['omega']), 99.5):.4g} 1/s, "
              f"psi {s['psi'].min():.2f} to {s['psi'].max():.2f} degrees")
    print(args.out)


if __name__ == "__main__":
    main()
