#!/usr/bin/python3
"""Accuracy and cost of the adaptive loading rate against a constant-rate reference.

For each pair of runs of examples/beam/in.beam on the same specimen (REF = constant
vplaten, TEST = -var rate adaptive, or any other setting) reads curve.txt, results.txt
and the log and writes one row per pair:
  peak (largest curve.txt force) and its change, CMOD at the peak and its change,
  the largest force difference along the force-CMOD curve up to the point where the
  reference has fallen to 30 % of its peak after it, over the reference peak,
  steps and wall time of both, and the switch of the adaptive run (step, force; of a
  servo run its first slow-down, and how often it sped up again);
and, from the adaptive run's progress lines, the ETA printed at the first check past
10 % of the run's wall time against the time the run really took.

  /usr/bin/python3 bench/speed/adaptive_accuracy.py --pair s1 REF_DIR TEST_DIR ... \\
      --csv bench/speed/adaptive.csv --png bench/speed/adaptive.png
"""
import argparse
import csv
import os
import re
import sys

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(os.path.dirname(os.path.dirname(HERE)), "tools"))
from cdem.post import lammps_io  # noqa: E402

PROG = re.compile(r"^progress: step (\d+) .* force ([0-9.eE+-]+) N peak ([0-9.eE+-]+) N .*\| wall ([0-9.]+) s ETA (-?[0-9.]+) s (\S+)")
SWITCH = re.compile(r"adaptive rate: (?:switch \(\S+\)|tangent stiffness \S+ N/m < .*?) at step (\d+) \(force ([0-9.eE+-]+) N\)"
                    r"|servo rate: \S+ at step (\d+) \(force ([0-9.eE+-]+) N\)")   # (servo: the first slow-down)
SERVO_UP = re.compile(r"servo rate: \S+ at step \d+ \(force \S+ N\): platen \S+ -> (\S+) m/s")


def curve(d):
    c = lammps_io.read_columns(os.path.join(d, "curve.txt"))
    return np.asarray(c["force"]), np.asarray(c["cmod"]), np.asarray(c["step"])


def f_of_cmod(force, cmod, upto):
    """force as a function of CMOD up to index upto (CMOD made non-decreasing)"""
    c = np.maximum.accumulate(cmod[:upto + 1])
    c, idx = np.unique(c, return_index=True)
    return c, force[:upto + 1][idx]


def end_index(force, k, frac=0.3):
    after = np.nonzero(force[k:] <= frac * force[k])[0]
    return k + (after[0] if len(after) else len(force) - 1 - k)


def eta_check(log):
    rows = [(int(m.group(1)), float(m.group(4)), float(m.group(5)), m.group(6))
            for m in (PROG.match(l) for l in open(log)) if m]
    if not rows:
        return None, None, None
    total = rows[-1][1]
    for step, wall, eta, note in rows:
        if wall >= 0.1 * total and note == "(estimate)":
            return wall + eta, total, wall
    return None, total, None


