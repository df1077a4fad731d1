#!/usr/bin/python3
"""Generate, run and post-process one notched three-point-bending beam (examples/beam/in.beam).

    tools/run_beam.py --size D1 --material C10 --rmin 1e-3 --rmax 2e-3 --vplaten 0.01 --out out/beams/D1
    tools/run_beam.py --data out/beams/D1/specimen/D1_C10 --vplaten 0.005 --out out/beams/D1_v0005
    tools/run_beam.py ... --var gravity 1 --var damping 0.7      # any deck variable
    tools/run_beam.py ... --restart-every 20000     # checkpoint every 20000 steps
    tools/run_beam.py ... --restart-every 20000 --resume    # continue after a kill

Writes into OUT: specimen/<size>_<material>.{data,vars,json} (unless --data is given), the
deck's outputs (curve.txt, events.txt, atoms/bonds.<step>.txt, meta.txt, results.txt,
log.lammps), tools/postprocess curve (+ events) outputs, and run.json: particle and bond
counts, steps, time step, LAMMPS wall time, peak load, sigma_N, CMOD at peak and the
number of quasi-static warnings.  Progress lines of the deck are echoed while it runs.
Used by tools/run-main.sh's documentation, bench/quasistatic/*.py and by hand.

Resumable runs (doc/examples.md, "Resumable runs"): --restart-every K makes the deck write a
checkpoint every K steps (-var restart_every K: OUT/checkpoint.{1,2}.restart, alternating,
and OUT/checkpoint.state); --resume continues from the last one (-var resume 1): give the
same command again plus --resume.  The logs of the earlier process are kept as
log.lammps.1, stdout.txt.1, command.txt.1 (then .2, ...).  The deck calls
``run_beam.py --out OUT --trim-to-checkpoint`` itself to cut curve.txt, events.txt,
dumps.txt and the snapshots back to the checkpoint's step before it appends to them.
"""
import argparse
import glob
import json
import os
import re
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
        echo=True, every=10.0, restart_every=0, resume=False):
    """Run examples/beam/in.beam on ``data`` into ``out``; returns the LAMMPS wall time (s).
    restart_every K > 0: a checkpoint every K steps; resume: continue from the last
    checkpoint in ``out`` (the logs of the earlier process are renamed *.1, *.2, ...)."""
    os.makedirs(out, exist_ok=True)
    v = {"root": ROOT, "data": os.path.abspath(data), "material": material, "bond": bond,
         "vplaten": vplaten, "outdir": os.path.abspath(out)}
    if restart_every:
        v["restart_every"] = int(restart_every)
    if resume:
        if not os.path.exists(os.path.join(out, "checkpoint.state")):
            raise RuntimeError("--resume: no checkpoint in %s (run with --restart-every K)" % out)
        v["resume"] = 1
        keep_logs(out)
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


def keep_logs(out):
    """Rename log.lammps, stdout.txt, command.txt of an earlier process to NAME.<n>."""
    n = 1
    while any(os.path.exists(os.path.join(out, "%s.%d" % (f, n)))
              for f in ("log.lammps", "stdout.txt", "command.txt")):
        n += 1
    for f in ("log.lammps", "stdout.txt", "command.txt"):
        if os.path.exists(os.path.join(out, f)):
            os.replace(os.path.join(out, f), os.path.join(out, "%s.%d" % (f, n)))


def read_state(path):
    """checkpoint.state (``variable NAME STYLE VALUE`` lines) -> {NAME: VALUE string}."""
    st = {}
    with open(path) as fh:
        for line in fh:
            p = line.split()
            if len(p) >= 4 and p[0] == "variable":
                st[p[1]] = " ".join(p[3:])
    return st


def trim_to_checkpoint(out):
    """Cut the outputs in ``out`` back to the checkpoint named by out/checkpoint.state (called
    by examples/common/resume.lmp before a resumed run appends to them): curve.txt,
    events.txt and dumps.txt to their sizes at the checkpoint (checkpoint.<slot>.sizes),
    snapshots atoms/bonds.<step>.txt of later steps removed, the pending peak candidate
    restored from its hard link if a later new maximum deleted it, results.txt removed.
    Writes out/checkpoint.trimmed when done; returns the checkpoint's step."""
    st = read_state(os.path.join(out, "checkpoint.state"))
    step, slot = int(float(st["ck_step"])), int(float(st["ck_slot"]))
    base = os.path.join(out, "checkpoint.%d" % slot)
    if not os.path.exists(base + ".restart"):
        raise SystemExit("trim: %s.restart missing" % base)
    sizes = {}
    with open(base + ".sizes") as fh:
        for line in fh:
            p = line.split(None, 1)
            if len(p) == 2 and p[1].strip() != "total":
                sizes[os.path.basename(p[1].strip())] = int(p[0])
    for name, n in sizes.items():
        path = os.path.join(out, name)
        if not os.path.exists(path) or os.path.getsize(path) < n:
            raise SystemExit("trim: %s is shorter than at the checkpoint (%d bytes)" % (path, n))
        if os.path.getsize(path) > n:
            os.truncate(path, n)
    for kind in ("atoms", "bonds"):
        for f in glob.glob(os.path.join(out, kind + ".*.txt")):
            m = re.match(r"%s\.(\d+)\.txt$" % kind, os.path.basename(f))
            if m and int(m.group(1)) > step:
                os.remove(f)
        cand = int(float(st.get("cand_step", -1)))
        snap = os.path.join(out, "%s.%d.txt" % (kind, cand))
        link = "%s.cand.%s.txt" % (base, kind)
        if cand >= 0 and not os.path.exists(snap) and os.path.exists(link):
            os.link(link, snap)
    for f in ("results.txt",):
        if os.path.exists(os.path.join(out, f)):
            os.remove(os.path.join(out, f))
    with open(os.path.join(out, "checkpoint.trimmed"), "w") as fh:
        fh.write("%d\n" % step)
    return step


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
    p.add_argument("--restart-every", type=int, default=0, metavar="K",
                   help="write a checkpoint every K steps (a multiple of the deck's ncheck, "
                        "500 by default; 0 = none)")
    p.add_argument("--resume", action="store_true",
                   help="continue from the last checkpoint in OUT (same options otherwise)")
    p.add_argument("--trim-to-checkpoint", action="store_true",
                   help="(called by the deck on resume) cut the outputs in OUT back to "
                        "OUT/checkpoint.state's step and exit")
    p.add_argument("--no-post", action="store_true", help="skip tools/postprocess")
    p.add_argument("--quiet", action="store_true")
    a = p.parse_args(argv)
    if a.trim_to_checkpoint:
        step = trim_to_checkpoint(a.out)
        print("run_beam: outputs in %s cut back to step %d" % (a.out, step))
        return 0
    gen_wall = None
    data = a.data
    if not data:
        data = os.path.join(a.out, "specimen", "%s_%s" % (a.size, a.material))
        if not (a.resume and os.path.exists(data + ".data")):
            gen_wall = generate(data, a.size, a.material, a.rmin, a.rmax, a.seed)
    wall = run(data, a.out, a.material, a.bond, a.vplaten, a.np, dict(a.var), echo=not a.quiet,
               restart_every=a.restart_every, resume=a.resume)
    if not a.no_post:
        postprocess(a.out)
    row = summarise(a.out, wall, gen_wall)
    print(json.dumps(row, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
