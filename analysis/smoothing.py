#!/usr/bin/python3
"""Fig. 9 of the paper from the catalogue: F/F0 against delta for the critical-state sandbox at
several smoothing lengths h, with eta_c held constant (study paper_smoothing_eta) and with
eta_c = ell/h (paper_smoothing_ell), side by side, as PNG; and the spread of the curves past
delta = 1 cm. With --series dx, the same for h = 1.5 dx at several dx (paper_smoothing_dx_eta
and paper_smoothing_dx_ell), where h changes with the particle spacing.

    /usr/bin/python3 analysis/smoothing.py CATALOG OUT.png [--from 0.01] [--series h|dx] [--recovery FROM TO]

The spread at a displacement is (largest - smallest) / mean of the curves' F/F0 there (each
curve interpolated linearly); the figure printed is its largest value over delta from --from to
the end of the shortest curve. The paper's claim (Section 5.4): within 5 % with eta_c = ell/h,
visibly apart with eta_c constant.
Needs Debian's python3-matplotlib and python3-numpy (hence /usr/bin/python3).
"""
import argparse
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from catalogue import check_output, done_runs, fail, save_figure  # noqa: E402

STUDIES = {
    "h": [("paper_smoothing_eta", "η_c = 0.1 at every h"), ("paper_smoothing_ell", "η_c = ℓ/h, ℓ = 0.6 mm")],
    "dx": [("paper_smoothing_dx_eta", "η_c = 0.1 at every h"), ("paper_smoothing_dx_ell", "η_c = ℓ/h, ℓ = 0.6 mm")],
}
TITLES = {
    "h": "critical-state sandbox (H = B = 0.2 m, dx = 4 mm) at three smoothing lengths: Fig. 9",
    "dx": "critical-state sandbox (H = B = 0.2 m), h = 1.5 dx at four particle spacings: Fig. 9 over dx",
}


def curves(db, study, series):
    """(the series' value, label, id, delta, F/F0) of each done run, in the series' order."""
    out = []
    for rid, r in done_runs(db, study).items():
        c = np.asarray(r["curve"], dtype=float)
        ratio, dx = float(r["params"]["numerics.h_over_dx"]), float(r["params"]["scene.dx"])
        if series == "h":
            key, label = ratio, f"h = {ratio:g} dx"
        else:
            key, label = dx, f"dx = {dx * 1000:g} mm, h = {ratio * dx * 1000:g} mm"
        out.append((key, label, rid, c[:, 0], c[:, 1] / r["metrics"]["F0"]))
    return sorted(out)


def spread(cs, start, stop=None):
    end = min(d.max() for _, _, _, d, _ in cs)
    if stop is not None:
        end = min(end, stop)
    grid = np.linspace(start, end, 200)
    values = np.array([np.interp(grid, d, f) for _, _, _, d, f in cs])
    s = (values.max(axis=0) - values.min(axis=0)) / values.mean(axis=0)
    return float(s.max()), float(grid[int(np.argmax(s))])


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("catalog")
    ap.add_argument("out")
    ap.add_argument("--from", dest="start", type=float, default=0.01, help="spread from this delta (m)")
    ap.add_argument("--recovery", type=float, nargs=2, metavar=("FROM", "TO"), default=None,
                    help="also print the spread over this range of delta (m), e.g. the recovery phase 0.001 0.01")
    ap.add_argument("--series", choices=("h", "dx"), default="h",
                    help="h: three h at dx = 4 mm (default); dx: h = 1.5 dx at several dx")
    args = ap.parse_args()
    check_output(args.out, "figure")
    series = {study: curves(args.catalog, study, args.series) for study, _ in STUDIES[args.series]}
    if not any(series.values()):
        fail(f"{args.catalog}: neither {' nor '.join(series)} has a done run")
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.2), sharey=True)
    for ax, (study, label) in zip(axes, STUDIES[args.series]):
        cs = series[study]
        for _, name, rid, d, f in cs:
            ax.plot(d * 100, f, lw=1.2, label=name)
        title = f"{label}"
        if len(cs) >= 2:
            s, at = spread(cs, args.start)
            title += f"\nspread past δ = {args.start * 100:g} cm: {100 * s:.1f} % (largest at {at * 100:.2f} cm)"
            unit = "h = {} dx" if args.series == "h" else "dx = {} m"
            print(f"{study}: {len(cs)} runs ({unit.format(', '.join(f'{k:g}' for k, *_ in cs))}); largest spread of "
                  f"F/F0 past delta = {args.start * 100:g} cm: {100 * s:.2f} % at delta = {at * 100:.2f} cm")
            if args.recovery:
                r, r_at = spread(cs, args.recovery[0], args.recovery[1])
                print(f"{study}: largest spread over delta = {args.recovery[0] * 100:g} to {args.recovery[1] * 100:g} cm: "
                      f"{100 * r:.2f} % at delta = {r_at * 100:.2f} cm")
        else:
            print(f"{study}: {len(cs)} done runs; no spread to report")
        ax.axvline(args.start * 100, color="gray", lw=0.8, ls=":")
        ax.set_title(title, fontsize=10)
        ax.set_xlabel("trapdoor displacement δ (cm)")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    axes[0].set_ylabel("F / F0")
    fig.suptitle(TITLES[args.series])
    fig.tight_layout()
    save_figure(fig, args.out, dpi=130)
    plt.close(fig)
    print(args.out)


if __name__ == "__main__":
    main()
