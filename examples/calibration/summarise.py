#!/usr/bin/python3
"""Table of calibration-deck results next to the targets of doc/theory/parameters.md (lab mean +- sd and
the study's own model value), from the run folders of examples/calibration/run_all.sh.

    summarise.py OUTDIR [--radius-factor F]      # markdown on stdout
"""
import argparse
import os
import sys

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "tools"))
from cdem.post import lammps_io  # noqa: E402

# run folder, results key, scale to the table unit, unit, label, lab mean, lab sd, study model
ROWS = [
    ("cube40_M02", "strength", 1e-6, "MPa", "M02 compression 40x40", 64.9, 1.34, 66.3),
    ("cube40_M02", "E", 1e-9, "GPa", "M02 modulus (40x40)", 25.1, 0.31, 25.1),
    ("cube40_M02", "poisson", 1, "-", "M02 Poisson's ratio (40x40)", None, None, None),
    ("cylinder_M02", "strength", 1e-6, "MPa", "M02 compression 110x220", 55.4, 4.20, 60.1),
    ("prism_M02", "peak_force", 1e-3, "kN", "M02 prism bending 40x40x160", 2.40, 0.05, 2.37),
    ("cylinder_C10", "strength", 1e-6, "MPa", "C10 compression 110x220", 69.1, 1.49, 67.5),
    ("cylinder_C10", "E", 1e-9, "GPa", "C10 modulus (110x220)", 30.3, 1.14, 28.8),
    ("brazilian_C05", "strength", 1e-6, "MPa", "C05 Brazilian", 3.65, 0.17, None),
    ("brazilian_C10", "strength", 1e-6, "MPa", "C10 Brazilian", 3.81, 0.32, 3.56),
    ("brazilian_C20", "strength", 1e-6, "MPa", "C20 Brazilian", 4.19, 0.49, None),
    ("tension_modified", "strength", 1e-6, "MPa", "first mortar (modified bond) direct tension", 2.0, 0.1, 2.06),
    ("tension_modified", "disp_at_peak", 1e6, "um", "  displacement at the tensile peak", 29.0, 2.8, 28.3),
    ("cube40_modified", "strength", 1e-6, "MPa", "first mortar (modified bond) compression 40x40", 50.0, 0.88, 49.9),
    ("cube40_modified", "E", 1e-9, "GPa", "first mortar modulus", 24.0, 1.30, 24.0),
    ("cube40_modified", "poisson", 1, "-", "first mortar Poisson's ratio", 0.3, None, 0.33),
    ("notched40_param", "peak_force", 1e-3, "kN", "notched 40 mm beam, parametric mortar (softening)", None, None, None),
]


def main(argv=None):
    p = argparse.ArgumentParser()
    p.add_argument("outdir")
    p.add_argument("--radius-factor", default="1")
    a = p.parse_args(argv)
    print("Calibration decks with the study's parameter sets (uncalibrated for this "
          "implementation), radii %s x the sets' calibration radii.\n" % a.radius_factor)
    print("| test | obtained | lab (mean +- sd) | study's model | particles | wall (s) |")
    print("| --- | --- | --- | --- | --- | --- |")
    for run, key, sc, unit, label, lab, sd, model in ROWS:
        path = os.path.join(a.outdir, run, "results.txt")
        if not os.path.exists(path):
            continue
        r = lammps_io.read_keyvalue(path)
        v = r.get(key)
        got = "%.3g %s" % (float(v) * sc, unit) if v is not None else "-"
        labs = "-" if lab is None else ("%g %s" % (lab, unit) + ("" if sd is None else " +- %g" % sd))
        mod = "-" if model is None else "%g" % model
        print("| %s | %s | %s | %s | %s | %s |" % (label, got, labs, mod, r.get("natoms", "-"),
                                                 r.get("wall_s", "-")))


if __name__ == "__main__":
    main()
