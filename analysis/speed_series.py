#!/usr/bin/python3
"""How one scene's answer moves with the trapdoor's speed, from the run catalogue: a study whose
runs differ only in stages.lowering.speed (workflows/speed_series_cs.toml).

    /usr/bin/python3 analysis/speed_series.py CATALOG FIGURE [--study STUDY] [--starts STUDY]

STUDY (default speed_series_cs) is a study file's path or a name in workflows/ (its runs are
those `caldera run --dry-run` lists; CALDERA names the binary, default build/caldera). Prints
markdown, and draws FIGURE (PNG): the F/F0 curves at every speed, and the load's shift and the
run's own energy terms against the speed.

Means over delta are taken over one window for every run, past the longest ramp of the series
(the ramp grows as V^2, and a window that moved with it would set each speed's shift over other
displacements). For each done run, against the slowest (all over F0, on the slowest run's
samples, each curve interpolated linearly):
- `mean shift`, the mean over the window of the run's F/F0 less the slowest's; `step`, the same
  against the next slower run, and that over the difference of their speeds (per cm/s);
- the RMS difference from the slowest over every delta, the ramps included, as `caldera
  estimate` measures a curve, and over the window alone;
- the run's own energy terms over the window, each as a force over F0: the kinetic energy's rate
  of growth per unit of displacement, dE_k/d delta, and the artificial viscosity's work per unit
  of displacement, dW_v/d delta (energy balance: F = dW_g/d delta - dW_p/d delta - dW_v/d delta -
  dE_el/d delta - dE_k/d delta, so these are the parts of the load the rate sets), and
  `lowering.kinetic_ratio_max` and `lowering.viscous_work_ratio` as catalogued;
- `estimate`: the run's F/F0 error towards a trapdoor lowered infinitely slowly by the
  arithmetic of `caldera estimate --along stages.lowering.speed` (study/estimate.hpp) over the
  study's runs (caldera's own takes every run of the series the catalogue holds, so in a
  catalogue that holds no other it is the same), and `held out`: the same with the slowest run
  left out of the series, beside that run's measured RMS difference from the slowest, which it
  must exceed to be a bound.
Then, for each three speeds in a row, the order p of the load in the speed that their two steps
give (step ratio (V3^p - V2^p) / (V2^p - V1^p)).
With --starts (workflows/speed_series_cs_starts.toml), a study of some of those runs from starts
off the lattice (scene.jitter): each such run against the series' lattice run at its speed, the
same mean shift and RMS difference, both theta fits at snapshot 1, and the estimate its own
start's runs give it (the runs of its start at other speeds); then, at each speed, the largest
mean shift between any two of its starts (the lattice's among them). Exits where the study has
fewer than three done runs, where two of its runs differ in more than the speed, or where a
start's run differs from the lattice run at its speed in more than the start. Needs Debian's
python3-numpy and python3-matplotlib (hence /usr/bin/python3).
"""
import argparse
import math
import os
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from catalogue import (check_output, connect, differences_beyond_start, done_runs, fail, number,  # noqa: E402
                       save_figure)

# What the runs of a speed series may differ in besides the speed (none of it physics).
NOT_PHYSICS = {"study.name", "study.description", "numerics.threads"}


def ramp(run):
    """The lowering's ramp (src/stage/stage.cpp, lowering_ramp): stages.lowering.ramp when given,
    else the larger of delta_max/100 and pi V^2 / (0.4 g); capped at delta_max, as the lowering
    caps it (src/stage/lowering.cpp)."""
    p = run["params"]
    delta_max = float(p["stages.lowering.delta_max"])
    if p.get("stages.lowering.ramp") is not None:
        return min(float(p["stages.lowering.ramp"]), delta_max)
    v, g = float(p["stages.lowering.speed"]), float(p["scene.g"])
    return min(max(delta_max / 100.0, math.pi * v * v / (0.4 * g) if g > 0 else 0.0), delta_max)


