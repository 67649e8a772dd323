#!/usr/bin/python3
"""Other readings of the paper's theta measures (Mullet, Segall & Favero Neto 2023, Fig. 5),
applied to a theta-psi study's snapshots: which strain ranks the particles, how it is summed,
how the line is fitted and where the particles are taken. Nothing is rerun; each run's final
snapshot (and, for the two-leg sum, the one before it) is read from its results file.

    /usr/bin/python3 analysis/theta_readings.py CATALOG STUDY... [--runs RUNS.txt]

The readings, each giving a top-20 and a 25 % extent angle per run:
- eps_s: the runs' own (the equivalent deviatoric strain of the accumulated total strain,
  least-squares fits x = a + b y, current positions). The script checks that it gives the
  catalogued theta and theta_extent, and stops if not: the other readings change one thing each
  from this one;
- plastic: eps_s of the accumulated plastic strain (ep_xx, ep_yy, ep_zz, ep_xy) instead;
- plastic_xy: |ep_xy|;
- two_legs: the strain summed along its path in two legs rather than the norm of the sum,
  eps_s(strain at the snapshot before) + eps_s(strain gained since);
- principal: the principal-axis line of the same particles (least distances perpendicular to
  the line, not along x);
- start: the same particles fitted where they started (their lattice positions, from their ids).

Prints a markdown table per study: the runs of psi0 = 5-35 degrees within 3 degrees of
theta = psi under each reading, associative and at fixed phi apart. --runs writes every run's
angles. CALDERA names the binary (default build/caldera). Needs Debian's python3-h5py and
python3-numpy (hence /usr/bin/python3).
"""
import argparse
import math
import os
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from catalogue import check_output, done_runs, fail, open_results, require_metrics, snapshot_keys, write_text  # noqa: E402
from fields import results_file  # noqa: E402

TARGET = 3.0  # degrees
COUNT, FRACTION = 20, 0.25
READINGS = ("eps_s", "plastic", "plastic_xy", "two_legs", "principal", "start")


def equivalent(xx, yy, zz, xy):
    """sqrt(2/3 e:e) of the deviator e of each particle's strain (stage::shear_strain)."""
    mean = (xx + yy + zz) / 3.0
    return np.sqrt(2.0 / 3.0 * ((xx - mean) ** 2 + (yy - mean) ** 2 + (zz - mean) ** 2 + 2.0 * xy ** 2))


def angle(x, y, left, principal=False):
    """The band's angle from the vertical (degrees), positive leaning over the trapdoor, of the
    line through (x, y): least squares in x (stage::measure_shear_bands) or the principal axis."""
    dx, dy = x - x.mean(), y - y.mean()
    syy, sxy, sxx = (dy * dy).sum(), (dx * dy).sum(), (dx * dx).sum()
    if principal:
        # The major axis of the scatter: the eigenvector of the larger eigenvalue, as dx/dy.
        theta = 0.5 * math.atan2(2.0 * sxy, syy - sxx)  # from the y axis
        b = math.tan(theta)
    else:
        if syy <= 1e-24 * max(1.0, y.mean() ** 2):
            return 90.0
        b = sxy / syy
    lean = b if left else -b
    return math.copysign(math.degrees(math.atan(abs(b))), lean)


def fits(x, y, strain, ids, centre, fit_x=None, fit_y=None, principal=False):
    """(top-20 angle, extent angle), each the mean of the two sides; the sides, the base and the
    ranking (strain, then id) as the runs take them. The lines go through (fit_x, fit_y) when
    given, the current positions otherwise."""
    fx, fy = (x, y) if fit_x is None else (fit_x, fit_y)
    out = []
    for left in (True, False):
        side = np.nonzero(((x < centre) == left) & (y >= 0.0))[0]
        order = side[np.lexsort((ids[side], -strain[side]))]
        top = order[:COUNT]
        extent = order[strain[order] > FRACTION * strain[order[0]]]
        out.append((angle(fx[top], fy[top], left, principal), angle(fx[extent], fy[extent], left, principal)))
    return (out[0][0] + out[1][0]) / 2.0, (out[0][1] + out[1][1]) / 2.0


def soil(group):
    """The soil particles of a snapshot group, in id order: {field: array}."""
    kind = group["kind"][:]
    keep = kind == 0
    order = np.argsort(group["id"][:][keep], kind="stable")
    fields = ("id", "x", "y", "exx", "eyy", "exy", "ep_xx", "ep_yy", "ep_zz", "ep_xy")
    return {k: group[k][:][keep][order] for k in fields}


