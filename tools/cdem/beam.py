"""The notched three-point-bending beam driver (examples/beam/in.beam), the library of
tools/run_beam.py: generate the specimen, run the deck through cdem.run (progress lines
echoed), derive results.txt's peak_force, post-process, summarise into run.json; and the
checkpoint files of resumable runs (keep_logs, read_state, trim_to_checkpoint).
"""
import contextlib
import glob
import io
import json
import os
import re
import time

from . import post
from . import run as lmprun
from .errors import InputError, RunError
from .generate import GeneratorConfig, generate_files
from .post import derive, lammps_io

DECK = os.path.join(lmprun.ROOT, "examples", "beam", "in.beam")
LOGS = ("log.lammps", "stdout.txt", "command.txt")


def generate(prefix, size="D1", material="C10", rmin=0.75e-3, rmax=1.5e-3, seed=1, **options):
    """The beam specimen PREFIX.data/.vars/.json (size D1|D2|D3 or a depth in m); returns the
    generation wall time (s).  ``options``: further GeneratorConfig fields."""
    named = size.startswith("D") and size[1:].isdigit()
    cfg = GeneratorConfig(kind="beam", out=prefix, material=material, rmin=rmin, rmax=rmax,
                          seed=seed, size=size if named else None,
                          depth=None if named else float(size), **options)
    t = time.time()
    generate_files(cfg)
    return time.time() - t


def run(data, out, material="C10", bond="parallel", vplaten=0.005, np_=2, variables=None,
        echo=True, every=10.0, restart_every=0, resume=False):
    """Run examples/beam/in.beam on ``data`` into ``out``, then add results.txt's derived
    peak_force; returns the cdem.run.RunResult (RunError if LAMMPS failed).
    restart_every K > 0: a checkpoint every K steps; resume: continue from the last
    checkpoint in ``out`` (the logs of the earlier process are renamed *.1, *.2, ...)."""
    os.makedirs(out, exist_ok=True)
    v = {"root": lmprun.ROOT, "data": os.path.abspath(data), "material": material,
         "bond": bond, "vplaten": vplaten, "outdir": os.path.abspath(out)}
    if restart_every:
        v["restart_every"] = int(restart_every)
    if resume:
        if not os.path.exists(os.path.join(out, "checkpoint.state")):
            raise InputError("--resume: no checkpoint in %s (run with --restart-every K)" % out)
        v["resume"] = 1
        keep_logs(out)
    v.update(variables or {})
    res = lmprun.run_deck(DECK, out, np=np_, variables=v, every=every,
                          progress=(lambda line: print("[run_beam] " + line, flush=True))
                          if echo else None)
    res.check("LAMMPS")
    if not os.path.exists(os.path.join(out, "results.txt")) and \
            os.path.exists(os.path.join(out, "checkpoint.state")):
        print("[run_beam] paused at a checkpoint (-var wall_limit): the same command with "
              "--resume continues", flush=True)
        return res
    try:
        derive.derive("bending", out)
    except InputError as e:       # results.txt stays without peak_force
        print("[run_beam] warning: no derived peak_force: %s" % e, flush=True)
    return res


def keep_logs(out):
    """Rename log.lammps, stdout.txt, command.txt of an earlier process to NAME.<n>."""
    n = 1
    while any(os.path.exists(os.path.join(out, "%s.%d" % (f, n))) for f in LOGS):
        n += 1
    for f in LOGS:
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
        raise InputError("trim: %s.restart missing" % base)
    sizes = {}
    with open(base + ".sizes") as fh:
        for line in fh:
            p = line.split(None, 1)
            if len(p) == 2 and p[1].strip() != "total":
                sizes[os.path.basename(p[1].strip())] = int(p[0])
    for name, n in sizes.items():
        path = os.path.join(out, name)
        if not os.path.exists(path) or os.path.getsize(path) < n:
            raise InputError("trim: %s is shorter than at the checkpoint (%d bytes)" % (path, n))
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


def postprocess(out, events=True):
    """cdem.post curve (+ events, zoom 0.6, if events.txt exists), their log lines muted."""
    with contextlib.redirect_stdout(io.StringIO()):
        post.curve(out)
        if events and os.path.exists(os.path.join(out, "events.txt")):
            post.events(out, zoom=0.6)


def summarise(out, wall, gen_wall=None):
    """run.json: counts, steps, time step, wall times, peak load, sigma_N, CMOD at peak,
    quasi-static warnings, failures (results.txt, meta.txt, summary.txt); returns it."""
    res = lammps_io.read_keyvalue(os.path.join(out, "results.txt"))
    meta = lammps_io.read_keyvalue(os.path.join(out, "meta.txt"))
    sp = os.path.join(out, "summary.txt")
    s = lammps_io.read_keyvalue(sp) if os.path.exists(sp) else {}
    row = {k: meta.get(k) for k in ("size", "material", "bond", "rmin", "rmax")}
    row.update({
        "natoms": res.get("natoms"), "nbonds": meta.get("nbonds"), "vplaten": res.get("vplaten"),
        "dt": res.get("dt"), "steps": res.get("steps"), "nprocs": res.get("nprocs"),
        "wall_lammps_s": wall, "wall_loop_s": res.get("wall_s"), "generate_s": gen_wall,
        "peak_force_N": res.get("peak_force"), "P_max_N": s.get("P_max"),
        "sigma_N_MPa": s.get("sigma_N_MPa"), "CMOD_peak_m": s.get("CMOD_peak"),
        "disp_peak_m": res.get("disp_peak"), "F_end_over_P0": s.get("F_end_over_P0"),
        "stop_reason": res.get("stop_reason")})
    row.update({k: res.get(k) for k in ("qs_warnings_ke", "qs_warnings_balance", "n_tension",
                                         "n_shear", "n_softening_broken")})
    with open(os.path.join(out, "run.json"), "w") as fh:
        json.dump(row, fh, indent=1)
    return row


__all__ = ["DECK", "generate", "run", "keep_logs", "read_state", "trim_to_checkpoint",
           "postprocess", "summarise", "RunError"]
