#!/usr/bin/python3
"""How one scene's answer moves with the trapdoor's speed, from the run catalogue: a study whose
runs differ only in stages.lowering.speed (workflows/speed_series_cs.toml).

    /usr/bin/python3 analysis/speed_series.py CATALOG FIGURE [--study STUDY] [--starts STUDY]

STUDY (default speed_series_cs) is a study file's path or a name in workflows/ (its runs are
those `caldera run --dry-run` lists; CALDERA names the binary, default build/caldera). Prints
markdown, and draws FIGURE (PNG): the F/F0 curves at every speed, and the load's shift and the
run's own energy terms against the speed.

For each done run, against the slowest (all over F0, on the slowest run's samples past both
runs' ramps, each curve interpolated linearly):
- `mean shift`, the mean of the run's F/F0 less the slowest's; `step`, the same against the next
  slower run, and that over the difference of their speeds (per cm/s): a constant in the speed
  means the load moves in proportion to it, the order 1 that `caldera estimate --along
  stages.lowering.speed` assumes;
- the run's own energy terms past its ramp, each as a force over F0: the kinetic energy's rate
  of growth per unit of displacement, dE_k/d delta, the artificial viscosity's work per unit of
  displacement, dW_v/d delta (energy balance: F = dW_g/d delta - dW_p/d delta - dW_v/d delta -
  dE_el/d delta - dE_k/d delta, so these are the parts of the load the rate sets), and
  `lowering.kinetic_ratio_max` and `lowering.viscous_work_ratio` as catalogued;
- `estimate`: the run's F/F0 error towards a trapdoor lowered infinitely slowly, as `caldera
  estimate --along stages.lowering.speed` gives it from the whole series, and `held out`: the
  same arithmetic (study/estimate.hpp) with the slowest run left out of the series, beside
  that run's measured RMS difference from the slowest, which it must exceed to be a bound.
With --starts (workflows/speed_series_cs_starts.toml), a study of some of those runs from starts
off the lattice (scene.jitter): each such run against the series' lattice run at its speed, the
same mean shift and RMS difference, and both theta fits at snapshot 1; then, at each speed, the
largest mean shift between any two of its starts (the lattice's among them). Exits where the
study has fewer than three done runs, where two of its runs differ in more than the speed, or
where a start's run differs from the lattice run at its speed in more than the start. Needs Debian's python3-numpy and python3-matplotlib (hence /usr/bin/python3).
"""
import argparse
import json
import math
import os
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from catalogue import (caldera, check_output, connect, differences_beyond_start, done_runs, fail,  # noqa: E402
                       number, save_figure)

# What the runs of a speed series may differ in besides the speed (none of it physics).
NOT_PHYSICS = {"study.name", "study.description", "numerics.threads"}


def ramp(run):
    """The lowering's ramp (src/stage/stage.cpp, lowering_ramp): stages.lowering.ramp when given,
    else the larger of delta_max/100 and pi V^2 / (0.4 g)."""
    p = run["params"]
    if p.get("stages.lowering.ramp") is not None:
        return float(p["stages.lowering.ramp"])
    v, g = float(p["stages.lowering.speed"]), float(p["scene.g"])
    return max(float(p["stages.lowering.delta_max"]) / 100.0, math.pi * v * v / (0.4 * g) if g > 0 else 0.0)


def curve(run):
    c = np.asarray(run["curve"], dtype=float)
    return c[:, 0], c[:, 1] / run["metrics"]["F0"]


def rms_difference(run, against):
    """caldera's curve_difference (study/estimate.cpp): the RMS over against's samples, up to
    the smaller largest delta, of run's F/F0 (interpolated) less against's."""
    d, f = curve(run)
    d_a, f_a = curve(against)
    mask = d_a <= min(d.max(), d_a.max())
    return float(np.sqrt(np.mean((np.interp(d_a[mask], d, f) - f_a[mask]) ** 2)))


def mean_shift(run, slowest):
    """The mean over the slowest run's samples past both ramps of run's F/F0 less the slowest's."""
    d, f = curve(run)
    d_s, f_s = curve(slowest)
    mask = (d_s >= max(ramp(run), ramp(slowest))) & (d_s <= min(d.max(), d_s.max()))
    return float(np.mean(np.interp(d_s[mask], d, f) - f_s[mask]))


