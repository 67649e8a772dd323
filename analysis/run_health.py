#!/usr/bin/python3
"""How each run of a study ended, from the run catalogue: the runs that failed, where, and on
which check, and how far the full boxes that finished are from mirror symmetry. These are the
failure depths and `asymmetry` values the README quotes for the theta-psi studies.

    /usr/bin/python3 analysis/run_health.py CATALOG STUDY...

STUDY is a study file's path or a name in workflows/ (its runs are those `caldera run --dry-run`
lists; CALDERA names the binary, default build/caldera). One row per run, sorted as theta_psi.py
sorts them (associative first, then by phi0 and psi0): phi0, psi0, status, delta (the failure's,
from the run's recorded error, or the displacement a done run reached), the check that failed,
the failing particle's position, asymmetry (a done full box's; "-" otherwise) and
asymmetry_theta, the difference in degrees between its two sides' top-20 fits. Then a count of
each status. Prints nothing it could not read from the catalogue: a run not yet catalogued is
counted as "not run".
"""
import math
import os
import re
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from catalogue import exit_on_help, fail, load_runs, study_ids  # noqa: E402

# What a failed run's recorded error says (src/stage/stage.cpp): "step N, t = T s, delta = D m:
# particle I at (X, Y) failed the 'CHECK' check: ...".
FAILURE = re.compile(r"delta = (?P<delta>[^ ]+) m: particle \d+ at \((?P<x>[^,]+), (?P<y>[^)]+)\) "
                     r"failed the '(?P<check>[^']+)' check")


def cell(value, form):
    """`value` formatted by `form` ("9.5f"), or "-" as wide where there is none."""
    if value is None or (isinstance(value, float) and math.isnan(value)):
        return "-".rjust(int(form.split(".")[0]))
    return format(value, form)


def rows(db, study):
    """(the study's rows, sorted, and the number of its runs the catalogue does not hold)."""
    ids = study_ids(db, study)
    runs = load_runs(db, ids)
    out = []
    for rid, run in runs.items():
        p, m = run["params"], run["metrics"]
        r = {"id": rid, "phi0": float(p["material.phi0"]), "psi0": float(p["material.psi0"]),
             "status": run["status"], "delta": None, "check": "", "x": None, "y": None,
             "asymmetry": None, "asymmetry_theta": None}
        if run["status"] == "done":
            r["delta"] = float(p["stages.lowering.delta_max"])
            if p["scene.symmetry"] == "full":
                r["asymmetry"] = m.get("asymmetry")
                r["asymmetry_theta"] = m.get("asymmetry_theta")
        else:
            f = FAILURE.search(run["error"])
            if f:
                r.update(delta=float(f["delta"]), check=f["check"], x=float(f["x"]), y=float(f["y"]))
            elif run["error"]:
                r["check"] = run["error"].split(":")[0][:40]
        out.append(r)
    out.sort(key=lambda r: (r["phi0"] != r["psi0"], r["phi0"], r["psi0"]))
    return out, len(ids) - len(runs)


def main():
    exit_on_help(__doc__)
    if len(sys.argv) < 3:
        sys.exit(__doc__.split("\n\n")[1].strip())
    db = sys.argv[1]
    for study in sys.argv[2:]:
        rs, missing = rows(db, study)
        if not rs:
            fail(f"{db}: no run of study {study} is catalogued")
        print(f"{os.path.basename(study).removesuffix('.toml')}")
        print(f"{'phi0':>6} {'psi0':>6} {'status':>11} {'delta_m':>9} {'check':>16} {'x_m':>8} {'y_m':>8} "
              f"{'asymmetry':>10} {'asym_theta':>10}  run")
        for r in rs:
            print(f"{r['phi0']:6.1f} {r['psi0']:6.1f} {r['status']:>11} {cell(r['delta'], '9.5f')} "
                  f"{r['check'] or '-':>16} {cell(r['x'], '8.4f')} {cell(r['y'], '8.4f')} "
                  f"{cell(r['asymmetry'], '10.2e')} {cell(r['asymmetry_theta'], '10.3f')}  {r['id']}")
        counts = {}
        for r in rs:
            counts[r["status"]] = counts.get(r["status"], 0) + 1
        if missing:
            counts["not run"] = missing
        print(", ".join(f"{n} {s}" for s, n in sorted(counts.items())))
        print()


if __name__ == "__main__":
    main()
