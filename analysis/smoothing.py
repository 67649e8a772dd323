#!/usr/bin/python3
"""Fig. 9 of the paper from the catalogue: F/F0 against delta for the critical-state sandbox at
several smoothing lengths h, with eta_c held constant (study paper_smoothing_eta) and with
eta_c = ell/h (paper_smoothing_ell), side by side, as PNG; and the spread of the curves past
delta = 1 cm.

    /usr/bin/python3 analysis/smoothing.py CATALOG OUT.png [--from 0.01]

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
from catalogue import done_runs  # noqa: E402

STUDIES = [("paper_smoothing_eta", "η_c = 0.1 at every h"), ("paper_smoothing_ell", "η_c = ℓ/h, ℓ = 0.6 mm")]


def curves(db, study):
    out = []
    for rid, r in done_runs(db, study).items():
        c = np.asarray(r["curve"], dtype=float)
        out.append((float(r["params"]["numerics.h_over_dx"]), rid, c[:, 0], c[:, 1] / r["metrics"]["F0"]))
    return sorted(out)


def spread(cs, start):
    end = min(d.max() for _, _, d, _ in cs)
    grid = np.linspace(start, end, 200)
    values = np.array([np.interp(grid, d, f) for _, _, d, f in cs])
    s = (values.max(axis=0) - values.min(axis=0)) / values.mean(axis=0)
    return float(s.max()), float(grid[int(np.argmax(s))])


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("catalog")
    ap.add_argument("out")
    ap.add_argument("--from", dest="start", type=float, default=0.01, help="spread from this delta (m)")
    args = ap.parse_args()
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.2), sharey=True)
    for ax, (study, label) in zip(axes, STUDIES):
        cs = curves(args.catalog, study)
        for h, rid, d, f in cs:
            ax.plot(d * 100, f, lw=1.2, label=f"h = {h:g} dx")
        title = f"{label}"
        if len(cs) >= 2:
            s, at = spread(cs, args.start)
            title += f"\nspread past δ = {args.start * 100:g} cm: {100 * s:.1f} % (largest at {at * 100:.2f} cm)"
            print(f"{study}: {len(cs)} runs (h = {', '.join(f'{h:g}' for h, *_ in cs)} dx); largest spread of F/F0 "
                  f"past delta = {args.start * 100:g} cm: {100 * s:.2f} % at delta = {at * 100:.2f} cm")
        else:
            print(f"{study}: {len(cs)} done runs; no spread to report")
        ax.axvline(args.start * 100, color="gray", lw=0.8, ls=":")
        ax.set_title(title, fontsize=10)
        ax.set_xlabel("trapdoor displacement δ (cm)")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    axes[0].set_ylabel("F / F0")
    fig.suptitle("critical-state sandbox (H = B = 0.2 m, dx = 4 mm) at three smoothing lengths: Fig. 9")
    fig.tight_layout()
    fig.savefig(args.out, dpi=130)
    plt.close(fig)
    print(args.out)


if __name__ == "__main__":
    main()
