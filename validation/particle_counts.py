#!/usr/bin/python3
"""Particle counts of the generator against the counts the study reports for its specimens,
for one or more packing procedures (validation/reproduce.py PROCEDURES), seed 1:

    validation/particle_counts.py [--procedure volume083 ...]   # -> validation/particle_counts.csv
"""
import argparse
import csv
import json
import os
import subprocess
import sys
import tempfile

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
sys.path.insert(0, HERE)
from reproduce import PROCEDURES, procedure_gen  # noqa: E402

R1 = ["--rmin", "0.5e-3", "--rmax", "0.75e-3"]
R2 = ["--rmin", "0.25e-3", "--rmax", "0.5e-3"]
#: specimen label, generator arguments, the study's count
SPECIMENS = [
    ("40x40 compression, first mortar", ["rect", "--width", "0.04", "--height", "0.04",
                                         "--material", "modified_mortar"] + R1, 1137),
    ("110x450 direct tension, first mortar", ["tension", "--material", "modified_mortar"] + R1, 35029),
    ("110x220 compression, concrete16", ["cylinder", "--material", "concrete16"] + R1, 17118),
    ("disc 110, concrete16", ["disc", "--material", "concrete16"] + R1, 6828),
    ("110x220 compression, M02", ["cylinder", "--material", "M02"] + R2, 49627),
    ("40x160 bending prism, M02", ["prism", "--material", "M02"] + R2, 13134),
    ("110x220 compression, C10", ["cylinder", "--material", "C10"] + R2, 46428),
    ("disc 110, C10", ["disc", "--material", "C10"] + R2, 19639),
    ("D1 notched beam 100x400, C10", ["beam", "--size", "D1", "--material", "C10"] + R2, 80821),
]


def main(argv=None):
    p = argparse.ArgumentParser()
    p.add_argument("--procedure", action="append")
    a = p.parse_args(argv)
    procs = a.procedure or list(PROCEDURES)
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for label, args, n_study in SPECIMENS:
            for proc in procs:
                cmd = ([sys.executable, os.path.join(ROOT, "tools", "generate")] + args
                       + procedure_gen(proc, n_study) + ["--seed", "1", "-q", "-o", os.path.join(tmp, "s")])
                subprocess.run(cmd, check=True, stderr=subprocess.DEVNULL)
                with open(os.path.join(tmp, "s.json")) as fh:
                    st = json.load(fh)["stats"]
                n = st["natoms"]
                rows.append(dict(specimen=label, procedure=proc, particles=n, study=n_study,
                                 deviation_pct="%+.1f" % (100.0 * (n / n_study - 1)),
                                 packing_fraction="%.4f" % st["packing_fraction"],
                                 coordination="%.3f" % st["coordination"]["mean"],
                                 command="tools/generate " + " ".join(args + procedure_gen(proc, n_study))
                                 + " --seed 1"))
                print(rows[-1]["specimen"], proc, n, n_study, rows[-1]["deviation_pct"], flush=True)
    with open(os.path.join(HERE, "particle_counts.csv"), "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)


if __name__ == "__main__":
    main()