def energy_rates(db, rid, run):
    """The means past the ramp of dE_k/d delta and dW_v/d delta over F0 (NaN where the catalogue
    has no viscous work)."""
    con = connect(db)
    rows = con.execute("SELECT delta, kinetic, work_viscous FROM load_curve WHERE run_id = ? ORDER BY sample",
                       (rid,)).fetchall()
    con.close()
    d = np.array([r[0] for r in rows], dtype=float)
    k = np.array([number(r[1]) for r in rows])
    w = np.array([number(r[2]) for r in rows])
    past = d >= ramp(run)
    f0 = run["metrics"]["F0"]
    dk = np.gradient(k, d)[past]
    dw = np.gradient(w, d)[past]
    return float(np.mean(dk)) / f0, float(np.mean(dw)) / f0


def richardson(series, k):
    """The estimate of study/estimate.hpp for series[k] (series sorted by speed, slowest first):
    its difference from series[0] plus series[0]'s own error against the partner nearest twice its
    speed, by order 1."""
    v = [float(r["params"]["stages.lowering.speed"]) for r in series]
    partner = min(range(1, len(series)), key=lambda j: (abs(math.log(v[j] / (2.0 * v[0]))), j))
    own = rms_difference(series[partner], series[0]) / (v[partner] / v[0] - 1.0)
    return (0.0 if k == 0 else rms_difference(series[k], series[0])) + own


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
    # The runs' study as catalogued (a run shared with another study is selected by that too,
    # and left out below unless it is one of this study's).
    name = first.get("study.name") or args.study
    est = json.loads(caldera(["estimate", f"study = {name}",
                              "--along", "stages.lowering.speed", "--catalog", args.catalog, "--format", "json",
                              "--metrics", "snapshot_1.theta,snapshot_1.theta_extent"]))
    estimate = {row["id"]: row for row in est if row["id"] in runs}

    speeds = [float(r["params"]["stages.lowering.speed"]) for r in series]
    slowest = series[0]
    at = series[0]["metrics"].get("snapshot_1.delta", math.nan)
    print(f"Against the slowest run {ids[0]} ({100 * speeds[0]:g} cm/s). Forces over F0, in per cent; "
          f"the energy terms are means past the run's ramp; θ at snapshot 1, δ = {100 * at:.3g} cm.\n")
    print("| run | speed (cm/s) | ramp (mm) | F/F0 mean shift (%) | step (%) | per cm/s (%) | RMS difference (%) "
          "| dE_k/dδ (%) | dW_v/dδ (%) | kinetic_ratio_max | viscous_work_ratio (%) "
          "| estimate (%) | held out (%) | θ top-20 (°) | θ extent (°) |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    rows = []
    for k, (rid, run) in enumerate(zip(ids, series)):
        shift = mean_shift(run, slowest) if k else 0.0
        step = mean_shift(run, series[k - 1]) if k else math.nan
        per = step / (100 * (speeds[k] - speeds[k - 1])) if k else math.nan
        rms = rms_difference(run, slowest) if k else 0.0
        dk, dw = energy_rates(args.catalog, rid, run)
        e = estimate.get(rid, {})
        f_error = e.get("F_error")
        held = richardson(series[1:], k - 1) if k else math.nan
        m = run["metrics"]
        rows.append((speeds[k], shift, dk, dw))
        cell = (lambda x, f="{:.2f}": "—" if x is None or (isinstance(x, float) and math.isnan(x))
                else f.format(x))
        print(f"| {rid} | {100 * speeds[k]:g} | {1000 * ramp(run):.2f} | {cell(100 * shift)} | {cell(100 * step)} | {cell(100 * per, '{:.3f}')} "
              f"| {cell(100 * rms)} | {cell(100 * dk)} | {cell(100 * dw)} | {m.get('lowering.kinetic_ratio_max', math.nan):.4f} "
              f"| {cell(100 * m.get('lowering.viscous_work_ratio', math.nan))} "
              f"| {cell(None if f_error is None else 100 * float(f_error))} | {cell(100 * held)} "
              f"| {cell(m.get('snapshot_1.theta', math.nan))} | {cell(m.get('snapshot_1.theta_extent', math.nan))} |")
    v = np.array([r[0] for r in rows[1:]]) - speeds[0]
    s = np.array([r[1] for r in rows[1:]])
    slope = float(np.sum(v * s) / np.sum(v * v))  # F0's fraction per m/s: shift = slope (V - V_1)
    resid = float(np.max(np.abs(s - slope * v)))
    print(f"\nThe mean shift against the speed, fitted through the slowest run: {slope:.3f} % of F0 per cm/s, "
          f"its largest residual {100 * resid:.3f} % of F0. Were the load linear in the speed down to zero, the "
          f"slowest run's mean would lie {100 * abs(slope) * speeds[0]:.2f} % of F0 from the quasi-static load; "
          f"the estimate gives it {cell_f(estimate.get(ids[0], {}).get('F_error'))} % (RMS).")
    if starts:
        print_starts(args.catalog, starts, dict(zip(speeds, zip(ids, series))))

    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, (a, b) = plt.subplots(1, 2, figsize=(11, 4.2))
    for rid, run, sp in zip(ids, series, speeds):
        d, f = curve(run)
        a.plot(100 * d, f, lw=1, label=f"{100 * sp:g} cm/s")
    a.set_xlabel("δ (cm)")
    a.set_ylabel("F/F0")
    a.set_title("load at five trapdoor speeds")
    a.legend(fontsize=8)
    vv = np.array([r[0] for r in rows])
    b.plot(100 * vv, [100 * r[1] for r in rows], "o-", label="F/F0 mean shift from the slowest")
    b.plot(100 * vv, 100 * slope * (vv - speeds[0]), "k:", lw=1, label="linear fit through the slowest")
    b.plot(100 * vv, [-100 * r[3] for r in rows], "s--", label="−dW_v/dδ / F0 (viscosity)")
    b.plot(100 * vv, [-100 * r[2] for r in rows], "^--", label="−dE_k/dδ / F0 (kinetic)")
    b.axhline(0, color="grey", lw=0.5)
    b.set_xlabel("trapdoor speed (cm/s)")
    b.set_ylabel("per cent of F0")
    b.set_title("what the speed moves, past the ramp")
    b.legend(fontsize=8)
    fig.tight_layout()
    save_figure(fig, args.figure, dpi=130)


def print_starts(db, starts, lattice):
    """The starts' table (--starts): `lattice` is {speed: (id, run)} of the series."""
    print("\nFrom starts off the lattice, against the series' lattice run at the same speed:\n")
    print("| run | speed (cm/s) | start | F/F0 mean shift (%) | RMS difference (%) | θ top-20 (°) "
          "| θ extent (°) |")
    print("|---|---|---|---|---|---|---|")
    by_speed = {}
    for rid in sorted(starts, key=lambda r: (float(starts[r]["params"]["stages.lowering.speed"]),
                                             int(starts[r]["params"]["scene.jitter_seed"]))):
        run = starts[rid]
        v = float(run["params"]["stages.lowering.speed"])
        if v not in lattice:
            fail(f"{db}: start run {rid} is at {100 * v:g} cm/s, where the series has no done run")
        lid, lrun = lattice[v]
        other = differences_beyond_start(lrun["params"], run["params"])
        if other:
            fail(f"{db}: start run {rid} differs from the lattice run {lid} in {', '.join(other)}, not only the start")
        m = run["metrics"]
        print(f"| {rid} | {100 * v:g} | {float(run['params']['scene.jitter']):g} dx, seed "
              f"{int(run['params']['scene.jitter_seed'])} | {100 * mean_shift(run, lrun):.2f} "
              f"| {100 * rms_difference(run, lrun):.2f} | {m.get('snapshot_1.theta', math.nan):.2f} "
              f"| {m.get('snapshot_1.theta_extent', math.nan):.2f} |")
        by_speed.setdefault(v, [(lid, lrun)]).append((rid, run))
    print()
    for v, group in sorted(by_speed.items()):
        pairs = [(abs(mean_shift(b, a)), a_id, b_id) for i, (a_id, a) in enumerate(group)
                 for (b_id, b) in group[i + 1:]]
        big = max(pairs)
        print(f"- at {100 * v:g} cm/s the {len(group)} starts' mean F/F0 differ by up to {100 * big[0]:.2f} % "
              f"({big[1]} and {big[2]})")


def cell_f(x):
    return "—" if x is None else f"{100 * float(x):.2f}"


if __name__ == "__main__":
    main()
