#!/usr/bin/python3
"""How much of theta is where the particles started: each material of an off-lattice study
(workflows/theta_psi_jitter.toml: the same runs from several jittered starts, scene.jitter_seed)
beside the same material started on the lattice (paper_theta_psi), from the run catalogue.

    /usr/bin/python3 analysis/theta_jitter.py CATALOG [--jitter STUDY] [--lattice STUDY] [--figure OUT.png]

STUDY is a study file's path or a name in workflows/ (its runs are those `caldera run --dry-run`
lists; CALDERA names the binary, default build/caldera); the defaults are theta_psi_jitter and
paper_theta_psi. Only done runs count, and only the lattice runs whose material the off-lattice
study has. Prints markdown: for each measure (the top-20 fit, the 25 % extent fit, the
kinematic band) a table of each material's angle on the lattice, from each seed, the seeds'
mean and their spread (largest less smallest), then how many materials come within 3 degrees
of psi0: on the lattice, from each seed, with the seeds' mean, from every seed and from any,
and the spreads' median, largest, and how many are wider than 3 degrees.
With --figure, a PNG: theta against psi, each material's seeds as a bar from the smallest to the
largest angle with its mean, the lattice run beside it. Needs Debian's python3-matplotlib (hence
/usr/bin/python3) only for --figure. Refuses an off-lattice study with more than one
scene.jitter, and a lattice run that differs from its material's off-lattice runs in more than
where it started; says which materials lack a seed or a lattice run.
"""
import argparse
import math
import os
import statistics
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from catalogue import check_output, differences_beyond_start, done_runs, fail, save_figure  # noqa: E402

MEASURES = [("theta", "top-20 fit"), ("theta_extent", "25 % extent fit"),
            ("theta_velocity", "kinematic band")]
TARGET = 3.0  # degrees: the theta-psi target's tolerance


def material(run):
    p = run["params"]
    return float(p["material.phi0"]), float(p["material.psi0"])


def collect(db, jitter_study, lattice_study):
    """({material: {seed: metrics}}, {material: metrics}, scene.jitter, seeds, scene.dx), the
    lattice runs for the off-lattice study's materials only; materials sorted associative first,
    then by phi0 and psi0. Exits where the off-lattice study has more than one scene.jitter or two
    runs of one material and seed, or where a lattice run differs from its material's off-lattice
    runs in more than the start."""
    seeds, jitter, params = {}, set(), {}
    for rid, run in done_runs(db, jitter_study).items():
        p = run["params"]
        jitter.add(float(p["scene.jitter"]))
        seed = int(p["scene.jitter_seed"])
        per = seeds.setdefault(material(run), {})
        if seed in per:
            fail(f"{db}: {jitter_study} has two done runs of phi0, psi0 = {material(run)} "
                     f"with seed {seed}")
        per[seed] = run["metrics"]
        params[material(run)] = p
    if not seeds:
        fail(f"{db}: no run of study {jitter_study} is done")
    if len(jitter) != 1:
        fail(f"{db}: {jitter_study} starts its runs at more than one scene.jitter "
                 f"({', '.join(f'{a:g}' for a in sorted(jitter))}); give one study a size")
    lattice = {}
    for rid, run in done_runs(db, lattice_study).items():
        m = material(run)
        if m not in seeds:
            continue
        a, b = run["params"], params[m]
        differ = differences_beyond_start(a, b)
        if differ:
            fail(f"{db}: the {lattice_study} run {rid} differs from {jitter_study}'s runs of "
                     f"phi0, psi0 = {m} in {', '.join(differ)}, not only in where it started")
        lattice[m] = run["metrics"]
    order = sorted(seeds, key=lambda m: (m[0] != m[1], m[0], m[1]))
    all_seeds = sorted({s for per in seeds.values() for s in per})
    dx = float(next(iter(params.values()))["scene.dx"])
    return {m: seeds[m] for m in order}, lattice, jitter.pop(), all_seeds, dx


def within(value, psi):
    return not math.isnan(value) and abs(value - psi) <= TARGET


def cell(value):
    return "–" if value is None or math.isnan(value) else f"{value:.1f}"


