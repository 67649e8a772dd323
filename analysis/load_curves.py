#!/usr/bin/python3
"""F/F0 against delta for several results files on one plot (Mullet, Segall & Favero Neto 2023,
Fig. 8), each labelled by its study and the parameters given with --label-keys.

    /usr/bin/python3 analysis/load_curves.py OUT.png RESULTS.h5... [--label-keys k1,k2]
        [--catalog DB --study STUDY]  (the study's runs too, in its sweep's order, their results
                                       files found from the catalogue)
        [--by-height]  (plot against delta/H instead of delta, as in Fig. 10)
        [--include-failed]  (draw what a failed run recorded, dashed, labelled with where it stopped)
        [--at DELTA]  (print F/F0 at this displacement too, in m, interpolated linearly)

Prints Fy_min/F0, delta at the minimum, Fy_final/F0 and the wall time of each run.
"""
import argparse
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from catalogue import check_output, fail, load_runs, open_results, save_figure, study_ids  # noqa: E402
from fields import results_file  # noqa: E402


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("out")
    ap.add_argument("results", nargs="*")
    ap.add_argument("--catalog", help="the catalogue that --study's runs are found in")
    ap.add_argument("--study", help="draw this study's runs (with --catalog)")
    ap.add_argument("--label-keys", default="material.softening,material.phir")
    ap.add_argument("--by-height", action="store_true")
    ap.add_argument("--include-failed", action="store_true")
    ap.add_argument("--at", type=float, help="print F/F0 at this displacement (m) too")
    args = ap.parse_args()
    keys = [k for k in args.label_keys.split(",") if k]
    if bool(args.catalog) != bool(args.study):
        fail("--catalog and --study go together: the study's runs are found in the catalogue")
    check_output(args.out, "figure")
    if args.study:
        runs = load_runs(args.catalog, study_ids(args.catalog, args.study))
        if not runs:
            fail(f"{args.catalog}: holds no run of study {args.study} (run it first)")
        for rid, run in runs.items():
            if run["status"] == "done" or (args.include_failed and run["status"] == "failed"):
                args.results.append(results_file(args.catalog, rid))
            else:
                print(f"run {rid}: skipped, the run is {run['status']}", file=sys.stderr)
    if not args.results:
        fail("nothing to draw: give results files, or --catalog and --study")
    for path in args.results:  # every input, before anything is drawn
        with open_results(path) as f:
            for group in ("parameters", "load_curve"):
                if group not in f:
                    fail(f"{path}: not a caldera results file (expected its {group} group)")
    fig, ax = plt.subplots(figsize=(6.5, 4.5))
    at_head = f" {'F/F0 at ' + format(args.at * 100, 'g') + ' cm':>14}" if args.at is not None else ""
    print(f"{'Fy_min/F0':>9} {'at (mm)':>8}{at_head} {'Fy_final/F0':>11} {'wall_s':>8} {'steps':>8}  run")
    for path in args.results:
        with open_results(path) as f:
            done = f.attrs.get("status") == "done"
            if not done and not (args.include_failed and "load_curve" in f):
                print(f"{path}: skipped, the run is {f.attrs.get('status')}", file=sys.stderr)
                continue
            p = f["parameters"].attrs
            delta = np.asarray(f["load_curve"]["delta"])
            fy = np.asarray(f["load_curve"]["fy"])
            label = f.attrs["study"] + "".join(f", {k.split('.')[-1]}={p[k]}" for k in keys if k in p)
            x = delta / float(p["scene.H"]) if args.by_height else delta * 100.0
            if done:
                m = {k: float(v[0]) for k, v in f["metrics"].items()}
                f0 = m["F0"]
                at = ""
                if args.at is not None:
                    reached = len(delta) > 0 and delta[-1] >= args.at
                    at = f" {float(np.interp(args.at, delta, fy / f0)):14.3f}" if reached else f" {'-':>14}"
                print(f"{m['Fy_min_ratio']:9.3f} {m['delta_at_Fy_min'] * 1000:8.2f}{at} {m['Fy_final_ratio']:11.3f} "
                      f"{m['wall_seconds']:8.1f} {int(m['steps']):8d}  {label}: {os.path.relpath(path)}")
                ax.plot(x, fy / f0, lw=1.3, label=label)
            else:
                # A failed run has no metrics; F0 is rho g H B within 0.1 % (the geostatic check).
                f0 = float(p["material.rho"]) * float(p["scene.g"]) * float(p["scene.H"]) * float(p["scene.B"])
                stop = delta[-1] * 100.0 if len(delta) else 0.0
                print(f"{'':9} {'':8}{' ' * 15 if args.at is not None else ''} {'':11} {'':8} {'':8}  {label}: {os.path.relpath(path)}: failed at delta = {stop:.2f} cm: "
                      f"{f.attrs.get('error', '')[:100]}")
                ax.plot(x, fy / f0, lw=1.3, ls="--", label=f"{label} (stopped at δ = {stop:.1f} cm)")
    ax.set_xlabel("δ / H" if args.by_height else "trapdoor displacement δ (cm)")
    ax.set_ylabel("F / F0")
    ax.set_ylim(0, 1.05)
    ax.set_xlim(left=0)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    save_figure(fig, args.out, dpi=150)
    print(args.out)


if __name__ == "__main__":
    main()
