#!/usr/bin/python3
"""The stability maps of workflows/stability_numerics.toml, workflows/stability_symplectic.toml,
workflows/stability_material.toml, workflows/stability_material_separating.toml and
workflows/stability_material_symplectic.toml, drawn from the run catalogue and the runs' results
files alone (nothing is rerun):

    build/caldera run workflows/stability_numerics.toml --jobs 2
    build/caldera run workflows/stability_symplectic.toml --jobs 2
    build/caldera run workflows/stability_material.toml --jobs 2
    build/caldera run workflows/stability_material_separating.toml --jobs 2
    build/caldera run workflows/stability_material_symplectic.toml --jobs 2
    /usr/bin/python3 analysis/stability_map.py caldera.db docs/figures analysis/results

Each run is a cell. A run that is done is stable; for the numerical knobs its load curve F/F0
is compared with the reference run's (the defaults: cfl 0.1, alpha 0.4, correction on), as the
RMS difference over delta after the ramp (for both steps' maps, against the paper's step at the
defaults), and a stable run more than 5 % of F0 away is marked
as off. A failed run shows the run-time check that stopped it, read from the error the
catalogue holds; a run during which the soil pulled the trapdoor up (F < 0: the dummy-particle
boundary carries tension, which no real interface does) fails the 'trapdoor in tension' check.
For the two material maps with the contact that opens in tension (scene.contact =
"separating"), a second table reads each done run's last snapshot: how many soil particles are in tension (mean
stress above zero), how many of them lie within 3 dx of the soil's top, how many sit on the
Drucker-Prager cone's apex (no deviator, I1 = k_c / alpha_phi), and the largest mean stress
over the apex's. Writes stability_numerics.png, stability_symplectic.png, stability_material.png,
stability_material_separating.png and stability_material_symplectic.png into the figure folder and the same maps as Markdown
tables (.md) into the table folder, and prints the tables.
"""
import bisect
import os
import re
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from matplotlib.patches import Patch  # noqa: E402

from catalogue import (check_output_folder, exit_on_help, fail, load_runs, open_results, save_figure,  # noqa: E402
                       snapshot_keys, study_ids, write_text)
from fields import results_file  # noqa: E402

OFF_LIMIT = 0.05  # RMS of (F - F_ref)/F0 above which a stable run is called off

OUTCOMES = [  # (name, colour)
    ("stable", "#4daf4a"),
    ("stable, off the reference", "#ffd92f"),
    ("failed: speed", "#e41a1c"),
    ("failed: density", "#984ea3"),
    ("failed: non-finite state", "#000000"),
    ("failed: left the box", "#ff7f00"),
    ("failed: trapdoor in tension", "#a6cee3"),
    ("failed: energy", "#f781bf"),
    ("failed: geostatic stage", "#377eb8"),
    ("failed: other", "#999999"),
    ("not run", "#ffffff"),
]
COLOUR = dict(OUTCOMES)


def failure(error):
    m = re.search(r"failed the '([^']+)' check", error)
    if m:
        name = f"failed: {m.group(1)}"
        return name if name in COLOUR else "failed: other"
    if "geostatic stage" in error:
        return "failed: geostatic stage"
    return "failed: other"


def curve_error(run, ref):
    """RMS over the reference's samples after the ramp of (F - F_ref)/F0, the run's curve
    interpolated linearly in delta; None where the curves do not overlap."""
    ramp = ref["params"].get("stages.lowering.ramp", 0.0) or 0.0
    f0 = ref["metrics"].get("F0")
    xs = [d for d, _ in run["curve"]]
    if not xs or not f0:
        return None
    total, count = 0.0, 0
    for delta, fy_ref in ref["curve"]:
        if delta < ramp or delta < xs[0] or delta > xs[-1]:
            continue
        k = min(max(bisect.bisect_left(xs, delta), 1), len(xs) - 1)
        (d0, f0_), (d1, f1) = run["curve"][k - 1], run["curve"][k]
        fy = f0_ + (f1 - f0_) * ((delta - d0) / (d1 - d0) if d1 > d0 else 0.0)
        total += ((fy - fy_ref) / f0) ** 2
        count += 1
    return (total / count) ** 0.5 if count else None


def classify(run, ref):
    if run["status"] == "failed":
        return failure(run["error"]), None
    if run["status"] != "done":
        return "not run", None
    if any(fy < 0.0 for _, fy in run["curve"]):
        # Done by a build without the 'trapdoor in tension' check: the same verdict.
        return "failed: trapdoor in tension", None
    err = curve_error(run, ref) if ref is not None else None
    if err is not None and err > OFF_LIMIT:
        return "stable, off the reference", err
    return "stable", err