def compare(name, ref, test):
    fr, cr, sr = curve(ref)
    ft, ct, st = curve(test)
    kr, kt = int(np.argmax(fr)), int(np.argmax(ft))
    er = end_index(fr, kr)
    c1, f1 = f_of_cmod(fr, cr, er)
    c2, f2 = f_of_cmod(ft, ct, end_index(ft, kt))
    lo, hi = max(c1[0], c2[0]), min(c1[-1], c2[-1])
    grid = np.linspace(lo, hi, 400)
    dev = np.max(np.abs(np.interp(grid, c2, f2) - np.interp(grid, c1, f1))) / fr[kr]
    rr = lammps_io.read_keyvalue(os.path.join(ref, "results.txt"))
    rt = lammps_io.read_keyvalue(os.path.join(test, "results.txt"))
    logtext = open(os.path.join(test, "log.lammps")).read()
    m = SWITCH.search(logtext)
    sw = (m.group(1) or m.group(3), m.group(2) or m.group(4)) if m else None
    vfast = float(lammps_io.read_keyvalue(os.path.join(test, "meta.txt")).get("vfast", "nan"))
    speedups = sum(1 for v in SERVO_UP.findall(logtext) if float(v) == vfast)
    pred, total, at = eta_check(os.path.join(test, "log.lammps"))
    return dict(pair=name, ref=ref, test=test, peak_ref_kN=fr[kr] / 1e3, peak_kN=ft[kt] / 1e3,
                peak_change_pct=100 * (ft[kt] / fr[kr] - 1),
                cmod_peak_ref_um=1e6 * cr[kr], cmod_peak_um=1e6 * ct[kt],
                cmod_peak_change_pct=100 * (ct[kt] / cr[kr] - 1),
                curve_dev_pct_of_peak=100 * dev, cmod_range_um="%.1f-%.1f" % (1e6 * lo, 1e6 * hi),
                steps_ref=int(rr["steps"]), steps=int(rt["steps"]),
                step_ratio=float(rr["steps"]) / float(rt["steps"]),
                wall_ref_s=float(rr["wall_s"]), wall_s=float(rt["wall_s"]),
                switch_step=int(sw[0]) if sw else "", switch_force_frac=(float(sw[1]) / ft[kt]) if sw else "",
                speedups=speedups,
                eta_at_s=at if at is not None else "", eta_pred_total_s=pred if pred is not None else "",
                eta_error_pct=(100 * (pred / total - 1)) if pred else "",
                data=(fr, cr, ft, ct, kr, er))


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--pair", nargs=3, action="append", required=True, metavar=("NAME", "REF", "TEST"))
    ap.add_argument("--csv", default=os.path.join(HERE, "adaptive.csv"))
    ap.add_argument("--png", default=os.path.join(HERE, "adaptive.png"))
    ap.add_argument("--label", default="adaptive", help="legend of the test runs (adaptive)")
    ap.add_argument("--command", default=" ".join(sys.argv), help=argparse.SUPPRESS)
    a = ap.parse_args(argv)
    rows = [compare(*p) for p in a.pair]
    keys = [k for k in rows[0] if k != "data"]
    with open(a.csv, "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=keys)
        w.writeheader()
        for r in rows:
            w.writerow({k: ("%.6g" % r[k]) if isinstance(r[k], float) else r[k] for k in keys})
    for r in rows:
        print("%-4s peak %.3f -> %.3f kN (%+.2f %%), CMOD at peak %+.2f %%, curve %.2f %% of peak, "
              "steps %d -> %d (x%.2f), ETA error %s" % (
                  r["pair"], r["peak_ref_kN"], r["peak_kN"], r["peak_change_pct"], r["cmod_peak_change_pct"],
                  r["curve_dev_pct_of_peak"], r["steps_ref"], r["steps"], r["step_ratio"],
                  ("%+.0f %%" % r["eta_error_pct"]) if r["eta_error_pct"] != "" else "-"))
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    ncol = min(len(rows), 3)                     # rows of three panels
    nrow = -(-len(rows) // ncol)
    fig, axs = plt.subplots(nrow, ncol, figsize=(4.2 * ncol, 3.6 * nrow), squeeze=False)
    for ax in axs.flat[len(rows):]:
        ax.set_visible(False)
    for ax, r in zip(axs.flat, rows):
        fr, cr, ft, ct, kr, er = r["data"]
        ax.plot(1e6 * cr[:er + 1], fr[:er + 1] / 1e3, "k-", lw=1.2, label="constant (reference)")
        ax.plot(1e6 * ct, ft / 1e3, "r--", lw=1.0, label=a.label)
        ax.set_xlabel("CMOD (um)")
        ax.set_ylabel("force (kN)")
        ax.set_title("%s: peak %+.2f %%, steps / %.1f" % (r["pair"], r["peak_change_pct"], r["step_ratio"]),
                     fontsize=9)
        ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(a.png, dpi=110)
    return 0


if __name__ == "__main__":
    sys.exit(main())
