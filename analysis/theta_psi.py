#!/usr/bin/python3
"""theta against psi from the run catalogue (Mullet, Segall & Favero Neto 2023, Fig. 5): the
top-20 fit (dots) and the 25 % extent fit (open squares), associative runs (phi = psi) and runs
at fixed phi apart, beside the line theta = psi.

    /usr/bin/python3 analysis/theta_psi.py CATALOG OUT.png [STUDY [DELTA]]

STUDY defaults to paper_theta_psi (its runs are those workflows/STUDY.toml expands into, as
`caldera run --dry-run` lists them; CALDERA names the binary, default build/caldera); DELTA (m) picks the
snapshot nearest that displacement instead of the end of the run. Only runs that are done
count. Prints one row per run (phi0, psi0, delta, theta, theta_extent and their differences
from psi, wall time) and writes OUT.png.
"""
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from catalogue import done_runs  # noqa: E402


def read(db, study, at):
    runs = []
    for rid, run in done_runs(db, study).items():
        p, m = run["params"], run["metrics"]
        r = {"id": rid, "phi0": p["material.phi0"], "psi0": p["material.psi0"],
             "delta": p["stages.lowering.delta_max"], "theta": m["theta"], "theta_extent": m["theta_extent"],
             "wall_seconds": m.get("wall_seconds", float("nan"))}
        if at is not None:
            snaps = sorted({int(k.split(".")[0][9:]) for k in m if k.startswith("snapshot_") and k.endswith(".delta")})
            if snaps:
                k = min(snaps, key=lambda k: abs(m[f"snapshot_{k}.delta"] - at))
                r.update(delta=m[f"snapshot_{k}.delta"], theta=m[f"snapshot_{k}.theta"],
                         theta_extent=m[f"snapshot_{k}.theta_extent"])
        runs.append(r)
    return runs


def main():
    if len(sys.argv) < 3:
        sys.exit(__doc__)
    study = sys.argv[3] if len(sys.argv) > 3 else "paper_theta_psi"
    at = float(sys.argv[4]) if len(sys.argv) > 4 else None
    if not sys.argv[2].endswith(".png"):
        sys.exit(f"{sys.argv[2]}: expected the figure's file name, ending in .png")
    runs = read(sys.argv[1], study, at)
    if not runs:
        sys.exit(f"{sys.argv[1]}: no run of study {study} is done")
    runs.sort(key=lambda r: (r["phi0"] != r["psi0"], r["phi0"], r["psi0"]))
    print(f"{'phi0':>6} {'psi0':>6} {'delta_m':>8} {'theta':>7} {'d_top20':>7} {'extent':>7} {'d_ext':>6} {'wall_s':>7}  run")
    for r in runs:
        print(f"{r['phi0']:6.1f} {r['psi0']:6.1f} {r['delta']:8.4f} {r['theta']:7.1f} {r['theta'] - r['psi0']:+7.1f} "
              f"{r['theta_extent']:7.1f} {r['theta_extent'] - r['psi0']:+6.1f} {r['wall_seconds']:7.1f}  {r['id']}")
    fig, axes = plt.subplots(1, 2, figsize=(10, 4.5), sharey=True)
    groups = [("associative, φ = ψ", [r for r in runs if r["phi0"] == r["psi0"]]),
              ("non-associative, fixed φ", [r for r in runs if r["phi0"] != r["psi0"]])]
    for ax, (title, rs) in zip(axes, groups):
        ax.plot([0, 50], [0, 50], color="tab:blue", lw=1.5, label="θ = ψ")
        if rs:
            ax.plot([r["psi0"] for r in rs], [r["theta"] for r in rs], "o", color="tab:red",
                    label="top-20 fit")
            ax.plot([r["psi0"] for r in rs], [r["theta_extent"] for r in rs], "s", mfc="none",
                    color="k", label="25 % extent fit")
            phis = sorted({r["phi0"] for r in rs})
            if title.startswith("non") and len(phis) == 1:
                title += f" = {phis[0]:g}°"
        ax.set_title(title)
        ax.set_xlabel("dilatancy angle ψ (degrees)")
        ax.set_xlim(-2, 50)
        ax.set_ylim(-20, 60)
        ax.grid(alpha=0.3)
        ax.legend(loc="upper left")
    axes[0].set_ylabel("shear-band angle θ (degrees)")
    fig.tight_layout()
    fig.savefig(sys.argv[2], dpi=150)
    print(sys.argv[2])


if __name__ == "__main__":
    main()
