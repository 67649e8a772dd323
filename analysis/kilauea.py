#!/usr/bin/python3
"""Fig. 11 of the paper from the catalogue: the accumulated shear strain of each run of a study
at its final displacement, one panel per run, with the run's theta, as PNG (for
workflows/paper_kilauea.toml: constant parameters with psi = 5 and 30 degrees, and the
simplified critical state).

    /usr/bin/python3 analysis/kilauea.py CATALOG OUT.png [STUDY]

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
from catalogue import check_output, fail, load_runs, open_results, require_metrics, save_figure, snapshot_keys, study_ids  # noqa: E402
from fields import results_file, square_markers  # noqa: E402


def draw_strain_panels(db, runs, order, out, suptitle, describe, snapshot=None, columns=1):
    """One panel per run id of `order`, `columns` to a row: the accumulated shear strain of its
    last snapshot (or of snapshot number `snapshot`, counted from 0, where the run wrote it),
    titled with describe(run) and that snapshot's theta (at the last one, a done run's final
    theta); returns, per run, (delta of the snapshot, theta top-20, theta extent)."""
    rows = -(-len(order) // columns)
    fig, axes = plt.subplots(rows, columns, figsize=(9 * columns, 3.0 * rows + 0.6), squeeze=False)
    for ax in axes.flat[len(order):]:
        ax.set_axis_off()
    panels, found = [], {}
    for ax, rid in zip(axes.flat, order):
        r = runs[rid]
        path = results_file(db, rid)
        with open_results(path) as f:
            keys = snapshot_keys(f, path)
            last = snapshot is None or snapshot >= len(keys) - 1
            g = f["snapshots"][keys[-1] if last else keys[snapshot]]
            soil = np.asarray(g["kind"]) == 0
            x, y, e = (np.asarray(g[k])[soil] for k in ("x", "y", "shear_strain"))
            delta = float(g.attrs["delta"])
            theta = float(g.attrs["theta"]) if "theta" in g.attrs else float("nan")
            theta_extent = float(g.attrs["theta_extent"]) if "theta_extent" in g.attrs else float("nan")
            dx = float(f["parameters"].attrs["scene.dx"])
        if r["status"] == "done" and last:  # the final state's theta, of the same particles
            theta, theta_extent = r["metrics"]["theta"], r["metrics"]["theta_extent"]
        sc = ax.scatter(x, y, c=e, s=1, marker="s", cmap="magma", vmin=0, vmax=float(np.percentile(e, 99)), linewidths=0)
        ax.set_aspect("equal")
        ax.set_xlim(x.min() - dx, x.max() + dx)
        ax.set_ylim(y.min() - dx, y.max() + dx)
        fig.colorbar(sc, ax=ax, label="shear strain", shrink=0.85)
        title = (f"{describe(r)}, δ = {delta:g} m: θ = {theta:.1f}° (top-20 fit), "
                 f"{theta_extent:.1f}° (25 % extent fit)")
        if r["status"] != "done" and last:
            title += f"\nfailed later: {r['error'][:110]}"
        ax.set_title(title, fontsize=8)
        panels.append((ax, sc, dx))
        found[rid] = (delta, theta, theta_extent)
    fig.suptitle(suptitle)
    fig.tight_layout()
    for ax, sc, dx in panels:
        square_markers(fig, ax, sc, dx)
    save_figure(fig, out, dpi=120)
    plt.close(fig)
    return found


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("catalog")
    ap.add_argument("out")
    ap.add_argument("study", nargs="?", default="paper_kilauea")
    ap.add_argument("--include-failed", action="store_true",
                    help="also draw failed runs, at the last snapshot they wrote, with the reason they stopped")
    ap.add_argument("--snapshot", type=int, default=None,
                    help="draw snapshot number K (from 0; output.snapshots in order) instead of the last; a run "
                         "that stopped before it is drawn at its last")
    args = ap.parse_args()
    check_output(args.out, "figure")
    if args.snapshot is not None and args.snapshot < 0:
        fail(f"--snapshot {args.snapshot}: expected a snapshot number from 0")
    runs = load_runs(args.catalog, study_ids(args.catalog, args.study))
    runs = {k: r for k, r in runs.items() if r["status"] == "done" or (args.include_failed and r["status"] == "failed")}
    if not runs:
        fail(f"{args.catalog}: study {args.study} has no done runs (see --include-failed)")
    require_metrics(args.catalog, {k: r for k, r in runs.items() if r["status"] == "done"}, ("theta", "theta_extent"))
    for rid in runs:  # every results file the figure needs, read before anything is drawn
        path = results_file(args.catalog, rid)
        with open_results(path) as f:
            snapshot_keys(f, path)
    order = sorted(runs, key=lambda k: (runs[k]["params"]["material.softening"], float(runs[k]["params"]["material.psi0"])))

    def describe(r):
        p = r["params"]
        kind = "critical state" if int(p["material.softening"]) else "constant parameters"
        return f"{kind}, ψ0 = {float(p['material.psi0']):g}°"

    found = draw_strain_panels(args.catalog, runs, order, args.out, f"{args.study}: Fig. 11 (Kīlauea 2018, caldera scale)",
                               describe, args.snapshot)
    for rid in order:
        r = runs[rid]
        delta, theta, theta_extent = found[rid]
        print(f"{rid}  {r['status']:6s} {describe(r):38s} at delta {delta:g} m: theta {theta:7.2f}  theta_extent "
              f"{theta_extent:7.2f}" + ("" if r["status"] == "done" else f"  ({r['error'][:150]})"))
    print(args.out)


if __name__ == "__main__":
    main()
