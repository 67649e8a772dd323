#!/usr/bin/python3
"""The speed-accuracy chart of a study from the catalogue: each run's error against the study's
reference run, plotted against its wall time (log-log) with the Pareto front marked, and the
table of the same figures in markdown.

    /usr/bin/python3 analysis/speed_accuracy.py CATALOG OUT.png [STUDY] [--table OUT.md]

STUDY defaults to speed_accuracy_cs (workflows/speed_accuracy_cs.toml). The reference is the
done run with the smallest dx among the full-box runs at the study's base E, speed and CFL
coefficient (the most common values). For every other done run:

- the F/F0 error: the RMS over delta of the difference between its F/F0 curve and the
  reference's (each curve divided by its own F0; the run's curve interpolated linearly onto the
  reference's samples, over the displacements both reach);
- the theta errors: |theta - theta_ref| at the final displacement, for the 25 % extent fit
  (`theta_extent`, the measure the chart uses) and the top-20 fit (`theta`);
- the wall time (`wall_seconds`, one thread per run).

A run is "within tolerance" when its F/F0 error is at most 2 % and both theta fits are within
1 degree (issue 7's criteria; both fits, since either alone can land within 1 degree by chance:
the extent fit's value moves by degrees between neighbouring resolutions). A shortcut's run is also measured against the run at the
base settings and the same dx (F/F0 and both theta fits): the error the shortcut adds on its
own, apart from the resolution's. The observed convergence order in dx is the slope of
log(F/F0 error) against log(dx) over the full-box runs at the base settings.
Needs Debian's python3-matplotlib and python3-numpy (hence /usr/bin/python3).
"""
import argparse
import math
import os
import sys
from collections import Counter

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from catalogue import check_output, done_runs, fail, load_runs, require_metrics, save_figure, study_ids, write_text  # noqa: E402

def scaled(value, units):
    """The value in the largest of `units` ((factor, name), smallest first) it reaches."""
    v = float(value)
    factor, name = units[0]
    for f, n in units:
        if abs(v) >= f:
            factor, name = f, n
    return f"{v / factor:g} {name}"


def length(v):
    return scaled(v, [(1e-3, "mm"), (1.0, "m")])


KNOBS = [("scene.dx", "dx", length),
         ("scene.symmetry", "symmetry", str),
         ("material.E", "E", lambda v: scaled(v, [(1e3, "kPa"), (1e6, "MPa"), (1e9, "GPa")])),
         ("stages.lowering.speed", "speed", lambda v: scaled(v, [(1e-2, "cm/s"), (1.0, "m/s")])),
         ("numerics.cfl", "CFL", lambda v: f"{float(v):g}"),
         ("numerics.wall_repulsion", "repulsion", lambda v: f"{float(v):g}")]


def param(run, key, default=None):
    return run["params"].get(key, default)


def normalised_curve(run):
    curve = np.asarray(run["curve"], dtype=float)
    f0 = run["metrics"].get("F0", float("nan"))
    return curve[:, 0], curve[:, 1] / f0


def describe(run, base):
    """What the run changes from the base settings ("reference settings" when nothing)."""
    parts = [f"{label} {fmt(param(run, key))}" for key, label, fmt in KNOBS
             if key != "scene.dx" and str(param(run, key)) != str(base[key])]
    return ", ".join(parts)


