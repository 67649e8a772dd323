#!/usr/bin/python3
"""How much of the theta-psi count is the measure's: each study's done runs measured again from
their results files (`caldera measure --runs`, one call a study and setting, nothing rerun)
with other extent thresholds and other particle counts for the top fit, and for each setting
the runs of psi0 = 5-35 degrees within 3 degrees of theta = psi. The fits rank particles by
eps_s, as the runs do; two more rows rank them by |eps_xy| instead, the other reading of the
paper's undefined "shear strain" (`caldera measure --strain xy`).

    /usr/bin/python3 analysis/theta_measures.py CATALOG STUDY... [--runs RUNS.txt]

Prints a markdown table per study: one row per setting (the extent fit at shares 0.25, which
is the project's target, 0.35, 0.5 and 0.75 of a side's largest strain; the top fit through
20, which is the paper's, 50 and 100 particles a side; then the extent fit at 0.25 and the top-20
fit by |eps_xy|), with the count among the associative
runs, among those at phi = 49 degrees, and in all. --runs writes every run's angles under every
setting. The angles are those of each run's final snapshot. CALDERA names the binary (default
build/caldera). Needs only the standard library beside the catalogue's runs.
"""
import argparse
import csv
import io
import os
import subprocess
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from catalogue import ROOT, check_output, done_runs, fail, write_text  # noqa: E402

EXTENT = (0.25, 0.35, 0.5, 0.75)
TOP = (20, 50, 100)
TARGET = 3.0  # degrees


def final_angles(caldera, db, ids, options):
    """{id: (theta, theta_extent)} of each run's final snapshot with the settings `options`
    replaces: one `caldera measure --runs` call for all the runs."""
    query = " or ".join(f"id = '{rid}'" for rid in ids)
    done = subprocess.run([caldera, "measure", "--runs", query, "--catalog", db, *options, "--format", "csv"],
                          capture_output=True, text=True)
    if done.returncode != 0:
        fail(f"caldera measure --runs ... --catalog {db}: {done.stderr.strip()}")
    angles = {}
    for r in csv.DictReader(io.StringIO(done.stdout)):
        if not r["theta"] or not r["theta_extent"]:
            fail(f"{db}: run {r['id']} could not be measured again (its results file is gone, or it wrote none)")
        angles[r["id"]] = (float(r["theta"]), float(r["theta_extent"]))
    return angles


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("catalog")
    ap.add_argument("studies", nargs="+")
    ap.add_argument("--runs", metavar="RUNS.txt", help="also write every run's angles under every setting")
    args = ap.parse_args()
    if args.runs:
        check_output(args.runs, "runs file")
    caldera = os.environ.get("CALDERA", os.path.join(ROOT, "build", "caldera"))
    # (kind, value, strain): kind "extent" or "top", value the share or the count.
    settings = ([("extent", f, "equivalent") for f in EXTENT] + [("top", n, "equivalent") for n in TOP] +
                [("extent", EXTENT[0], "xy"), ("top", TOP[0], "xy")])
    lines = []
    for study in args.studies:
        runs = done_runs(args.catalog, study)
        if not runs:
            fail(f"{args.catalog}: no done run of study {study}")
        measured = {}
        for kind, value, strain in settings:
            option = "--extent-fraction" if kind == "extent" else "--theta-count"
            measured[(kind, value, strain)] = final_angles(caldera, args.catalog, list(runs),
                                                           [option, str(value), "--strain", strain])
        rows = []
        for rid, run in runs.items():
            p = run["params"]
            phi, psi = float(p["material.phi0"]), float(p["material.psi0"])
            angles = {k: m[rid][1] if k[0] == "extent" else m[rid][0] for k, m in measured.items()}
            rows.append((phi != psi, psi, phi, rid, angles))
        rows.sort(key=lambda r: r[:3])
        target = [r for r in rows if 5.0 <= r[1] <= 35.0]
        n_assoc = sum(1 for r in target if not r[0])
        n_fixed = len(target) - n_assoc
        print(f"### {study}\n")
        print(f"Within {TARGET:g}° of θ = ψ, ψ0 = 5–35°, at each run's end:\n")
        print(f"| fit | associative (of {n_assoc}) | φ = 49° (of {n_fixed}) | all (of {len(target)}) |")
        print("|---|---|---|---|")
        for kind, value, strain in settings:
            hits = [r for r in target if abs(r[4][(kind, value, strain)] - r[1]) <= TARGET]
            assoc = sum(1 for r in hits if not r[0])
            ranked = "strain" if strain == "equivalent" else "\\|ε_xy\\|"
            name = f"extent, {value:g} of the largest {ranked}" if kind == "extent" else f"top {value}"
            if kind == "top" and strain != "equivalent":
                name += f" by {ranked}"
            print(f"| {name} | {assoc} | {len(hits) - assoc} | {len(hits)} |")
        print()
        lines.append(f"# {study}")
        names = [f"{kind}{value}" + ("" if strain == "equivalent" else "_xy") for kind, value, strain in settings]
        lines.append(f"{'phi0':>5} {'psi0':>5} " + " ".join(f"{n:>13}" for n in names) + "  run")
        for _, psi, phi, rid, angles in rows:
            lines.append(f"{phi:5.1f} {psi:5.1f} " + " ".join(f"{angles[k]:13.2f}" for k in settings) + f"  {rid}")
    if args.runs:
        write_text(args.runs, "\n".join(lines) + "\n")


if __name__ == "__main__":
    main()
