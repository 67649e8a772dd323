#!/usr/bin/python3
"""theta against psi from a set of results files (Mullet, Segall & Favero Neto 2023, Fig. 5):
the top-20 fit (dots) and the 25 % extent fit (open squares), associative runs (phi = psi)
and runs at fixed phi apart, beside the line theta = psi.

    /usr/bin/python3 analysis/theta_psi.py OUT.png RESULTS.h5...

Prints one row per run (phi0, psi0, theta, theta_extent, wall time) and writes OUT.png.
"""
import sys

import h5py
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def read(path):
    with h5py.File(path, "r") as f:
        if f.attrs.get("status") != "done":
            print(f"{path}: skipped, the run is {f.attrs.get('status')}", file=sys.stderr)
            return None
        p = f["parameters"].attrs
        m = {k: float(v[0]) for k, v in f["metrics"].items()}
        return {"path": path, "phi0": float(p["material.phi0"]), "psi0": float(p["material.psi0"]),
                "delta": float(p["stages.lowering.delta_max"]), **m}


def main():
    if len(sys.argv) < 3:
        sys.exit(__doc__)
    runs = [r for r in map(read, sys.argv[2:]) if r is not None]
    runs.sort(key=lambda r: (r["phi0"] != r["psi0"], r["phi0"], r["psi0"]))
    print(f"{'phi0':>6} {'psi0':>6} {'theta':>7} {'extent':>7} {'wall_s':>8}  file")
    for r in runs:
        print(f"{r['phi0']:6.1f} {r['psi0']:6.1f} {r['theta']:7.1f} {r['theta_extent']:7.1f} "
              f"{r['wall_seconds']:8.1f}  {r['path']}")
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
    fig.savefig(sys.argv[1], dpi=150)
    print(sys.argv[1])


if __name__ == "__main__":
    main()
