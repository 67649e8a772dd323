#!/usr/bin/python3
"""Markdown table of the geostatic checks from `caldera run --format json` reports.

Usage:
  build/caldera run workflows/paper_box_geostatic.toml --format json > k0.json
  build/caldera run workflows/paper_box_geostatic.toml --format json \
      --set stages.geostatic.init=gravity --set scene.wall=free-slip > gravity.json
  /usr/bin/python3 analysis/geostatic_table.py k0.json gravity.json

Each row is one run; the bounds are those of the project's geostatic tests: |F0/F0_expected - 1|
<= 1 %, sigma_yy_error <= 1 %, |K0/K0_target - 1| <= 3 %. Standard library only.
"""

import json
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from catalogue import exit_on_help, fail  # noqa: E402

BOUNDS = {"F0": 0.01, "sigma": 0.01, "K0": 0.03}


def row(report):
    p, m = report["parameters"], report["metrics"]
    f0 = m["F0"] / m["F0_expected"] - 1.0
    sigma = m["geostatic.sigma_yy_error"]
    k0 = m["geostatic.K0"] / m["geostatic.K0_target"] - 1.0
    ok = abs(f0) <= BOUNDS["F0"] and sigma <= BOUNDS["sigma"] and abs(k0) <= BOUNDS["K0"]
    return (
        f"| {report['study']} | {p['stages.geostatic.init']}, {p['scene.wall']} | "
        f"{p['scene.dx']:g} | {f0:+.2e} | {100 * sigma:.2f} % | {k0:+.2e} | "
        f"{m['geostatic.kinetic_ratio']:.1e} | {int(m['geostatic.steps'])} | "
        f"{'pass' if ok else 'FAIL'} |"
    )


def main(paths):
    exit_on_help(__doc__)
    if not paths:
        sys.exit(__doc__)
    rows = [row_of(path) for path in paths]  # every report read before the table is printed
    print("| study | start, walls | dx (m) | F0/F0_expected - 1 | sigma_yy_error | "
          "K0/K0_target - 1 | kinetic ratio | steps | bounds |")
    print("|---|---|---|---|---|---|---|---|---|")
    for r in rows:
        print(r)


def row_of(path):
    """The table row of one report, or exit status 1 with the file and what it lacks."""
    expected = "a `caldera run --format json` report"
    try:
        with open(path, encoding="utf-8") as f:
            report = json.load(f)
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as e:
        fail(f"{path}: cannot read {expected} ({e})")
    try:
        return row(report)
    except KeyError as e:
        fail(f"{path}: missing key {e}; expected {expected}")
    except (TypeError, ValueError) as e:
        fail(f"{path}: {e}; expected {expected}")


if __name__ == "__main__":
    main(sys.argv[1:])
