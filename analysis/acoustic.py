#!/usr/bin/python3
"""Whether the material model admits flutter or localisation where a run's soil yields: for
each done run of a study (default load_ringing), the in-plane acoustic tensor of the continuum
elastoplastic tangent at every soil particle on its yield cone in the last snapshot.

    /usr/bin/python3 analysis/acoustic.py CATALOG [STUDY] [--directions 360]

The tangent is that of the plane-strain Drucker-Prager model of src/material/drucker_prager.cpp:
C_ep = C - (C:m)(n_F:C)/chi, with n_F = s/|s| + alpha_phi 1 the yield surface's normal,
m = s/|s| + alpha_psi 1 the flow direction, and chi = 2G + 9K alpha_phi alpha_psi + h, where the
softening modulus h = -dalpha/dphi I1 dphi/deps deps/dlambda is the same slope the return
mapping's Newton steps use (its `fall`). For a wave direction n the acoustic tensor is
A_jk = n_i C_ep,ijkl n_l (Rice 1976, "The localization of plastic deformation"), a 2 x 2
matrix that is not symmetric when psi differs from phi. Over `--directions` directions in
[0, 180) degrees a particle counts as
- flutter: A has complex eigenvalues for some n, (A11 - A22)^2 + 4 A12 A21 < 0, so that a
  plane wave grows in time instead of travelling;
- loss of ellipticity: det A <= 0 for some n, the condition for a shear band to form.
A particle is on the cone when its yield function is within 10^-6 |s| of zero and it has
yielded before (eps_acc > 0). That includes particles on the cone that are unloading, so the
counts bound what the yielding particles can do. Prints one row per run, with the largest
|h|/(2G + 9K alpha_phi alpha_psi) among them and the share of all the soil whose phi - psi is
35 degrees or more.
The README ("F/F0 against delta at four depths") shows that while chi > 0 this model's
in-plane acoustic tensor has real eigenvalues whatever the state; the flutter count checks that
algebra on the runs' states.
Needs Debian's python3-h5py and python3-numpy (hence /usr/bin/python3).
"""
import argparse
import math
import os
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from catalogue import done_runs, fail, open_results  # noqa: E402
from fields import results_file  # noqa: E402
from ringing import describe, residual_friction, usual_settings  # noqa: E402


def norm(t):
    """Frobenius norm of symmetric tensors given as columns (xx, yy, zz, xy)."""
    return np.sqrt(t[:, 0] ** 2 + t[:, 1] ** 2 + t[:, 2] ** 2 + 2.0 * t[:, 3] ** 2)


def softening_modulus(p, g, unit_dev, alpha_psi, i1):
    """h (Pa) of each selected particle: the cone's change per unit plastic multiplier, negative
    where it shrinks. It can be positive: eps_acc is the norm of the plastic strain tensor, which
    shrinks where the flow turns against the strain accumulated before, and phi then recovers."""
    if not int(p["material.softening"]):
        return np.zeros(len(i1))
    phi = g["phi"]
    phir, eta, c = residual_friction(p), float(p["material.eta_c"]), float(p["material.c"])
    t = np.tan(np.radians(phi))
    root = np.sqrt(9.0 + 12.0 * t * t)
    dt_r3 = (1.0 + t * t) * (math.pi / 180.0) / root ** 3  # d tan(phi)/d phi / root^3, per degree
    dalpha = 9.0 * math.sqrt(2.0) * dt_r3
    dkc = -36.0 * math.sqrt(2.0) * c * t * dt_r3
    dphi = -(phi - phir) / eta  # degrees per unit eps_acc
    ep = np.stack([g["ep_xx"], g["ep_yy"], g["ep_zz"], g["ep_xy"]], 1)
    m = unit_dev.copy()
    m[:, :3] += alpha_psi[:, None]
    ep_norm = norm(ep)
    dot = ep[:, 0] * m[:, 0] + ep[:, 1] * m[:, 1] + ep[:, 2] * m[:, 2] + 2.0 * ep[:, 3] * m[:, 3]
    deps = np.where(ep_norm > 0.0, dot / np.where(ep_norm > 0.0, ep_norm, 1.0), norm(m))
    return -(dalpha * i1 - dkc) * dphi * deps


