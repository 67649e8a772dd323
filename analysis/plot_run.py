#!/usr/bin/python3
"""Figures of one run from its results file: the load curve F/F0 against delta and a picture of
a snapshot's accumulated shear strain (or any other field of the snapshot), as PNG.

    /usr/bin/python3 analysis/plot_run.py runs/quickstart/results.h5 [--snapshot K] [--field NAME]
        [--out DIR]

Writes DIR/load_curve.png and DIR/<field>_<K>.png (DIR defaults to the results file's folder).
With --catalog DB, RESULTS is a study's name instead, and the study's one done run is drawn
(its results file found from the catalogue); with --png PATH only the snapshot's picture is
written, to PATH.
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
from catalogue import check_output, check_output_folder, done_runs, fail, open_results, save_figure  # noqa: E402
from fields import results_file  # noqa: E402


def metric(f, name):
    return float(f["metrics"][name][0]) if "metrics" in f and name in f["metrics"] else None


def plot_load_curve(f, out):
    curve = f["load_curve"]
    delta = np.asarray(curve["delta"])
    fy = np.asarray(curve["fy"])
    f0 = metric(f, "F0")
    status = f.attrs.get("status")
    fig, ax = plt.subplots(figsize=(5.5, 4))
    if f0 is not None:
        ax.plot(delta * 100.0, fy / f0, lw=1.5)
        ax.set_ylabel("F / F0")
        ax.set_ylim(0, max(1.05, float(np.max(fy / f0)) * 1.05))
    else:  # a run that did not finish has no metrics, F0 among them: the load as it is
        ax.plot(delta * 100.0, fy, lw=1.5)
        ax.set_ylabel("F_y (N/m)")
    ax.set_xlabel("trapdoor displacement δ (cm)")
    ax.set_xlim(0, max(float(delta.max()), 1e-12) * 100.0)
    ax.grid(alpha=0.3)
    title = f"{f.attrs['study']}: load on the trapdoor"
    if status != "done":
        title += f" (the run is {status})"
    ax.set_title(title, fontsize=10)
    fig.tight_layout()
    save_figure(fig, out, dpi=150)
    plt.close(fig)


def plot_snapshot(f, key, field, out):
    g = f["snapshots"][key]
    kind = np.asarray(g["kind"])
    soil = kind == 0
    x = np.asarray(g["x"])[soil]
    y = np.asarray(g["y"])[soil]
    v = np.asarray(g[field])[soil]
    dx = float(f["parameters"].attrs["scene.dx"])
    width = x.max() - x.min() + dx
    height = y.max() - y.min() + dx
    fig, ax = plt.subplots(figsize=(8, 8 * height / width + 1.2))
    # Squares of side dx: marker size in points^2 from the axes' data-to-points scale.
    sc = ax.scatter(x, y, c=v, s=1, marker="s", cmap="viridis", linewidths=0)
    ax.set_aspect("equal")
    ax.set_xlim(x.min() - dx, x.max() + dx)
    ax.set_ylim(y.min() - dx, y.max() + dx)
    fig.canvas.draw()
    pts_per_m = ax.transData.transform((1.0, 0.0))[0] - ax.transData.transform((0.0, 0.0))[0]
    sc.set_sizes([(dx * pts_per_m * 72.0 / fig.dpi) ** 2])
    units = g[field].attrs.get("units", "")
    fig.colorbar(sc, ax=ax, label=f"{field}" + (f" ({units})" if units else ""), shrink=0.8)
    theta = g.attrs.get("theta")
    title = f"δ = {g.attrs['delta'] * 100:.2f} cm"
    if theta is not None:
        title += f", θ = {theta:.1f}° (extent fit {g.attrs['theta_extent']:.1f}°)"
    ax.set_title(title)
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    fig.tight_layout()
    save_figure(fig, out, dpi=150)
    plt.close(fig)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("results")
    ap.add_argument("--snapshot", type=int, default=-1, help="snapshot index (default: the last)")
    ap.add_argument("--field", default="shear_strain")
    ap.add_argument("--out", default=None)
    ap.add_argument("--catalog", help="RESULTS names a study of this catalogue, which must hold one done run")
    ap.add_argument("--png", help="write only the snapshot's picture, to this file")
    args = ap.parse_args()
    if args.png and args.out:
        fail("--png names the one file written; --out is for the folder of both figures")
    if args.catalog:
        runs = done_runs(args.catalog, args.results)
        if len(runs) != 1:
            fail(f"{args.catalog}: study {args.results} has {len(runs)} done runs; this figure needs exactly one")
        args.results = results_file(args.catalog, next(iter(runs)))
    out = args.out or os.path.dirname(os.path.abspath(args.results))
    if args.png:
        check_output(args.png, "figure")
    else:
        check_output_folder(out)
    with open_results(args.results) as f:
        if "snapshots" not in f or "parameters" not in f:
            fail(f"{args.results}: not a caldera results file (expected its snapshots and parameters groups)")
        if f.attrs.get("status") != "done":
            print(f"{args.results}: the run is {f.attrs.get('status')}; drawing what it wrote", file=sys.stderr)
        # Everything asked for is checked before anything is drawn.
        keys = sorted(f["snapshots"].keys())
        key = None
        if not keys and args.snapshot != -1:
            fail(f"--snapshot {args.snapshot}: {args.results} holds no snapshot (the run stopped before its lowering)")
        if keys:
            if not -len(keys) <= args.snapshot < len(keys):
                fail(f"--snapshot {args.snapshot}: expected an index in [{-len(keys)}, {len(keys) - 1}] "
                     f"({args.results} holds {len(keys)} snapshots)")
            key = keys[args.snapshot]
            if args.field not in f["snapshots"][key]:
                fail(f"{args.results}: snapshot {key} has no field '{args.field}' (it has: "
                     f"{', '.join(sorted(k for k in f['snapshots'][key].keys()))})")
        written = []
        if args.png:
            if key is None:
                fail(f"--png: {args.results} holds no snapshot to draw")
            plot_snapshot(f, key, args.field, args.png)
            print(args.png)
            return
        os.makedirs(out, exist_ok=True)
        if "load_curve" in f and "delta" in f["load_curve"] and len(f["load_curve"]["delta"]) > 0:
            path = os.path.join(out, "load_curve.png")
            plot_load_curve(f, path)
            written.append(path)
        if key is not None:
            path = os.path.join(out, f"{args.field}_{key}.png")
            plot_snapshot(f, key, args.field, path)
            written.append(path)
    for p in written:
        print(p)


if __name__ == "__main__":
    main()
