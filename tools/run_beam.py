#!/usr/bin/python3
"""Generate, run and post-process one notched three-point-bending beam (examples/beam/in.beam).

    tools/run_beam.py --size D1 --material C10 --rmin 1e-3 --rmax 2e-3 --vplaten 0.01 --out out/beams/D1
    tools/run_beam.py --data out/beams/D1/specimen/D1_C10 --vplaten 0.005 --out out/beams/D1_v0005
    tools/run_beam.py ... --var gravity 1 --var damping 0.7      # any deck variable

Writes into OUT: specimen/<size>_<material>.{data,vars,json} (unless --data is given), the
deck's outputs (curve.txt, events.txt, atoms/bonds.<step>.txt, meta.txt, results.txt,
log.lammps), tools/postprocess curve (+ events) outputs, and run.json: particle and bond
counts, steps, time step, LAMMPS wall time, peak load, sigma_N, CMOD at peak and the
number of quasi-static warnings.  Progress lines of the deck are echoed while it runs.
Used by tools/run-main.sh's documentation, bench/quasistatic/*.py and by hand.
"""
import argparse
import json
import os
import shlex
import subprocess
import sys
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.join(ROOT, "tools"))

from cdem import lammps_io  # noqa: E402

PY = "/usr/bin/python3"


def lmp_path():
    env = os.environ.get("CDEM_LMP")
    if env:
        return env
    cache = os.path.join(ROOT, "build", "CMakeCache.txt")
    with open(cache) as fh:
        for line in fh:
            if line.startswith("CDEM_LMP:FILEPATH="):
                return line.split("=", 1)[1].strip()
    raise SystemExit("no lmp: run bash tools/build.sh (or set CDEM_LMP)")


def generate(prefix, size="D1", material="C10", rmin=0.75e-3, rmax=1.5e-3, seed=1, extra=()):
    os.makedirs(os.path.dirname(prefix), exist_ok=True)
    cmd = [PY, os.path.join(ROOT, "tools", "generate"), "beam", "--material", material,
           "--rmin", str(rmin), "--rmax", str(rmax), "--seed", str(seed), "-q", "-o", prefix]
    if size.startswith("D") and size[1:].isdigit():
        cmd += ["--size", size]
    else:
        cmd += ["--depth", size]
    cmd += list(extra)
    t = time.time()
    subprocess.run(cmd, check=True)
    return time.time() - t


def run(data, out, material="C10", bond="parallel", vplaten=0.005, np_=2, variables=None,
        echo=True, every=10.0):
    """Run examples/beam/in.beam on ``data`` into ``out``; returns the LAMMPS wall time (s)."""
    os.makedirs(out, exist_ok=True)
    v = {"root": ROOT, "data": os.path.abspath(data), "material": material, "bond": bond,
         "vplaten": vplaten, "outdir": os.path.abspath(out)}
    v.update(variables or {})
    cmd = ["mpirun", "-np", str(np_), lmp_path(), "-in",
           os.path.join(ROOT, "examples", "beam", "in.beam"),
           "-log", os.path.join(out, "log.lammps"), "-screen", "none"]
    for k, x in v.items():
        cmd += ["-var", k, str(x)]
    with open(os.path.join(out, "command.txt"), "w") as fh:
        fh.write(" ".join(shlex.quote(c) for c in cmd) + "\n")
    env = dict(os.environ, OMPI_ALLOW_RUN_AS_ROOT="1", OMPI_ALLOW_RUN_AS_ROOT_CONFIRM="1")
    t0 = time.time()
    with open(os.path.join(out, "stdout.txt"), "w") as so:
        p = subprocess.Popen(cmd, stdout=so, stderr=subprocess.STDOUT, env=env, cwd=out)
        last = None
        while True:
            try:
                p.wait(timeout=every)
                break
            except subprocess.TimeoutExpired:
                pass
            line = last_progress(os.path.join(out, "log.lammps"))
            if echo and line and line != last:
                print("[run_beam] " + line, flush=True)
                last = line
    if p.returncode != 0:
        with open(os.path.join(out, "stdout.txt")) as fh:
            tail = fh.read()[-3000:]
        raise RuntimeError("LAMMPS failed (%d) in %s:\n%s" % (p.returncode, out, tail))
    return time.time() - t0


