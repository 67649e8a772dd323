#!/usr/bin/python3
"""Where a softer E stops mattering, from the run catalogue: a study whose runs differ only in
material.E and the trapdoor's speed, lowered at one viscous number (V in proportion to E^-1/2,
so that Monaghan's viscous stress, which grows with the sound speed and the rate, stays the
same; workflows/stiffness_series_cs.toml), some of the stiffest from starts off the lattice.

    /usr/bin/python3 analysis/stiffness_series.py CATALOG FIGURE [--study STUDY]

STUDY (default stiffness_series_cs) is a study file's path or a name in workflows/. Prints
markdown, and draws FIGURE (PNG): F/F0 against delta/H and against the elastoplastic number
Lambda_ep of Eq. 4 (G delta / (rho g H^2 tan phi0)), whose value 3 marks where, by the paper's
Section 5.5, elasticity stops mattering.

Each lattice run is set against the stiffest lattice run: the mean and RMS of its F/F0 less the
stiffest's over windows of delta (past both runs' ramps; the stiffest's samples, the other
interpolated), its delta_lambda_ep_3, and theta top-20 at every snapshot (the lowering's last is at its end). Each
start off the lattice is set against the lattice run of its E the same way: what the start alone
moves. Exits where the study has fewer than two done lattice runs, where its runs differ in more
than E, the speed and the start, or where their viscous numbers differ by more than 1 %. Needs
Debian's python3-numpy and python3-matplotlib (hence /usr/bin/python3).
"""
import argparse
import math
import os
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from catalogue import check_output, done_runs, fail, save_figure  # noqa: E402
from speed_series import curve, ramp  # noqa: E402

# What the runs may differ in besides E and the speed: the start, and what is not physics.
FREE = {"material.E", "stages.lowering.speed", "scene.jitter", "scene.jitter_seed",
        "study.name", "study.description", "numerics.threads"}
WINDOWS = [(0.0, 0.125), (0.125, 0.25), (0.25, 0.5), (0.5, 1.0)]  # of delta_max


def windows(run, against):
    """[(mean, rms)] of run's F/F0 less against's over WINDOWS, on against's samples past both ramps."""
    d, f = curve(run)
    d_a, f_a = curve(against)
    top = min(d.max(), d_a.max())
    out = []
    for lo, hi in WINDOWS:
        mask = (d_a >= max(lo * top, ramp(run), ramp(against))) & (d_a < hi * top if hi < 1 else d_a <= top)
        x = np.interp(d_a[mask], d, f) - f_a[mask]
        out.append((float(np.mean(x)), float(np.sqrt(np.mean(x * x)))) if x.size else (math.nan, math.nan))
    return out


