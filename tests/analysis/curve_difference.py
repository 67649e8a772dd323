"""The difference of two runs' F/F0 curves in a catalogue, computed apart from the analysis
scripts, for their tests: RUN's F/F0 (each curve over its own F0), interpolated linearly onto
REF's samples from --from (m; or from --from-fraction of the smaller of the two largest delta)
up to the smaller largest delta, less REF's. Prints the mean and the RMS, as fractions of F0.
Needs only the standard library.

    python3 tests/analysis/curve_difference.py CATALOG REF RUN [--from M | --from-fraction F]
"""
import argparse
import math
import sqlite3


def curve(con, rid):
    f0 = con.execute("SELECT value FROM metrics WHERE run_id = ? AND name = 'F0'", (rid,)).fetchone()[0]
    return [(d, f / f0) for d, f in
            con.execute("SELECT delta, fy FROM load_curve WHERE run_id = ? ORDER BY sample", (rid,))]


def at(points, d):
    """points' value at d, linearly; held at its first and last values outside them."""
    for (d0, f0), (d1, f1) in zip(points, points[1:]):
        if d0 <= d <= d1:
            return f0 + (f1 - f0) * (d - d0) / (d1 - d0) if d1 > d0 else f0
    return points[0][1] if d < points[0][0] else points[-1][1]


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("catalog")
    ap.add_argument("ref")
    ap.add_argument("run")
    start = ap.add_mutually_exclusive_group()
    start.add_argument("--from", dest="lo", type=float, default=0.0)
    start.add_argument("--from-fraction", type=float)
    args = ap.parse_args()
    con = sqlite3.connect(args.catalog)
    ref, run = curve(con, args.ref), curve(con, args.run)
    reach = min(ref[-1][0], run[-1][0])
    lo = args.lo if args.from_fraction is None else args.from_fraction * reach
    x = [at(run, d) - f for d, f in ref if lo <= d <= reach]
    print(f"{sum(x) / len(x):.17g} {math.sqrt(sum(v * v for v in x) / len(x)):.17g}")


if __name__ == "__main__":
    main()