def last_progress(log):
    try:
        with open(log, "rb") as fh:
            fh.seek(0, 2)
            n = fh.tell()
            fh.seek(max(0, n - 20000))
            lines = fh.read().decode(errors="replace").splitlines()
    except OSError:
        return None
    for line in reversed(lines):
        if line.startswith("progress:"):
            return line[len("progress: "):]
    return None


def postprocess(out, events=True):
    subprocess.run([PY, os.path.join(ROOT, "tools", "postprocess"), "curve", out], check=True,
                   stdout=subprocess.DEVNULL)
    if events and os.path.exists(os.path.join(out, "events.txt")):
        subprocess.run([PY, os.path.join(ROOT, "tools", "postprocess"), "events", out,
                        "--zoom", "0.6"], check=True, stdout=subprocess.DEVNULL)


def summarise(out, wall, gen_wall=None):
    res = lammps_io.read_keyvalue(os.path.join(out, "results.txt"))
    meta = lammps_io.read_keyvalue(os.path.join(out, "meta.txt"))
    s = {}
    sp = os.path.join(out, "summary.txt")
    if os.path.exists(sp):
        s = lammps_io.read_keyvalue(sp)
    row = {
        "size": meta.get("size"), "material": meta.get("material"), "bond": meta.get("bond"),
        "rmin": meta.get("rmin"), "rmax": meta.get("rmax"), "natoms": res.get("natoms"),
        "nbonds": meta.get("nbonds"), "vplaten": res.get("vplaten"), "dt": res.get("dt"),
        "steps": res.get("steps"), "nprocs": res.get("nprocs"), "wall_lammps_s": wall,
        "wall_loop_s": res.get("wall_s"), "generate_s": gen_wall,
        "peak_force_N": res.get("peak_force"), "P_max_N": s.get("P_max"),
        "sigma_N_MPa": s.get("sigma_N_MPa"), "CMOD_peak_m": s.get("CMOD_peak"),
        "disp_peak_m": res.get("disp_peak"), "F_end_over_P0": s.get("F_end_over_P0"),
        "stop_reason": res.get("stop_reason"), "qs_warnings_ke": res.get("qs_warnings_ke"),
        "qs_warnings_balance": res.get("qs_warnings_balance"),
        "n_tension": res.get("n_tension"), "n_shear": res.get("n_shear"),
        "n_softening_broken": res.get("n_softening_broken"),
    }
    with open(os.path.join(out, "run.json"), "w") as fh:
        json.dump(row, fh, indent=1)
    return row


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--out", required=True, help="output folder")
    p.add_argument("--data", help="existing generator prefix (skip generation)")
    p.add_argument("--size", default="D1", help="D1 | D2 | D3 or a depth in m (default D1)")
    p.add_argument("--material", default="C10")
    p.add_argument("--bond", default="parallel", choices=("parallel", "softening"))
    p.add_argument("--rmin", type=float, default=0.75e-3)
    p.add_argument("--rmax", type=float, default=1.5e-3)
    p.add_argument("--seed", type=int, default=1)
    p.add_argument("--vplaten", type=float, default=0.005)
    p.add_argument("--np", type=int, default=2)
    p.add_argument("--var", nargs=2, action="append", default=[], metavar=("NAME", "VALUE"),
                   help="extra deck variable (repeatable)")
    p.add_argument("--no-post", action="store_true", help="skip tools/postprocess")
    p.add_argument("--quiet", action="store_true")
    a = p.parse_args(argv)
    gen_wall = None
    data = a.data
    if not data:
        data = os.path.join(a.out, "specimen", "%s_%s" % (a.size, a.material))
        gen_wall = generate(data, a.size, a.material, a.rmin, a.rmax, a.seed)
    wall = run(data, a.out, a.material, a.bond, a.vplaten, a.np, dict(a.var), echo=not a.quiet)
    if not a.no_post:
        postprocess(a.out)
    row = summarise(a.out, wall, gen_wall)
    print(json.dumps(row, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