def thetas(run):
    """theta top-20 at each snapshot (the lowering takes one at its end too), by its delta."""
    m = run["metrics"]
    return sorted((m[k], m[k.replace(".delta", ".theta")]) for k in m
                  if k.startswith("snapshot_") and k.endswith(".delta") and k.replace(".delta", ".theta") in m)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("catalog")
    ap.add_argument("figure")
    ap.add_argument("--study", default="stiffness_series_cs")
    args = ap.parse_args()
    check_output(args.figure, "figure")
    runs = done_runs(args.catalog, args.study)
    lattice = {r: run for r, run in runs.items() if not float(run["params"].get("scene.jitter") or 0.0)}
    if len(lattice) < 2:
        fail(f"{args.catalog}: study {args.study} has {len(lattice)} done runs on the lattice; expected two or more")
    order = sorted(lattice, key=lambda r: float(lattice[r]["params"]["material.E"]))
    stiffest = lattice[order[-1]]
    for rid, run in runs.items():
        other = sorted(k for k in set(stiffest["params"]) | set(run["params"])
                       if k not in FREE and not k.startswith("output.")
                       and stiffest["params"].get(k) != run["params"].get(k))
        if other:
            fail(f"{args.catalog}: run {rid} differs from run {order[-1]} in {', '.join(other)}, "
                 "not only E, the speed and the start")
        vn, ref = run["metrics"].get("viscous_number", math.nan), stiffest["metrics"].get("viscous_number", math.nan)
        if not abs(vn - ref) <= 0.01 * abs(ref):
            fail(f"{args.catalog}: run {rid}'s viscous_number is {vn:.4g}, the stiffest run's {ref:.4g}; "
                 "the series keeps one (V in proportion to E^-1/2)")
    by_e = {float(lattice[r]["params"]["material.E"]): lattice[r] for r in order}
    for rid in set(runs) - set(lattice):
        e = float(runs[rid]["params"]["material.E"])
        if e not in by_e:
            fail(f"{args.catalog}: start run {rid} has E = {e:g}, where the study has no done lattice run")
    top = float(stiffest["params"]["stages.lowering.delta_max"])
    heads = " | ".join(f"δ {1000 * lo * top:g}–{1000 * hi * top:g} mm: mean, RMS (%)" for lo, hi in WINDOWS)
    snaps = thetas(stiffest)
    if any(len(thetas(run)) != len(snaps) for run in runs.values()):
        fail(f"{args.catalog}: the runs of {args.study} do not all have {len(snaps)} snapshots")
    theta_heads = " | ".join(f"θ top-20 at {100 * d:.2g} cm (°)" for d, _ in snaps)

    def row(rid, run, against):
        p, m = run["params"], run["metrics"]
        start = (f"{float(p['scene.jitter']):g} dx, seed {int(p['scene.jitter_seed'])}"
                 if float(p.get("scene.jitter") or 0.0) else "lattice")
        cells = " | ".join("—" if math.isnan(a) else f"{100 * a:+.2f}, {100 * b:.2f}" for a, b in windows(run, against))
        th = " | ".join(f"{t:.2f}" for _, t in thetas(run))
        return (f"| {rid} | {float(p['material.E']) / 1e6:g} | {100 * float(p['stages.lowering.speed']):g} | {start} "
                f"| {1000 * m['delta_lambda_ep_3']:.3g} | {cells} | {th} |")

    print(f"At viscous_number {stiffest['metrics']['viscous_number']:.3f}. Lattice runs against the stiffest "
          f"({order[-1]}, E = {float(stiffest['params']['material.E']) / 1e6:g} MPa); starts off the lattice "
          "against the lattice run of their E. F/F0 differences in per cent of F0, over windows of δ (up to the "
          "smaller of the two runs' largest δ) that begin no earlier than both runs' ramps end.\n")
    print(f"| run | E (MPa) | speed (cm/s) | start | δ at Λ_ep = 3 (mm) | {heads} | {theta_heads} |")
    print("|---|---|---|---|---|" + "---|" * (len(WINDOWS) + len(snaps)))
    for rid in order:
        print(row(rid, lattice[rid], stiffest))
    for rid in sorted(set(runs) - set(lattice), key=lambda r: (float(runs[r]["params"]["material.E"]),
                                                                int(runs[r]["params"]["scene.jitter_seed"]))):
        print(row(rid, runs[rid], by_e[float(runs[rid]["params"]["material.E"])]))

    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, (a, b) = plt.subplots(1, 2, figsize=(11, 4.2))
    h = float(stiffest["params"]["scene.H"])
    for rid in order:
        run = lattice[rid]
        d, f = curve(run)
        lam = 3.0 * d / run["metrics"]["delta_lambda_ep_3"]
        label = f"E = {float(run['params']['material.E']) / 1e6:g} MPa, {100 * float(run['params']['stages.lowering.speed']):g} cm/s"
        a.plot(d / h, f, lw=1, label=label)
        b.semilogx(lam[lam > 0], f[lam > 0], lw=1, label=label)
    a.set_xlabel("δ/H")
    a.set_ylabel("F/F0")
    a.set_title("one viscous number, four stiffnesses")
    a.legend(fontsize=8)
    b.axvline(3.0, color="grey", lw=0.8, ls=":")
    b.set_xlabel("Λ_ep = G δ / (ρ g H² tan φ0)")
    b.set_ylabel("F/F0")
    b.set_title("against Λ_ep (dotted: 3)")
    fig.tight_layout()
    save_figure(fig, args.figure, dpi=130)


if __name__ == "__main__":
    main()