def readings(path, params):
    """{reading: (top-20, extent)} of the final snapshot of a full box's results file."""
    L, dx = float(params["scene.L"]), float(params["scene.dx"])
    centre = 0.5 * L
    with open_results(path) as f:
        keys = snapshot_keys(f, path)
        s = soil(f["snapshots"][keys[-1]])
        before = soil(f["snapshots"][keys[-2]]) if len(keys) > 1 else None
    x, y, ids = s["x"], s["y"], s["id"]
    zero = np.zeros_like(x)
    es = equivalent(s["exx"], s["eyy"], zero, s["exy"])
    out = {"eps_s": fits(x, y, es, ids, centre),
           "plastic": fits(x, y, equivalent(s["ep_xx"], s["ep_yy"], s["ep_zz"], s["ep_xy"]), ids, centre),
           "plastic_xy": fits(x, y, np.abs(s["ep_xy"]), ids, centre),
           "principal": fits(x, y, es, ids, centre, principal=True)}
    if before is not None and np.array_equal(before["id"], ids):
        legs = equivalent(before["exx"], before["eyy"], zero, before["exy"]) + equivalent(
            s["exx"] - before["exx"], s["eyy"] - before["eyy"], zero, s["exy"] - before["exy"])
        out["two_legs"] = fits(x, y, legs, ids, centre)
    else:
        out["two_legs"] = (math.nan, math.nan)
    # The soil was laid row by row on a lattice of `columns` columns, cell centres half a spacing
    # in (ids j * columns + i; stage::mirror_asymmetry reads them so too).
    columns = int(round(L / dx))
    out["start"] = fits(x, y, es, ids, centre, (ids % columns + 0.5) * dx, (ids // columns + 0.5) * dx)
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("catalog")
    ap.add_argument("studies", nargs="+")
    ap.add_argument("--runs", metavar="RUNS.txt", help="also write every run's angles under every reading")
    args = ap.parse_args()
    if args.runs:
        check_output(args.runs, "runs file")
    lines = []
    for study in args.studies:
        runs = done_runs(args.catalog, study)
        if not runs:
            fail(f"{args.catalog}: no done run of study {study}")
        require_metrics(args.catalog, runs, ("theta", "theta_extent"))
        rows = []
        for rid, run in runs.items():
            p, m = run["params"], run["metrics"]
            if p["scene.symmetry"] == "half":
                fail(f"{study}: run {rid} is a half box; the readings fit both sides of full boxes only")
            got = readings(results_file(args.catalog, rid), p)
            own = got["eps_s"]
            if abs(own[0] - m["theta"]) > 1e-6 or abs(own[1] - m["theta_extent"]) > 1e-6:
                fail(f"{study}: run {rid}: this script's fits ({own[0]:.6f}, {own[1]:.6f}) are not the "
                         f"run's theta and theta_extent ({m['theta']:.6f}, {m['theta_extent']:.6f})")
            phi, psi = float(p["material.phi0"]), float(p["material.psi0"])
            rows.append((phi != psi, psi, phi, rid, got))
        rows.sort(key=lambda r: r[:3])
        target = [r for r in rows if 5.0 <= r[1] <= 35.0]
        n_assoc = sum(1 for r in target if not r[0])
        print(f"### {study}\n")
        print(f"Within {TARGET:g}° of θ = ψ, ψ0 = 5–35°, at each run's end (associative of {n_assoc}, "
              f"φ fixed of {len(target) - n_assoc}, all of {len(target)}):\n")
        print("| reading | top-20: associative | fixed φ | all | extent: associative | fixed φ | all |")
        print("|---|---|---|---|---|---|---|")
        for name in READINGS:
            cells = []
            for k in (0, 1):
                hits = [r for r in target if abs(r[4][name][k] - r[1]) <= TARGET]
                assoc = sum(1 for r in hits if not r[0])
                cells += [assoc, len(hits) - assoc, len(hits)]
            print(f"| {name} | " + " | ".join(str(c) for c in cells) + " |")
        print()
        lines.append(f"# {study}")
        lines.append(f"{'phi0':>5} {'psi0':>5} " + " ".join(f"{n + '_' + k:>15}" for n in READINGS
                                                           for k in ("top20", "extent")) + "  run")
        for _, psi, phi, rid, got in rows:
            angles = " ".join(f"{got[n][k]:15.2f}" for n in READINGS for k in (0, 1))
            lines.append(f"{phi:5.1f} {psi:5.1f} {angles}  {rid}")
    if args.runs:
        write_text(args.runs, "\n".join(lines) + "\n")


if __name__ == "__main__":
    main()