def grid(runs, panel_key, x_key, y_key):
    """{panel: {(x, y): run}} and the sorted axis values."""
    panels, xs, ys = {}, set(), set()
    for run in runs.values():
        p = run["params"]
        panels.setdefault(p[panel_key], {})[(p[x_key], p[y_key])] = run
        xs.add(p[x_key])
        ys.add(p[y_key])
    return panels, sorted(xs), sorted(ys)


def draw(path, title, panels, xs, ys, labels, cell_text):
    keys = sorted(panels)
    fig, axes = plt.subplots(1, len(keys), figsize=(4.2 * len(keys) + 1.5, 3.8), squeeze=False)
    seen = set()
    for ax, key in zip(axes[0], keys):
        cells = panels[key]
        for ix, x in enumerate(xs):
            for iy, y in enumerate(ys):
                run = cells.get((x, y))
                outcome, text = cell_text(run) if run else ("not run", "")
                seen.add(outcome)
                ax.add_patch(plt.Rectangle((ix - 0.5, iy - 0.5), 1, 1, facecolor=COLOUR[outcome], edgecolor="k",
                                           linewidth=0.5))
                if text:
                    dark = outcome in ("failed: non-finite state", "failed: density", "failed: geostatic stage")
                    ax.text(ix, iy, text, ha="center", va="center", fontsize=7, color="w" if dark else "k")
        ax.set_xlim(-0.5, len(xs) - 0.5)
        ax.set_ylim(-0.5, len(ys) - 0.5)
        ax.set_xticks(range(len(xs)), [f"{x:g}" for x in xs])
        ax.set_yticks(range(len(ys)), [f"{y:g}" for y in ys])
        ax.set_xlabel(labels["x"])
        ax.set_ylabel(labels["y"])
        ax.set_title(labels["panel"](key), fontsize=10)
    handles = [Patch(facecolor=c, edgecolor="k", label=n) for n, c in OUTCOMES if n in seen]
    fig.legend(handles=handles, loc="center right", fontsize=8, frameon=False)
    fig.suptitle(title, fontsize=11)
    fig.tight_layout(rect=(0, 0, 0.8, 0.95))
    save_figure(fig, path, dpi=130)
    plt.close(fig)
    print(path)


def table(title, panels, xs, ys, labels, cell_text):
    lines = [f"## {title}", ""]
    for key in sorted(panels):
        lines += [f"### {labels['panel'](key)}", "",
                  f"| {labels['y']} \\ {labels['x']} | " + " | ".join(f"{x:g}" for x in xs) + " |",
                  "|---|" + "---|" * len(xs)]
        for y in ys:
            row = []
            for x in xs:
                run = panels[key].get((x, y))
                outcome, text = cell_text(run) if run else ("not run", "")
                row.append(outcome + (f" ({text})" if text else ""))
            lines.append(f"| {y:g} | " + " | ".join(row) + " |")
        lines.append("")
    return "\n".join(lines)


def render(name, title, panels, xs, ys, labels, cell, fig_dir, table_dir, extra=""):
    """Draws the map as fig_dir/NAME.png and writes it, and `extra` after it, as
    table_dir/NAME.md; prints both."""
    draw(os.path.join(fig_dir, name + ".png"), title, panels, xs, ys, labels, cell)
    text = table(title, panels, xs, ys, labels, cell) + extra
    write_text(os.path.join(table_dir, name + ".md"), text + "\n")
    print(text)


APEX_TOL = 1e-6  # a deviator below this fraction of |I1| counts as the apex


def tension(db, rid, dx):
    """(in tension, of them within 3 dx of the top, at the apex, largest p / p_apex) of the soil
    particles in the run's last snapshot; p is the mean stress, tension positive."""
    import numpy as np

    path = results_file(db, rid)
    with open_results(path) as f:
        g = f["snapshots"][snapshot_keys(f, path)[-1]]
        soil = np.asarray(g["kind"]) == 0
        sxx, syy, szz, sxy, kc, alpha, y = (np.asarray(g[k])[soil] for k in
                                           ("sxx", "syy", "szz", "sxy", "k_c", "alpha_phi", "y"))
    i1 = sxx + syy + szz
    p = i1 / 3.0
    q = np.sqrt(0.5 * ((sxx - p) ** 2 + (syy - p) ** 2 + (szz - p) ** 2) + sxy ** 2)  # sqrt(J2)
    pulled = p > 0.0
    apex = pulled & (q < APEX_TOL * np.abs(i1))
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = np.where((alpha > 0.0) & (kc > 0.0), p * 3.0 * alpha / kc, np.nan)
    largest = float(np.nanmax(ratio[pulled])) if pulled.any() and np.isfinite(ratio[pulled]).any() else 0.0
    return int(pulled.sum()), int((pulled & (y > y.max() - 3.0 * dx)).sum()), int(apex.sum()), largest


