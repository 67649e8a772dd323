"""The shear-band angle against Monaghan's artificial viscosity alpha, from the run catalogue.

    /usr/bin/python3 analysis/theta_viscosity.py CATALOG OUT.png STUDY [STUDY ...]

Reads the done runs of each study (workflows/theta_psi_viscosity.toml at dx = 4 mm and
workflows/theta_psi_viscosity_dx2.toml at 2 mm), groups them by material (phi0, psi0), sand
(E) and resolution (dx), and draws, for each material, theta from the top-20 fit, the 25 %
extent fit and the kinematic band against alpha beside theta = psi (README, "theta against
psi", "The artificial viscosity"). Prints one line per run, a failed run with its reason. Needs
Debian's python3-matplotlib (run it with /usr/bin/python3).
"""
import argparse
import math

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from catalogue import check_output, fail, load_runs, save_figure, study_ids  # noqa: E402

MEASURES = (("theta", "top-20 fit", "o", "-"), ("theta_extent", "25 % extent fit", "s", ":"),
            ("theta_velocity", "kinematic band", "^", "-."))


def read(db, studies):
    """One dict per run of the studies (done or failed), each run once."""
    runs, seen = [], set()
    for study in studies:
        ids = [i for i in study_ids(db, study) if i not in seen]
        seen.update(ids)
        for rid, r in load_runs(db, ids).items():
            if r["status"] not in ("done", "failed"):
                continue
            p = r["params"]
            runs.append({"id": rid, "status": r["status"], "error": r["error"],
                         "phi0": float(p["material.phi0"]), "psi0": float(p["material.psi0"]),
                         "E": float(p["material.E"]), "dx": float(p["scene.dx"]),
                         "alpha": float(p["numerics.alpha_visc"]),
                         **{m: r["metrics"].get(m, math.nan) for m, *_ in MEASURES}})
    return runs


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("catalog")
    ap.add_argument("out")
    ap.add_argument("studies", nargs="+")
    args = ap.parse_args()
    check_output(args.out, "figure")
    if not args.out.endswith(".png"):
        fail(f"{args.out}: expected the figure's file name, ending in .png")
    runs = read(args.catalog, args.studies)
    if not any(r["status"] == "done" for r in runs):
        fail(f"{args.catalog}: no run of {', '.join(args.studies)} is done")
    runs.sort(key=lambda r: (r["phi0"] != r["psi0"], r["phi0"], r["psi0"], -r["dx"], r["E"], r["alpha"]))
    print(f"{'phi0':>5} {'psi0':>5} {'dx_mm':>5} {'E_MPa':>5} {'alpha':>5} {'theta':>6} {'d_top20':>7} "
          f"{'extent':>6} {'d_ext':>6} {'velocity':>8} {'d_vel':>6}  run")
    for r in runs:
        head = f"{r['phi0']:5.0f} {r['psi0']:5.0f} {r['dx'] * 1e3:5.0f} {r['E'] / 1e6:5.0f} {r['alpha']:5.2f}"
        if r["status"] == "failed":
            print(f"{head}  failed: {r['error']}  {r['id']}")
            continue
        psi = r["psi0"]
        print(f"{head} {r['theta']:6.1f} {r['theta'] - psi:+7.1f} {r['theta_extent']:6.1f} "
              f"{r['theta_extent'] - psi:+6.1f} {r['theta_velocity']:8.1f} {r['theta_velocity'] - psi:+6.1f}  "
              f"{r['id']}")
    materials = sorted({(r["phi0"], r["psi0"]) for r in runs}, key=lambda m: (m[0] != m[1], m))
    series = sorted({(r["dx"], r["E"]) for r in runs}, key=lambda s: (-s[0], s[1]))
    colours = dict(zip(series, ("tab:red", "tab:purple", "tab:green", "tab:orange", "tab:brown")))
    fig, axes = plt.subplots(len(MEASURES), len(materials), figsize=(4.2 * len(materials), 3.0 * len(MEASURES) + 0.8),
                             squeeze=False, sharex=True)
    for row, (name, label, marker, style) in enumerate(MEASURES):
        for ax, (phi, psi) in zip(axes[row], materials):
            ax.axhline(psi, color="tab:blue", lw=1.5, label="θ = ψ")
            ax.axhspan(psi - 3, psi + 3, color="tab:blue", alpha=0.08, lw=0)
            for s in series:
                rs = [r for r in runs if (r["phi0"], r["psi0"]) == (phi, psi) and (r["dx"], r["E"]) == s]
                done = [r for r in rs if r["status"] == "done"]
                ax.plot([r["alpha"] for r in done], [r[name] for r in done], marker=marker, ls=style,
                        color=colours[s], ms=5, lw=1, label=f"dx = {s[0] * 1e3:g} mm, E = {s[1] / 1e6:g} MPa")
                failed = [r["alpha"] for r in rs if r["status"] == "failed"]
                ax.plot(failed, [psi] * len(failed), "x", color=colours[s], ms=9, mew=2)
            ax.set_xscale("log")
            ax.set_xticks([0.1, 0.2, 0.4, 1.0], ["0.1", "0.2", "0.4", "1"])
            ax.minorticks_off()
            ax.grid(alpha=0.3)
            ax.set_title(f"{label}: φ = {phi:g}°, ψ = {psi:g}°", fontsize=9)
            if row == len(MEASURES) - 1:
                ax.set_xlabel("artificial viscosity α")
        axes[row][0].set_ylabel(f"θ, {label} (degrees)")
    handles, labels = axes[0][0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="lower center", ncol=len(series) + 1, fontsize=8, frameon=False)
    fig.suptitle("θ at δ = 1 cm against the artificial viscosity (shaded: within 3° of ψ; ×: a failed run)",
                 fontsize=10)
    fig.tight_layout(rect=(0, 0.04, 1, 1))
    save_figure(fig, args.out, dpi=110)
    plt.close(fig)


if __name__ == "__main__":
    main()
