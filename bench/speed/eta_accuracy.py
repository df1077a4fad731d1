#!/usr/bin/python3
"""Accuracy of the bending decks' ETA (doc/examples.md, "Progress and ETA"), from the
progress lines of finished runs: at the first check past 10, 20, 30 and 50 % of the run's
wall time, the wall time so far plus the printed ETA against the wall time the run took.

    bench/speed/eta_accuracy.py LABEL=RUN_DIR_OR_LOG ... [--csv bench/speed/eta.csv]

One row per run and fraction: label, run, wall_s, steps, fraction, step, kind (estimate or
to_dmax, the upper bound printed before the load is established), eta_s, error_pct.
"""
import argparse
import csv
import os
import re
import sys

PROGRESS = re.compile(r"progress: step (\d+) .* \| wall (\d+) s ETA (-?\d+) s \((\S+)\)")
STOPPED = re.compile(r"concrete-dem tpb: stopped \((\S+)\) at step (\d+), wall ([\d.]+) s")
FRACTIONS = (0.1, 0.2, 0.3, 0.5)
FIELDS = ["label", "run", "wall_s", "steps", "fraction", "step", "kind", "eta_s", "error_pct"]


def rows_of(label, path):
    log = os.path.join(path, "log.lammps") if os.path.isdir(path) else path
    with open(log) as fh:
        text = fh.read()
    end = STOPPED.search(text)
    if end is None:
        raise SystemExit(f"eta_accuracy: {log}: the run has not finished")
    wall = float(end.group(3))
    prog = [(int(s), int(w), int(e), k) for s, w, e, k in PROGRESS.findall(text)]
    out = []
    for f in FRACTIONS:
        s, w, e, k = next(p for p in prog if p[1] >= f * wall)
        out.append(dict(label=label, run=os.path.basename(os.path.dirname(log)),
                        wall_s="%.1f" % wall, steps=end.group(2), fraction=f, step=s, kind=k,
                        eta_s=e, error_pct="%.1f" % (100.0 * ((w + e) / wall - 1.0))))
    return out


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("runs", nargs="+", metavar="LABEL=RUN")
    ap.add_argument("--csv", help="write the rows here (default: stdout)")
    a = ap.parse_args(argv)
    rows = []
    for item in a.runs:
        label, _, path = item.partition("=")
        rows += rows_of(label, path)
    fh = open(a.csv, "w", newline="") if a.csv else sys.stdout
    w = csv.DictWriter(fh, fieldnames=FIELDS)
    w.writeheader()
    w.writerows(rows)
    if a.csv:
        fh.close()
    return 0


if __name__ == "__main__":
    sys.exit(main())
