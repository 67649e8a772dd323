#!/usr/bin/python3
"""How far one configuration's answer moves with where its particles started, from the run
catalogue: a study whose runs differ only in scene.jitter and scene.jitter_seed, one of them on
the lattice (workflows/speed_accuracy_cs_starts.toml).

    /usr/bin/python3 analysis/start_spread.py CATALOG STUDY [--theta-at N]

STUDY is a study file's path or a name in workflows/ (its runs are those `caldera run --dry-run`
lists; CALDERA names the binary, default build/caldera). Prints markdown: one row per done run
with its start, both theta fits (`theta_extent`, `theta`) at the final displacement (with
--theta-at N, at snapshot N: `snapshot_N.theta_extent`, as analysis/speed_accuracy.py), their
distance from the lattice run's, the RMS of its F/F0 curve's difference from the lattice run's
(the speed-accuracy chart's measure, analysis/speed_accuracy.py: each curve over its own F0, this
run's interpolated onto the lattice run's samples, over the displacements both reach) and its
final F/F0; then, over the off-lattice runs, each theta fit's spread and largest distance from
the lattice run's, the largest F/F0 RMS difference and the final F/F0's spread. Exits where the
study has no done run on the lattice, where two runs differ in more than the start, where a run
lacks a metric the table needs, or (with --theta-at) where snapshot N is not at the same delta
in every run. Needs Debian's python3-numpy (hence /usr/bin/python3).
"""
import argparse
import math
import os
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from catalogue import differences_beyond_start, done_runs, fail  # noqa: E402


def start(run):
    p = run["params"]
    return float(p["scene.jitter"]), int(p["scene.jitter_seed"])


def f_over_f0(run):
    curve = np.asarray(run["curve"], dtype=float)
    return curve[:, 0], curve[:, 1] / run["metrics"]["F0"]


def rms_difference(run, against):
    """The RMS over against's samples of run's F/F0 curve less against's (run's interpolated)."""
    d, f = f_over_f0(run)
    d_a, f_a = f_over_f0(against)
    mask = d_a <= min(d.max(), d_a.max())
    return float(np.sqrt(np.mean((np.interp(d_a[mask], d, f) - f_a[mask]) ** 2)))


def spread(rows, key):
    """The largest less the smallest of the rows' `key`, NaN left out."""
    values = [r[key] for r in rows if not math.isnan(r[key])]
    return max(values) - min(values) if values else math.nan


def largest(rows, key):
    """The largest |value| of the rows' `key`, NaN left out."""
    values = [abs(r[key]) for r in rows if not math.isnan(r[key])]
    return max(values) if values else math.nan


def metric(db, rid, run, name):
    """The run's metric `name`; exits, naming it, where the run did not record it."""
    if name not in run["metrics"]:
        fail(f"{db}: run {rid} recorded no metric {name}")
    return run["metrics"][name]


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("catalog")
    ap.add_argument("study")
    ap.add_argument("--theta-at", type=int, default=None, help="theta at this snapshot, not the end")
    args = ap.parse_args()
    db, study = args.catalog, args.study
    prefix = "" if args.theta_at is None else f"snapshot_{args.theta_at}."
    runs = done_runs(db, study)
    lattice = [k for k, r in runs.items() if start(r)[0] == 0.0]
    if not lattice:
        fail(f"{db}: study {study} has no done run on the lattice (scene.jitter = 0)")
    ref = runs[lattice[0]]
    for rid, run in runs.items():
        a, b = run["params"], ref["params"]
        differ = differences_beyond_start(a, b)
        if differ:
            fail(f"{db}: run {rid} differs from the lattice run {lattice[0]} in "
                     f"{', '.join(differ)}, not only in where it started")
        # output.snapshots is not part of a run's id: a run found in the catalogue may have
        # taken its snapshots elsewhere.
        if args.theta_at is not None and (metric(db, rid, run, prefix + "delta")
                                          != metric(db, lattice[0], ref, prefix + "delta")):
            fail(f"{db}: run {rid}'s snapshot {args.theta_at} is not at the lattice run's displacement")
    at = "the final displacement" if args.theta_at is None else \
        f"δ = {ref['metrics'][prefix + 'delta'] * 100:.2f} cm (snapshot {args.theta_at})"
    print(f"**{study}**: each run against the lattice run {lattice[0]}; θ at {at}")
    print()
    print("| run | scene.jitter | seed | θ extent (°) | Δ | θ top-20 (°) | Δ | F/F0 RMS difference | "
          "final F/F0 |")
    print("|---|---:|---:|---:|---:|---:|---:|---:|---:|")
    off = []
    for rid, run in sorted(runs.items(), key=lambda kv: start(kv[1])):
        for name in ("F0", "Fy_final_ratio", prefix + "theta_extent", prefix + "theta"):
            metric(db, rid, run, name)
        m = run["metrics"]
        row = {"extent": m[prefix + "theta_extent"], "top20": m[prefix + "theta"],
               "rms": rms_difference(run, ref), "final": m["Fy_final_ratio"]}
        row["d_extent"] = row["extent"] - ref["metrics"][prefix + "theta_extent"]
        row["d_top20"] = row["top20"] - ref["metrics"][prefix + "theta"]
        jitter, seed = start(run)
        if jitter > 0.0:
            off.append(row)
        print(f"| {rid} | {jitter:g} | {seed if jitter > 0.0 else '–'} | {row['extent']:.2f} | "
              f"{row['d_extent']:+.2f} | {row['top20']:.2f} | {row['d_top20']:+.2f} | "
              f"{100 * row['rms']:.2f} % | {row['final']:.4f} |")
    print()
    if off:
        runs_word = "run" if len(off) == 1 else "runs"
        print(f"Over the {len(off)} off-lattice {runs_word}: θ extent spreads "
              f"{spread(off, 'extent'):.2f}° and "
              f"lies at most {largest(off, 'd_extent'):.2f}° from the lattice run's; θ top-20 spreads "
              f"{spread(off, 'top20'):.2f}° and lies at most {largest(off, 'd_top20'):.2f}° from it; "
              f"the F/F0 curve differs from the lattice run's by at most {100 * largest(off, 'rms'):.2f} % "
              f"RMS; the final F/F0 spreads {spread(off, 'final'):.4f}.")


if __name__ == "__main__":
    main()