def curve(run):
    c = np.asarray(run["curve"], dtype=float)
    return c[:, 0], c[:, 1] / run["metrics"]["F0"]


def rms_difference(run, against, lo=0.0):
    """caldera's curve_difference (study/estimate.cpp) with lo = 0: the RMS over against's samples
    from lo up to the smaller largest delta of run's F/F0 (interpolated) less against's."""
    d, f = curve(run)
    d_a, f_a = curve(against)
    mask = (d_a >= lo) & (d_a <= min(d.max(), d_a.max()))
    return float(np.sqrt(np.mean((np.interp(d_a[mask], d, f) - f_a[mask]) ** 2)))


def mean_shift(run, against, lo):
    """The mean over against's samples from lo of run's F/F0 less against's."""
    d, f = curve(run)
    d_a, f_a = curve(against)
    mask = (d_a >= lo) & (d_a <= min(d.max(), d_a.max()))
    return float(np.mean(np.interp(d_a[mask], d, f) - f_a[mask]))


def energy_rates(db, rid, run, lo):
    """The means from lo of dE_k/d delta and dW_v/d delta over F0 (NaN where the catalogue has no
    viscous work)."""
    con = connect(db)
    rows = con.execute("SELECT delta, kinetic, work_viscous FROM load_curve WHERE run_id = ? ORDER BY sample",
                       (rid,)).fetchall()
    con.close()
    d = np.array([r[0] for r in rows], dtype=float)
    k = np.array([number(r[1]) for r in rows])
    w = np.array([number(r[2]) for r in rows])
    past = d >= lo
    f0 = run["metrics"]["F0"]
    return float(np.mean(np.gradient(k, d)[past])) / f0, float(np.mean(np.gradient(w, d)[past])) / f0


def speed(run):
    return float(run["params"]["stages.lowering.speed"])


def richardson(series, k):
    """The estimate of study/estimate.hpp for series[k] (series sorted by speed, slowest first, at
    least two runs): its RMS difference from series[0] plus series[0]'s own error against the
    partner whose speed is nearest twice its own (in ratio; the slower of two as near), by order 1."""
    v = [speed(r) for r in series]
    partner = min(range(1, len(series)), key=lambda j: (abs(math.log(v[j] / (2.0 * v[0]))), j))
    own = rms_difference(series[partner], series[0]) / (v[partner] / v[0] - 1.0)
    return (0.0 if k == 0 else rms_difference(series[k], series[0])) + own


def order(v1, v2, v3, s12, s23):
    """The p > 0 with (v3^p - v2^p) / (v2^p - v1^p) = s23 / s12, by bisection over 0.05-8; NaN when
    the two steps differ in sign or no such p lies there."""
    if not (math.isfinite(s12) and math.isfinite(s23)) or not s12 or not s23 or (s12 > 0) != (s23 > 0):
        return math.nan
    ratio = s23 / s12
    g = lambda p: (v3 ** p - v2 ** p) / (v2 ** p - v1 ** p) - ratio  # noqa: E731 (grows with p)
    lo, hi = 0.05, 8.0
    if g(lo) > 0 or g(hi) < 0:
        return math.nan
    for _ in range(100):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if g(mid) < 0 else (lo, mid)
    return 0.5 * (lo + hi)


