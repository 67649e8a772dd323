#!/usr/bin/python3
"""A ringing load from the catalogue: for each done run of a study (default load_ringing), the
load's dominant period and RMS oscillation in windows of delta, against the soil column's
quarter-wave period, and the F/F0 curves as PNG.

    /usr/bin/python3 analysis/ringing.py CATALOG OUT.png [STUDY] [--window 0.005] [--fields FIELDS.png]

OUT.png may be "-" for the table alone. --fields also draws each run's accumulated shear strain
at its end, three runs to a row, which shows the mechanism each run has come to.

In each window the load F/F0 is taken against time, a quadratic trend is subtracted, and the
period is that of the largest peak of the remainder's spectrum (Hann window; "-" when the peak
is in the lowest two bins, the trend's remainder), with the RMS of the remainder beside it.
The quarter-wave period of a column of height H on a rigid base with a free top is 4H/c_p,
c_p = sqrt(M/rho), M = E (1 - nu)/((1 + nu)(1 - 2 nu)) the constrained modulus. A window needs
at least 32 samples: record the load finely (stages.lowering.record_every) for this.
Needs Debian's python3-matplotlib and python3-numpy (hence /usr/bin/python3).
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
from catalogue import check_output, done_runs, fail, open_results, save_figure, snapshot_keys  # noqa: E402
from kilauea import draw_strain_panels, results_file  # noqa: E402


def quarter_wave(p):
    e, nu, rho, h = (float(p[k]) for k in ("material.E", "material.nu", "material.rho", "scene.H"))
    m = e * (1 - nu) / ((1 + nu) * (1 - 2 * nu))
    return 4 * h / math.sqrt(m / rho)


# What a run's label adds where the runs shown differ in it: (key, name, unit, scale to the unit).
VARIED = (("scene.H", "H", "m", 1.0), ("scene.dx", "dx", "mm", 1e3), ("stages.lowering.speed", "V", "cm/s", 1e2))


def residual_friction(p):
    """material.phir, or phi0 where the run left it to its derived default (no softening)."""
    return float(p.get("material.phir", p["material.phi0"]))


def describe(p, usual=None):
    """A run's settings; `usual` ({key: value}, from usual_settings) adds the depth, dx and the
    trapdoor's speed where the run's differ from the most common among the runs shown."""
    text = (f"E = {float(p['material.E']) / 1e6:g} MPa, α = {float(p['numerics.alpha_visc']):g}, "
            f"repulsion {float(p['numerics.wall_repulsion']):g}, φr = {residual_friction(p):g}°, "
            f"ψ0 = {float(p['material.psi0']):g}°" + softening(p))
    for key, name, unit, scale in VARIED:
        if usual and key in p and float(p[key]) != usual.get(key):
            text += f", {name} = {float(p[key]) * scale:g} {unit}"
    return text


def usual_settings(runs):
    """The depth, dx and trapdoor speed that more than half the runs share; none where no value
    is that common, so that every run is labelled with its own."""
    usual = {}
    for key, _, _, _ in VARIED:
        values = [float(r["params"][key]) for r in runs.values() if key in r["params"]]
        common = max(values, key=values.count) if values else None
        if common is not None and (2 * values.count(common) > len(values) or len(values) == 1):
            usual[key] = common
    return usual


def softening(p):
    """How the run softens, where it is not load_ringing's usual eta_c = 0.1."""
    if not int(p["material.softening"]):
        return ", no softening"
    if "material.ell" in p:
        return f", η_c = ℓ/h, ℓ = {float(p['material.ell']) * 1e3:g} mm"
    eta = float(p["material.eta_c"])
    return "" if eta == 0.1 else f", η_c = {eta:g}"


def windows(curve, time, f0, width):
    """(from, to, period s, RMS, mean F/F0) per window of delta that holds 32 samples or more."""
    c = np.asarray(curve, dtype=float)
    d, f, t = c[:, 0], c[:, 1] / f0, np.asarray(time, dtype=float)
    out = []
    lo = 0.0
    while lo + width <= d.max() + 1e-12:
        m = (d >= lo) & (d < lo + width)
        if m.sum() >= 32:
            tt, ff = t[m], f[m]
            rest = ff - np.polyval(np.polyfit(tt, ff, 2), tt)
            spec = np.abs(np.fft.rfft(rest * np.hanning(len(rest))))
            freq = np.fft.rfftfreq(len(rest), float(np.median(np.diff(tt))))
            k = int(np.argmax(spec[1:])) + 1
            # A peak in the lowest two bins is the trend's remainder, not an oscillation: no period.
            period = 1.0 / freq[k] if k > 2 else float("nan")
            out.append((lo, lo + width, period, float(rest.std()), float(ff.mean())))
        lo += width
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("catalog")
    ap.add_argument("out")
    ap.add_argument("study", nargs="?", default="load_ringing")
    ap.add_argument("--window", type=float, default=0.005, help="window of delta (m)")
    ap.add_argument("--fields", metavar="FIELDS.png", help="also draw each run's shear strain at its end")
    args = ap.parse_args()
    if args.out != "-":
        check_output(args.out, "figure")
    if args.fields:
        check_output(args.fields, "figure")
    runs = done_runs(args.catalog, args.study)
    if not runs:
        fail(f"{args.catalog}: study {args.study} has no done runs")
    if args.fields:
        for rid in runs:  # every results file the fields need, read before anything is drawn
            path = results_file(args.catalog, rid)
            with open_results(path) as f:
                snapshot_keys(f, path)
    usual = usual_settings(runs)
    fig, ax = plt.subplots(figsize=(9, 4.5))
    print(f"{'run':16s}  {'settings':84s} {'delta (mm)':>11s} {'period (ms)':>11s} {'4H/c_p (ms)':>11s} "
          f"{'RMS':>7s} {'mean F/F0':>9s}")
    for number, (rid, r) in enumerate(runs.items()):
        p = r["params"]
        f0 = r["metrics"]["F0"]
        c = np.asarray(r["curve"], dtype=float)
        # The colour cycle has ten colours: the next ten runs are dashed.
        ax.plot(c[:, 0] * 100, c[:, 1] / f0, lw=0.8, ls="-" if number % 20 < 10 else "--", label=describe(p, usual))
        for lo, hi, period, rms, mean in windows(r["curve"], r["time"], f0, args.window):
            shown = "-" if math.isnan(period) else f"{period * 1e3:.2f}"
            print(f"{rid}  {describe(p, usual):84s} {lo * 1e3:5.1f}-{hi * 1e3:<5.1f} {shown:>11s} "
                  f"{quarter_wave(p) * 1e3:11.2f} {rms:7.3f} {mean:9.3f}")
    if args.fields:
        draw_strain_panels(args.catalog, runs, list(runs), args.fields, f"{args.study}: shear strain at the end",
                           lambda r: describe(r["params"], usual), columns=3)
        print(args.fields)
    if args.out == "-":
        plt.close(fig)
        return
    ax.set_xlabel("trapdoor displacement δ (cm)")
    ax.set_ylabel("F / F0")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    first = next(iter(runs.values()))
    step = float(np.median(np.diff(np.asarray(first["time"], dtype=float)))) * 1e3
    depths = sorted({float(r["params"]["scene.H"]) for r in runs.values()})
    ax.set_title(f"{args.study}: H = {', '.join(f'{d:g}' for d in depths)} m, load sampled every {step:.2g} ms",
                 fontsize=10)
    fig.tight_layout()
    save_figure(fig, args.out, dpi=130)
    plt.close(fig)
    print(args.out)


if __name__ == "__main__":
    main()
