#!/usr/bin/python3
"""Cost of one step of a deck (default the notched beam, examples/beam/in.beam), A/B between builds or options.

Runs the beam deck for a fixed number of steps (-var maxsteps) with each CASE in turn
(round robin over --repeat rounds, so a burst of load hits every case), on each rank
count, and reports the wall time per particle-step of the loading loop without its first
check interval (set-up, first neighbour lists).  A CASE is NAME=LMP:ROOT (a LAMMPS
binary and a checkout whose examples/ it runs), optionally with extra -var pairs after
a second colon: NAME=LMP:ROOT:var=value,var=value.

  /usr/bin/python3 bench/speed/bench_beam.py --data out/speed/D1_fine \\
      --case before=OLD_BUILD/lmp:OLD_CHECKOUT --case after=build:. --np 1 2

--deck runs another deck the same way (default beam/in.beam; e.g. calibration/in.compression
with --var material=M02 --var specimen=cylinder110x220: variables for every case).
"build" as LMP means the project's lmp (cdem.run.find_lmp).  Writes --csv (one row per
run) and prints a table of the minimum over the rounds.  A benchmark, not a test.
"""
import argparse
import csv
import os
import re
import subprocess
import sys
import time

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))
sys.path.insert(0, os.path.join(ROOT, "tools"))
from cdem import run as cdrun  # noqa: E402

LOOP = re.compile(r"Loop time of ([0-9.eE+-]+) on (\d+) procs for (\d+) steps with (\d+) atoms")


def parse_case(text):
    name, rest = text.split("=", 1)
    parts = rest.split(":")
    lmp, root = parts[0], os.path.abspath(parts[1])
    extra = {}
    if len(parts) > 2 and parts[2]:
        for kv in parts[2].split(","):
            k, v = kv.split("=", 1)
            extra[k] = v
    if lmp == "build":
        lmp = cdrun.find_lmp()
    return name, lmp, root, extra


def one_run(lmp, root, data, np_, steps, ncheck, workdir, extra, deck="beam/in.beam"):
    v = {"root": root, "data": data, "outdir": workdir, "maxsteps": steps, "ncheck": ncheck,
         "dumps": 0, "vplaten": 0.01}
    v.update(extra)
    log = os.path.join(workdir, "log.lammps")
    cmd = cdrun.lmp_command(os.path.join(root, "examples", deck), lmp=lmp, np=np_,
                            variables=v, log=log, screen="none", pre=["-nocite"],
                            mpirun_args=["--oversubscribe", "--bind-to", "none"])
    os.makedirs(workdir, exist_ok=True)
    t0 = time.time()
    subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.STDOUT,
                   env=cdrun.mpi_env())
    wall = time.time() - t0
    chunks = [(float(m.group(1)), int(m.group(3)), int(m.group(4)))
              for m in LOOP.finditer(open(log).read()) if int(m.group(3)) == ncheck]
    if len(chunks) < 2:
        raise RuntimeError("%s: fewer than 2 loading chunks in %s" % (lmp, log))
    loop = sum(c[0] for c in chunks[1:])
    nsteps = ncheck * (len(chunks) - 1)
    natoms = chunks[-1][2]
    return dict(loop_s=loop, steps=nsteps, natoms=natoms, wall_s=wall,
                us_per_particle_step=1e6 * loop / (nsteps * natoms),
                load=os.getloadavg()[0])


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--case", action="append", required=True, help="NAME=LMP:ROOT[:var=v,...]")
    ap.add_argument("--data", required=True, help="specimen prefix (tools/generate)")
    ap.add_argument("--deck", default="beam/in.beam", help="deck under examples/")
    ap.add_argument("--var", action="append", default=[], help="var=value for every case")
    ap.add_argument("--np", type=int, nargs="+", default=[1, 2])
    ap.add_argument("--steps", type=int, default=2000)
    ap.add_argument("--ncheck", type=int, default=500)
    ap.add_argument("--repeat", type=int, default=2)
    ap.add_argument("--out", default="/tmp/cdem_bench_beam")
    ap.add_argument("--csv", default=os.path.join(HERE, "beam_step.csv"))
    a = ap.parse_args(argv)
    cases = [parse_case(c) for c in a.case]
    lmp_label = {c.split("=", 1)[0]: c.split("=", 1)[1].split(":")[0] for c in a.case}
    common = dict(kv.split("=", 1) for kv in a.var)
    rows = []
    for rnd in range(a.repeat):
        for np_ in a.np:
            for name, lmp, root, extra in cases:
                wd = os.path.join(a.out, "%s_np%d_r%d" % (name, np_, rnd))
                r = one_run(lmp, root, os.path.abspath(a.data), np_, a.steps, a.ncheck, wd,
                            dict(common, **extra), a.deck)
                # as written in the CSV: no machine paths (the case's LMP as given, the
                # checkout relative to this one)
                r.update(case=name, np=np_, round=rnd, lmp=lmp_label[name],
                         root=os.path.relpath(root, ROOT),
                         extra=" ".join("%s=%s" % kv for kv in extra.items()))
                rows.append(r)
                print("round %d np %d %-12s %.4f us/particle-step (loop %.1f s, %d steps, %d atoms, load %.2f)"
                      % (rnd, np_, name, r["us_per_particle_step"], r["loop_s"], r["steps"], r["natoms"],
                         r["load"]), flush=True)
    keys = ["case", "np", "round", "us_per_particle_step", "loop_s", "steps", "natoms", "wall_s",
            "load", "lmp", "root", "extra"]
    with open(a.csv, "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=keys)
        w.writeheader()
        for r in rows:
            w.writerow({k: r[k] for k in keys})
    best = {}
    for r in rows:
        k = (r["case"], r["np"])
        best[k] = min(best.get(k, 1e30), r["us_per_particle_step"])
    names = [c[0] for c in cases]
    print("\n| case | " + " | ".join("%d rank%s (us/particle-step)" % (n, "s" if n > 1 else "") for n in a.np)
          + (" | 2-rank speed-up |" if 1 in a.np and 2 in a.np else " |"))
    print("|---" * (len(a.np) + 1 + (1 if 1 in a.np and 2 in a.np else 0)) + "|")
    for n in names:
        cells = ["%.4f" % best[(n, p)] for p in a.np]
        sp = (" | %.2f" % (best[(n, 1)] / best[(n, 2)])) if 1 in a.np and 2 in a.np else ""
        print("| %s | %s%s |" % (n, " | ".join(cells), sp))
    return 0


if __name__ == "__main__":
    sys.exit(main())