def cell(x, fmt="{:.2f}"):
    return "—" if x is None or (isinstance(x, float) and math.isnan(x)) else fmt.format(x)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("catalog")
    ap.add_argument("figure")
    ap.add_argument("--study", default="speed_series_cs")
    ap.add_argument("--starts", help="a study of some of the series' runs from starts off the lattice")
    args = ap.parse_args()
    check_output(args.figure, "figure")
    runs = done_runs(args.catalog, args.study)
    starts = done_runs(args.catalog, args.starts) if args.starts else {}
    if len(runs) < 3:
        fail(f"{args.catalog}: study {args.study} has {len(runs)} done runs; the held-out check needs three")
    ids = sorted(runs, key=lambda r: float(runs[r]["params"]["stages.lowering.speed"]))
    series = [runs[r] for r in ids]
    first = series[0]["params"]
    for rid, run in zip(ids, series):
        other = sorted(k for k in set(first) | set(run["params"])
                       if k not in NOT_PHYSICS and not k.startswith("output.") and k != "stages.lowering.speed"
                       and first.get(k) != run["params"].get(k))
        if other:
            fail(f"{args.catalog}: run {rid} differs from run {ids[0]} in {', '.join(other)}, not only the speed")
    speeds = [speed(r) for r in series]
    slowest = series[0]
    lo = max(ramp(r) for r in series)  # the window: past every run's ramp
    if lo >= min(max(c[0] for c in r["curve"]) for r in series):
        fail(f"{args.catalog}: study {args.study}'s longest ramp ({1000 * lo:.3g} mm) reaches the end of a run's "
             "load curve, which leaves no displacement to compare the runs over")
    lattice = dict(zip(speeds, zip(ids, series)))
    if starts:
        check_starts(args.catalog, starts, lattice)
    at = slowest["metrics"].get("snapshot_1.delta", math.nan)
    print(f"Against the slowest run {ids[0]} ({100 * speeds[0]:g} cm/s). Forces over F0, in per cent. Means "
          f"over δ ≥ {1000 * lo:.3g} mm, past every run's ramp; RMS differences over every δ (as `caldera estimate` "
          f"takes them) and over that window; θ at snapshot 1, δ = {100 * at:.3g} cm.\n")
    print("| run | speed (cm/s) | ramp (mm) | steps | F/F0 mean shift (%) | step (%) | per cm/s (%) "
          "| RMS difference (%) | past the window (%) | dE_k/dδ (%) | dW_v/dδ (%) | kinetic_ratio_max "
          "| viscous_work_ratio (%) | estimate (%) | held out (%) | θ top-20 (°) | θ extent (°) |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    rows = []
    for k, (rid, run) in enumerate(zip(ids, series)):
        shift = mean_shift(run, slowest, lo) if k else 0.0
        step = mean_shift(run, series[k - 1], lo) if k else math.nan
        per = step / (100 * (speeds[k] - speeds[k - 1])) if k else math.nan
        dk, dw = energy_rates(args.catalog, rid, run, lo)
        m = run["metrics"]
        rows.append((speeds[k], shift, step, dk, dw))
        print(f"| {rid} | {100 * speeds[k]:g} | {1000 * ramp(run):.2f} | {cell(m.get('lowering.steps', math.nan), '{:.0f}')} "
              f"| {cell(100 * shift)} | {cell(100 * step)} | {cell(100 * per, '{:.3f}')} "
              f"| {cell(100 * rms_difference(run, slowest))} | {cell(100 * rms_difference(run, slowest, lo))} "
              f"| {cell(100 * dk)} | {cell(100 * dw)} | {cell(m.get('lowering.kinetic_ratio_max', math.nan), '{:.4f}')} "
              f"| {cell(100 * m.get('lowering.viscous_work_ratio', math.nan))} | {cell(100 * richardson(series, k))} "
              f"| {cell(100 * richardson(series[1:], k - 1) if k else math.nan)} "
              f"| {cell(m.get('snapshot_1.theta', math.nan))} | {cell(m.get('snapshot_1.theta_extent', math.nan))} |")
    print()
    for k in range(2, len(series)):
        p = order(speeds[k - 2], speeds[k - 1], speeds[k], rows[k - 1][2], rows[k][2])
        print(f"- the steps {100 * speeds[k - 2]:g} → {100 * speeds[k - 1]:g} → {100 * speeds[k]:g} cm/s "
              f"({100 * rows[k - 1][2]:+.2f} and {100 * rows[k][2]:+.2f} %) give the order {cell(p)} in the speed")
    if starts:
        print_starts(starts, lattice, lo)

    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, (a, b) = plt.subplots(1, 2, figsize=(11, 4.2))
    for rid, run, sp in zip(ids, series, speeds):
        d, f = curve(run)
        a.plot(100 * d, f, lw=1, label=f"{100 * sp:g} cm/s")
    a.set_xlabel("δ (cm)")
    a.set_ylabel("F/F0")
    a.set_title(f"load at {len(series)} trapdoor speeds")
    a.legend(fontsize=8)
    vv = np.array([r[0] for r in rows])
    b.plot(100 * vv, [100 * r[1] for r in rows], "o-", label="F/F0 mean shift from the slowest")
    b.plot(100 * vv, [-100 * r[4] for r in rows], "s--", label="−dW_v/dδ / F0 (viscosity)")
    b.plot(100 * vv, [-100 * r[3] for r in rows], "^--", label="−dE_k/dδ / F0 (kinetic)")
    b.axhline(0, color="grey", lw=0.5)
    b.set_xlabel("trapdoor speed (cm/s)")
    b.set_ylabel("per cent of F0")
    b.set_title(f"what the speed moves, means over δ ≥ {1000 * lo:.3g} mm")
    b.legend(fontsize=8)
    fig.tight_layout()
    save_figure(fig, args.figure, dpi=130)


def check_starts(db, starts, lattice):
    """Fails unless each start's run has a lattice run at its speed (`lattice`: {speed: (id, run)})
    that differs from it only in the start."""
    for rid, run in starts.items():
        v = speed(run)
        if v not in lattice:
            fail(f"{db}: start run {rid} is at {100 * v:g} cm/s, where the series has no done run")
        lid, lrun = lattice[v]
        other = differences_beyond_start(lrun["params"], run["params"])
        if other:
            fail(f"{db}: start run {rid} differs from the lattice run {lid} in {', '.join(other)}, not only the start")


def print_starts(starts, lattice, lo):
    """The starts' table (--starts, checked by check_starts): `lattice` is {speed: (id, run)} of the
    series, `lo` its window."""
    print("\nFrom starts off the lattice, against the series' lattice run at the same speed (means over the "
          "same window):\n")
    print("| run | speed (cm/s) | start | F/F0 mean shift (%) | RMS difference (%) | estimate from its start's runs (%) "
          "| θ top-20 (°) | θ extent (°) |")
    print("|---|---|---|---|---|---|---|---|")
    seed = lambda r: int(starts[r]["params"]["scene.jitter_seed"])  # noqa: E731
    by_speed, by_start = {}, {}
    for rid in sorted(starts, key=lambda r: (speed(starts[r]), seed(r))):
        run = starts[rid]
        v = speed(run)
        by_speed.setdefault(v, [lattice[v]]).append((rid, run))
        key = (float(run["params"]["scene.jitter"]), seed(rid))
        by_start.setdefault(key, []).append(run)
    for rid in sorted(starts, key=lambda r: (speed(starts[r]), seed(r))):
        run = starts[rid]
        v = speed(run)
        own = by_start[(float(run["params"]["scene.jitter"]), seed(rid))]
        m = run["metrics"]
        print(f"| {rid} | {100 * v:g} | {float(run['params']['scene.jitter']):g} dx, seed {seed(rid)} "
              f"| {100 * mean_shift(run, lattice[v][1], lo):.2f} | {100 * rms_difference(run, lattice[v][1]):.2f} "
              f"| {cell(100 * richardson(own, own.index(run)) if len(own) > 1 else math.nan)} "
              f"| {cell(m.get('snapshot_1.theta', math.nan))} | {cell(m.get('snapshot_1.theta_extent', math.nan))} |")
    print()
    for v, group in sorted(by_speed.items()):
        pairs = [(abs(mean_shift(b, a, lo)), a_id, b_id) for i, (a_id, a) in enumerate(group)
                 for (b_id, b) in group[i + 1:]]
        big = max(pairs)
        print(f"- at {100 * v:g} cm/s the {len(group)} starts' mean F/F0 differ by up to {100 * big[0]:.2f} % "
              f"({big[1]} and {big[2]})")


if __name__ == "__main__":
    main()