def pareto(points):
    """Indices of the points no other point beats in both time and error."""
    front = []
    for i, (t, e) in enumerate(points):
        if not any((t2 <= t and e2 <= e) and (t2 < t or e2 < e) for j, (t2, e2) in enumerate(points) if j != i):
            front.append(i)
    return sorted(front, key=lambda i: points[i][0])


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("catalog")
    ap.add_argument("out")
    ap.add_argument("study", nargs="?", default="speed_accuracy_cs")
    ap.add_argument("--table", default=None, help="also write the table here (markdown)")
    ap.add_argument("--window", type=float, default=None,
                    help="compare the F/F0 curves over delta <= this (m; default: as far as both reach)")
    ap.add_argument("--theta-at", type=int, default=None,
                    help="compare theta at this snapshot (index; default: at the final displacement)")
    args = ap.parse_args()
    check_output(args.out, "figure")
    if args.table:
        check_output(args.table, "table")
    ids = study_ids(args.catalog, args.study)
    every = load_runs(args.catalog, ids)
    runs = done_runs(args.catalog, args.study)
    failed = {k: r for k, r in every.items() if r["status"] == "failed"}
    if not runs:
        fail(f"{args.catalog}: study {args.study} has no done runs")
    prefix = "" if args.theta_at is None else f"snapshot_{args.theta_at}."
    require_metrics(args.catalog, runs, (prefix + "theta", prefix + "theta_extent"))
    base = {key: Counter(str(param(r, key)) for r in every.values()).most_common(1)[0][0]
            for key, _, _ in KNOBS if key != "scene.dx"}
    candidates = [k for k, r in runs.items() if describe(r, base) == ""]
    if not candidates:
        fail(f"{args.study}: no done run at the base settings to be the reference")
    ref_id = min(candidates, key=lambda k: float(param(runs[k], "scene.dx")))
    ref = runs[ref_id]
    d_ref, f_ref = normalised_curve(ref)
    theta_ref = ref["metrics"][prefix + "theta_extent"]
    theta20_ref = ref["metrics"][prefix + "theta"]

    def curve_error(run, against):
        """RMS over against's samples of the difference of the F/F0 curves (run's interpolated)."""
        d, f = normalised_curve(run)
        d_a, f_a = normalised_curve(against)
        reach = min(d.max(), d_a.max(), args.window if args.window else math.inf)
        mask = d_a <= reach
        return float(np.sqrt(np.mean((np.interp(d_a[mask], d, f) - f_a[mask]) ** 2)))

    # The run at the base settings of each dx: what a shortcut is measured against on its own.
    base_at = {float(param(r, "scene.dx")): r for r in runs.values() if describe(r, base) == ""}

    rows = []
    for rid, run in runs.items():
        err_f = curve_error(run, ref)
        own = base_at.get(float(param(run, "scene.dx")))
        if describe(run, base) == "" or own is None:
            own_f = own_theta = own_theta20 = None
        else:
            own_f = curve_error(run, own)
            own_theta = abs(run["metrics"][prefix + "theta_extent"] - own["metrics"][prefix + "theta_extent"])
            own_theta20 = abs(run["metrics"][prefix + "theta"] - own["metrics"][prefix + "theta"])
        rows.append({
            "own_f": own_f, "own_theta": own_theta, "own_theta20": own_theta20,
            "id": rid, "run": run, "dx": float(param(run, "scene.dx")), "change": describe(run, base),
            "wall": run["metrics"]["wall_seconds"], "err_f": err_f,
            "err_theta": abs(run["metrics"][prefix + "theta_extent"] - theta_ref),
            "err_theta20": abs(run["metrics"][prefix + "theta"] - theta20_ref),
            "particles": run["metrics"]["particles"], "steps": run["metrics"]["steps"],
        })
    rows.sort(key=lambda r: r["wall"])
    others = [r for r in rows if r["id"] != ref_id]
    for r in others:
        r["ok"] = r["err_f"] <= 0.02 and r["err_theta"] <= 1.0 and r["err_theta20"] <= 1.0

    # Convergence in dx at the base settings.
    series = sorted((r for r in others if r["change"] == ""), key=lambda r: r["dx"])
    order = None
    if len(series) >= 2:
        x = np.log([r["dx"] for r in series])
        y = np.log([max(r["err_f"], 1e-12) for r in series])
        order = float(np.polyfit(x, y, 1)[0])

    fig, axes = plt.subplots(1, 2, figsize=(12, 4.8))
    for ax, key, label, tol in [(axes[0], "err_f", "RMS error of F/F0 over δ", 0.02),
                                (axes[1], "err_theta", "|θ − θ_ref| (25 % extent fit, degrees)", 1.0)]:
        pts = [(r["wall"], max(r[key], 1e-6)) for r in others]
        front = pareto(pts)
        for i, r in enumerate(others):
            ax.scatter(r["wall"], pts[i][1], s=36, color="tab:green" if r["ok"] else "tab:red", zorder=3,
                       edgecolor="k", linewidth=0.4)
            ax.annotate(length(r["dx"]) + (f", {r['change']}" if r["change"] else ""), (r["wall"], pts[i][1]),
                        fontsize=6.5, xytext=(3, 3), textcoords="offset points")
        ax.plot([pts[i][0] for i in front], [pts[i][1] for i in front], "k--", lw=0.8, label="Pareto front")
        ax.axhline(tol, color="gray", lw=0.8, ls=":", label=f"tolerance {tol:g}")
        ax.axvline(ref["metrics"]["wall_seconds"], color="tab:blue", lw=0.8, ls="-.",
                   label=f"reference ({length(param(ref, 'scene.dx'))}) wall time")
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel("wall time (s, one thread)")
        ax.set_ylabel(label)
        ax.grid(alpha=0.3, which="both")
        ax.legend(fontsize=7, loc="best")
    fig.suptitle(f"{args.study}: error against cost (green: within 2 % of F/F0 and 1° of both θ fits)")
    fig.tight_layout()
    save_figure(fig, args.out, dpi=130)
    plt.close(fig)

    at = float(f"{ref['metrics'].get(prefix + 'delta', float('nan')):.3g}")
    where = "the final displacement" if args.theta_at is None else f"delta = {length(at)}"
    window = f"delta <= {length(args.window)}" if args.window else "every displacement both reach"
    lines = [f"F/F0 compared over {window}; theta at {where}.", "",
             f"Reference: run {ref_id} (dx = {length(param(ref, 'scene.dx'))}, "
             f"{int(ref['metrics']['particles'])} particles, {ref['metrics']['wall_seconds']:.0f} s); "
             f"θ_ref = {theta_ref:.2f}° (extent fit), {theta20_ref:.2f}° (top-20 fit).", "",
             "The last three columns measure a shortcut against the run at the base settings and the same dx: "
             "the error the shortcut adds on its own.", "",
             "| run | dx | change from the reference settings | particles | steps | wall time (s) | "
             "F/F0 RMS error | Δθ extent (°) | Δθ top-20 (°) | within 2 % and 1° (both fits) | "
             "shortcut alone: F/F0 | Δθ extent (°) | Δθ top-20 (°) |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|---|"]

    def own(r):
        if r["own_f"] is None:
            return "— | — | —"
        return f"{100 * r['own_f']:.2f} % | {r['own_theta']:.2f} | {r['own_theta20']:.2f}"

    for r in others:
        lines.append(f"| {r['id']} | {length(r['dx'])} | {r['change'] or '—'} | {int(r['particles'])} | "
                     f"{int(r['steps'])} | {r['wall']:.0f} | {100 * r['err_f']:.2f} % | {r['err_theta']:.2f} | "
                     f"{r['err_theta20']:.2f} | {'yes' if r['ok'] else 'no'} | {own(r)} |")
    for rid, r in failed.items():
        lines.append(f"| {rid} | {length(param(r, 'scene.dx'))} | {describe(r, base) or '—'} | | | | "
                     f"failed: {r['error'][:90]} | | | no | | | |")
    lines.append("")
    within = [r for r in others if r["ok"]]
    if within:
        best = min(within, key=lambda r: r["wall"])
        lines.append(f"Cheapest within tolerance: {best['id']} (dx {length(best['dx'])}"
                     f"{', ' + best['change'] if best['change'] else ''}), {best['wall']:.0f} s, "
                     f"{ref['metrics']['wall_seconds'] / best['wall']:.1f}x faster than the reference.")
    if order is not None:
        coarse = ", ".join(length(r["dx"]) for r in series)
        lines.append(f"Observed convergence order in dx (F/F0 RMS error, base settings, {coarse} against "
                     f"{length(param(ref, 'scene.dx'))}): {order:.2f}.")
    text = "\n".join(lines) + "\n"
    if args.table:
        write_text(args.table, text)
    print(text, end="")
    print(args.out)


if __name__ == "__main__":
    main()