def report(seeds, lattice, all_seeds):
    lines = []
    missing = [f"{phi:g}, {psi:g} (seed {', '.join(str(k) for k in all_seeds if k not in per)})"
               for (phi, psi), per in seeds.items() if len(per) < len(all_seeds)]
    no_lattice = [f"{phi:g}, {psi:g}" for (phi, psi) in seeds if (phi, psi) not in lattice]
    if missing:
        lines += [f"Not done, so counted as misses, and left out of the means and spreads: φ0, ψ0 = "
                  f"{'; '.join(missing)}.", ""]
    if no_lattice:
        lines += [f"No done lattice run for φ0, ψ0 = {'; '.join(no_lattice)}.", ""]
    for metric, label in MEASURES:
        lines += [f"**{label}** (`{metric}`, degrees)", ""]
        head = ["φ0", "ψ0", "lattice"] + [f"seed {s}" for s in all_seeds] + ["mean", "spread"]
        lines += ["| " + " | ".join(head) + " |", "|" + "---:|" * len(head)]
        spreads = []
        counts = {"lattice": 0, "mean": 0, "every seed": 0, "any seed": 0, **{s: 0 for s in all_seeds}}
        for (phi, psi), per in seeds.items():
            values = [per[s].get(metric, math.nan) if s in per else math.nan for s in all_seeds]
            finite = [v for v in values if not math.isnan(v)]
            mean = statistics.fmean(finite) if finite else math.nan
            spread = max(finite) - min(finite) if len(finite) > 1 else math.nan
            if not math.isnan(spread):
                spreads.append(spread)
            base = lattice.get((phi, psi), {}).get(metric, math.nan)
            counts["lattice"] += within(base, psi)
            counts["mean"] += within(mean, psi)
            counts["every seed"] += len(finite) == len(all_seeds) and all(within(v, psi) for v in finite)
            counts["any seed"] += any(within(v, psi) for v in finite)
            for s, v in zip(all_seeds, values):
                counts[s] += within(v, psi)
            lines.append("| " + " | ".join([f"{phi:g}", f"{psi:g}", cell(base)] + [cell(v) for v in values]
                                           + [cell(mean), cell(spread)]) + " |")
        lines.append("")
        seed_counts = ", ".join(str(counts[s]) for s in all_seeds)
        wide = sum(x > TARGET for x in spreads)
        spread_text = (f" Median spread {statistics.median(spreads):.1f}°, largest {max(spreads):.1f}°; "
                       f"wider than {TARGET:g}° for {wide}." if spreads else "")
        lines += [f"Within {TARGET:g}° of ψ0, of {len(seeds)}: on the lattice {counts['lattice']}; "
                  f"seeds {seed_counts}; the seeds' mean {counts['mean']}; "
                  f"every seed {counts['every seed']}; "
                  f"any seed {counts['any seed']}.{spread_text}", ""]
    return "\n".join(lines)


def figure(seeds, lattice, jitter, all_seeds, dx, out):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(11, 5.4), sharey=True)
    series = [("associative, φ = ψ", lambda m: m[0] == m[1]), ("φ = 49°", lambda m: m[0] != m[1])]
    styles = [("theta", "o", "tab:red", -0.6), ("theta_extent", "s", "tab:blue", 0.0),
              ("theta_velocity", "^", "tab:green", 0.6)]
    for ax, (title, keep) in zip(axes, series):
        mats = [m for m in seeds if keep(m)]
        psis = [m[1] for m in mats]
        if psis:
            ax.plot([0, max(psis) + 5], [0, max(psis) + 5], color="0.3", lw=1, label="θ = ψ")
            ax.fill_between([0, max(psis) + 5], [-TARGET, max(psis) + 5 - TARGET],
                            [TARGET, max(psis) + 5 + TARGET], color="0.85", label=f"±{TARGET:g}°")
        for metric, marker, colour, shift in styles:
            label = dict(MEASURES)[metric]
            for k, m in enumerate(mats):
                finite = [v.get(metric, math.nan) for v in seeds[m].values()]
                finite = [v for v in finite if not math.isnan(v)]
                x = m[1] + shift
                if finite:
                    ax.vlines(x, min(finite), max(finite), color=colour, lw=2)
                    ax.plot(x, statistics.fmean(finite), marker, color=colour, ms=6,
                            label=f"{label}: seeds' range and mean" if k == 0 else None)
                base = lattice.get(m, {}).get(metric, math.nan)
                if not math.isnan(base):
                    ax.plot(x + 0.3, base, marker, mfc="none", color=colour, ms=6,
                            label=f"{label}: on the lattice" if k == 0 else None)
        ax.set_title(title)
        ax.set_xlabel("ψ0 (°)")
        ax.grid(alpha=0.3)
    axes[0].set_ylabel("θ (°)")
    handles, labels = axes[1].get_legend_handles_labels()
    fig.legend(handles, labels, loc="lower center", ncol=4, fontsize=8)
    fig.suptitle(f"θ from {len(all_seeds)} starts up to {jitter:g} dx off the lattice against the lattice "
                 f"start (dx = {dx * 1000:g} mm)")
    fig.tight_layout(rect=(0, 0.11, 1, 1))
    save_figure(fig, out, dpi=120)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("catalog")
    ap.add_argument("--jitter", default="theta_psi_jitter")
    ap.add_argument("--lattice", default="paper_theta_psi")
    ap.add_argument("--figure")
    a = ap.parse_args()
    if a.figure:
        check_output(a.figure, "figure")
    seeds, lattice, jitter, all_seeds, dx = collect(a.catalog, a.jitter, a.lattice)
    print(report(seeds, lattice, all_seeds))
    if a.figure:
        figure(seeds, lattice, jitter, all_seeds, dx, a.figure)


if __name__ == "__main__":
    main()