def tension_table(db, runs):
    lines = ["", "### Where the soil is in tension (last snapshot)", "",
             "| E (Pa) | c (Pa) | psi0 | soil particles | in tension | of them within 3 dx of the top "
             "| at the apex | largest p / p_apex |",
             "|---|---|---|---|---|---|---|---|"]
    keyed = sorted(runs.items(), key=lambda kv: (kv[1]["params"]["material.E"], kv[1]["params"]["material.c"],
                                                 kv[1]["params"]["material.psi0"]))
    for rid, run in keyed:
        if run["status"] != "done":
            continue
        par = run["params"]
        pulled, top, apex, largest = tension(db, rid, par["scene.dx"])
        lines.append(f"| {par['material.E']:g} | {par['material.c']:g} | {par['material.psi0']:g} "
                     f"| {run['metrics'].get('particles', float('nan')):.0f} | {pulled} | {top} | {apex} "
                     f"| {largest:.3f} |")
    return "\n".join(lines)


def main():
    exit_on_help(__doc__)
    if len(sys.argv) != 4:
        sys.exit(__doc__)
    db, fig_dir, table_dir = sys.argv[1:]
    check_output_folder(fig_dir, "figure folder")
    check_output_folder(table_dir, "table folder")
    names = ("stability_numerics", "stability_symplectic", "stability_material", "stability_material_separating",
             "stability_material_symplectic")
    studies = {s: load_runs(db, study_ids(db, s)) for s in names}
    if not any(studies.values()):
        fail(f"{db}: holds no run of {', '.join(names[:-1])} or {names[-1]}")
    os.makedirs(fig_dir, exist_ok=True)
    os.makedirs(table_dir, exist_ok=True)

    # Both steps' maps measure against the paper's step at the defaults (cfl 0.1, alpha 0.4,
    # correction on), so that the symplectic map's cells also say what changing the step costs.
    ref = None
    for study, step in (("stability_numerics", "the paper's step"), ("stability_symplectic", "the symplectic step")):
        runs = studies[study]
        if not runs:
            continue
        if ref is None:
            ref = next((r for r in runs.values() if r["status"] == "done" and r["params"].get("numerics.cfl") == 0.1
                        and r["params"].get("numerics.alpha_visc") == 0.4
                        and r["params"].get("numerics.kernel_correction") == 1), None)

        def cell(run):
            outcome, err = classify(run, ref)
            return outcome, (f"{100 * err:.1f}%" if err is not None else "")

        panels, xs, ys = grid(runs, "numerics.kernel_correction", "numerics.cfl", "numerics.alpha_visc")
        labels = {"x": "time step coefficient a (cfl)", "y": "artificial viscosity alpha",
                  "panel": lambda k: "kernel correction " + ("on" if k else "off")}
        title = (f"Stability, {step}: coarse critical-state box, trapdoor lowered 1 cm "
                 "(cell: RMS of (F - F_ref)/F0)")
        render(study, title, panels, xs, ys, labels, cell, fig_dir, table_dir)

    def material_cell(run):
        outcome, _ = classify(run, None)
        m = run["metrics"]
        return outcome, (f"{m['Fy_final_ratio']:.2f}" if outcome.startswith("stable") and "Fy_final_ratio" in m
                         else "")

    labels = {"x": "cohesion c (Pa)", "y": "dilatancy psi0 (degrees; phi0 = 49)",
              "panel": lambda k: f"E = {k:g} Pa"}
    for study, contact, step in (("stability_material", "bonded", "paper's"),
                                 ("stability_material_separating", "separating", "paper's"),
                                 ("stability_material_symplectic", "separating", "symplectic")):
        runs = studies[study]
        if not runs:
            continue
        panels, xs, ys = grid(runs, "material.E", "material.c", "material.psi0")
        title = (f"Stability: coarse critical-state box, trapdoor lowered 1 cm, {contact} contact, {step} step "
                 "(cell: Fy_final/F0)")
        extra = tension_table(db, runs) if contact == "separating" else ""
        render(study, title, panels, xs, ys, labels, material_cell, fig_dir, table_dir, extra)


if __name__ == "__main__":
    main()