def analyse(p, g, directions):
    """(particles on the cone, flutter count, loss-of-ellipticity count, how many of them have
    phi - psi >= 35 degrees and the same two counts among those, the largest |h|/chi0, the
    share of all the soil with phi - psi >= 35 degrees)."""
    e, nu = float(p["material.E"]), float(p["material.nu"])
    G, K = e / (2.0 * (1.0 + nu)), e / (3.0 * (1.0 - 2.0 * nu))
    i1 = g["sxx"] + g["syy"] + g["szz"]
    dev = np.stack([g["sxx"] - i1 / 3.0, g["syy"] - i1 / 3.0, g["szz"] - i1 / 3.0, g["sxy"]], 1)
    q = norm(dev)
    f = q + g["alpha_phi"] * i1 - g["k_c"]
    on = (q > 0.0) & (f > -1e-6 * q) & (g["ep_acc"] > 0.0)
    sel = {k: v[on] for k, v in g.items()}
    unit = dev[on] / q[on, None]
    ap, aq = sel["alpha_phi"], sel["alpha_psi"]
    chi0 = 2.0 * G + 9.0 * K * ap * aq  # the unsoftened cone's
    h = softening_modulus(p, sel, unit, aq, i1[on])
    chi = chi0 + h
    s2 = np.zeros((len(chi), 2, 2))
    s2[:, 0, 0], s2[:, 1, 1] = unit[:, 0], unit[:, 1]
    s2[:, 0, 1] = s2[:, 1, 0] = unit[:, 3]
    flutter = np.zeros(len(chi), bool)
    loss = np.zeros(len(chi), bool)
    for angle in np.arange(directions) * (math.pi / directions):
        n = np.array([math.cos(angle), math.sin(angle)])
        sn = s2 @ n
        a = 2.0 * G * sn + 3.0 * K * aq[:, None] * n  # n . (C : m)
        b = 2.0 * G * sn + 3.0 * K * ap[:, None] * n  # (n_F : C) . n
        elastic = (K + G / 3.0) * np.outer(n, n) + G * np.eye(2)
        A = elastic[None] - a[:, :, None] * b[:, None, :] / chi[:, None, None]
        flutter |= (A[:, 0, 0] - A[:, 1, 1]) ** 2 + 4.0 * A[:, 0, 1] * A[:, 1, 0] < 0.0
        loss |= A[:, 0, 0] * A[:, 1, 1] - A[:, 0, 1] * A[:, 1, 0] <= 0.0
    strong = sel["phi"] - sel["psi"] >= 35.0
    softening = float(np.max(np.abs(h) / chi0)) if len(chi) else 0.0
    return (int(on.sum()), int(flutter.sum()), int(loss.sum()), int(strong.sum()), int(flutter[strong].sum()),
            int(loss[strong].sum()), softening, float(np.mean(g["phi"] - g["psi"] >= 35.0)))


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("catalog")
    ap.add_argument("study", nargs="?", default="load_ringing")
    ap.add_argument("--directions", type=int, default=360, help="wave directions tried in [0, 180) degrees")
    args = ap.parse_args()
    if args.directions < 1:
        fail(f"--directions {args.directions}: expected a positive number")
    runs = done_runs(args.catalog, args.study)
    if not runs:
        fail(f"{args.catalog}: study {args.study} has no done runs")
    usual = usual_settings(runs)
    names = ("sxx", "syy", "szz", "sxy", "phi", "psi", "alpha_phi", "alpha_psi", "k_c", "ep_xx", "ep_yy", "ep_zz",
             "ep_xy", "ep_acc")
    print(f"{'run':16s}  {'settings':82s} {'delta':>7s} {'on cone':>8s} {'flutter':>7s} {'no ellip.':>9s} "
          f"{'phi-psi>=35':>11s} {'flutter':>7s} {'no ellip.':>9s} {'max |h|/chi0':>12s} {'soil phi-psi>=35':>16s}")
    for rid, r in runs.items():
        with open_results(results_file(args.catalog, rid)) as f:
            snap = f["snapshots"][sorted(f["snapshots"].keys())[-1]]
            soil = np.asarray(snap["kind"]) == 0
            g = {k: np.asarray(snap[k])[soil] for k in names}
            delta = float(snap.attrs["delta"])
        on, fl, lo, strong, fl_s, lo_s, soft, share = analyse(r["params"], g, args.directions)
        print(f"{rid}  {describe(r['params'], usual):82s} {delta * 1e3:5.1f}mm {on:8d} {fl:7d} {lo:9d} {strong:11d} "
              f"{fl_s:7d} {lo_s:9d} {soft:12.2e} {share:16.3f}")


if __name__ == "__main__":
    main()
