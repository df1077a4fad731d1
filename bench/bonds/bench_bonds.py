#!/usr/bin/python3
"""Cost per bond-step of the bond styles, measured inside LAMMPS.

  /usr/bin/python3 bench/bonds/bench_bonds.py        # everything, 3 repeats: ~13 min on 2 idle cores
  options: --repeat N (default 3)  --only 3d 2d regimes  --steps-scale F
           --out DIR (raw decks and logs; default a temporary directory, removed)
           --perf (then one `perf record` per profiled case, top symbols printed)
           --max-wait S (default 30: before each run wait up to S s for other jobs to
             go idle)  --retries N (default 1: rerun when LAMMPS reports < 95 % CPU use)
           --budget S (default 840: no more waiting/retrying after S s)
  Writes results.json (all repeats, machine, load, commit) and bond_cost.png here.

Cases (see README.md in this directory for the numbers and their reading):
  3d       the bonded packing of LAMMPS' examples/bpm/impact (plate + projectile,
           fcc, create_bonds many 0-1.5, 11118 atoms, 60428 bonds, lj units),
           1000 steps of the impact run itself (projectile reaches the plate at
           step ~600) with strengths raised so that no bond breaks;
           bpm/rotational, bpm/parallel, bpm/parallel moments no, bpm/softening,
           newton_bond off, 1 and 2 ranks; bpm/parallel also newton_bond on.
  2d       hexagonal lattice of 20022 equal disks (1 mm, SI), bonded to touching
           neighbours (59501 bonds), random displacement 5 nm after the bonds are
           initialised so that they vibrate loaded, nve/sphere disc + enforce2d,
           500 steps; bpm/parallel moments yes/no, bpm/softening; 1 and 2 ranks.
  regimes  the same 2D lattice with bpm/softening driven kinematically (fix
           nve/noforce, imposed uniform velocity gradient, no rotation): elastic
           (below u_e), softening in uniaxial stretch, isotropic stretch, and
           stretch + shear (every bond's damage grows every step); and a square
           lattice (bonds along x and y only) elastic and in isotropic stretch,
           where every bond is exactly pure mode I; 200 steps.

Cost per bond-step = (Bond section of the MPI task timing breakdown, average over
ranks) / (bonds x steps): wall-clock ns, so on 2 ranks it includes the halving by
the decomposition; x ranks gives core-ns. Per particle-step = loop time / (atoms x
steps). Each case runs --repeat times, interleaved round-robin (a transient load
hits different cases in different rounds); the minimum is reported with the
spread (max - min) / min.
"""
import argparse
import json
import math
import os
import re
import shutil
import subprocess
import sys
import tempfile
import time

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.normpath(os.path.join(HERE, "..", ".."))
sys.path.insert(0, os.path.join(ROOT, "tools"))
from cdem import run as lmprun  # noqa: E402


def find_lmp():
    try:
        return lmprun.find_lmp()
    except lmprun.LmpNotFoundError as e:
        sys.exit(str(e))


# ------------------------------------------------------------------ 3D decks

# examples/bpm/impact/in.bpm.impact.rotational (LAMMPS 4Feb2025), with the bond
# style lines replaced, no breaking, thermo only at the ends, and the run length.
IMPACT = """\
units           lj
dimension       3
boundary        f f f
atom_style      bpm/sphere
special_bonds   lj 0.0 1.0 1.0 coul 0.0 1.0 1.0
newton          on {newton_bond}
comm_modify     vel yes cutoff 2.6
lattice         fcc 1.0
region          box block -25 15 -22 22 -22 22
create_box      1 box bond/types 2 extra/bond/per/atom 20 extra/special/per/atom 50
region          disk cylinder x 0.0 0.0 20.0 -0.5 0.5
create_atoms    1 region disk
group           plate region disk
region          ball sphere 8.0 0.0 0.0 6.0
create_atoms    1 region ball
group           projectile region ball
displace_atoms  all random 0.1 0.1 0.1 134598738
neighbor        1.0 bin
pair_style      gran/hooke/history 1.0 NULL 0.5 NULL 0.1 1
pair_coeff      1 1
fix             1 all nve/bpm/sphere
create_bonds    many plate plate 1 0.0 1.5
create_bonds    many projectile projectile 2 0.0 1.5
neighbor        0.3 bin
{special}
{bond}
velocity        projectile set -0.05 0.0 0.0
compute         nbond all nbond/atom
compute         tbond all reduce sum c_nbond
timestep        0.05
thermo_style    custom step ke pe c_tbond
thermo          {steps}
thermo_modify   lost ignore lost/bond ignore norm no
timer           full
run             {steps}
"""

SPECIAL_OVERLAY = "special_bonds   lj/coul 1.0 1.0 1.0"               # bpm/parallel (overlay/pair yes)
SPECIAL_EXCLUDE = "special_bonds   lj 0.0 1.0 1.0 coul 1.0 1.0 1.0"   # contact bonds (overlay/pair no)

# lj units, particle diameter 1, bond length L = R1 + R2 = 1 (touching; the
# example's fcc spacing is 1.12 with 0.1 random displacement).
# bpm/rotational: the example's stiffnesses and damping, critical loads 1e9.
ROT_COEFF = "1.0 0.2 0.02 0.02 1e9 1e9 1e9 1e9 0.1 0.2 0.002 0.002"
# bpm/parallel: kn A = Eb/L pi R^2 = 1 (= Kr above), kappa_b = 5 (= Kr/Ks),
# strengths 1e9 (never reached), phi 18, a 2 (the sloped branch of the Coulomb line).
PAR_COEFF = "1.2732395447 5.0 1.0 0.1 1e9 1e9 18 2.0 26.6"
# bpm/softening per contact: kn 1, ks 0.2, strengths 1e9 (u_e >= 1e9 never reached).
SOFT_COEFF = "stiffness 1.0 0.2 1e9 1e9 2e9 1e10 0.5"


def impact_case(style, newton_bond="off", steps=1000):
    if style == "rotational":
        special = SPECIAL_EXCLUDE
        bond = "bond_style      bpm/rotational\n" + "".join(
            f"bond_coeff      {t} {ROT_COEFF}\n" for t in (1, 2))
    elif style.startswith("parallel"):
        special = SPECIAL_OVERLAY
        extra = " moments no" if style == "parallel-nomoments" else ""
        bond = f"bond_style      bpm/parallel thickness 1.0 overlay/pair yes{extra}\n" + "".join(
            f"bond_coeff      {t} {PAR_COEFF}\n" for t in (1, 2))
    elif style == "softening":
        special = SPECIAL_EXCLUDE
        bond = "bond_style      bpm/softening thickness 1.0 overlay/pair no\n" + "".join(
            f"bond_coeff      {t} {SOFT_COEFF}\n" for t in (1, 2))
    else:
        raise ValueError(style)
    return IMPACT.format(newton_bond=newton_bond, special=special, bond=bond, steps=steps)


# ------------------------------------------------------------------ 2D decks

A = 1e-3                 # disk diameter (m)
NX, NY = 142, 141        # ~NX*NY disks
DT2 = 1.5e-9             # s, 0.2 sqrt(m / (E t)) with E = 24.5 GPa, t = 1
# study parameter sets (tests/specimens.py, type 1): M02 mortar / softening matrix
PAR2 = "18.3e9 1.77 1.0 0.1 8e6 51.3e6 18 1.0 26.6"
SOFT2 = "stiffness 24.5e9 13.84e9 1800 2000 30e-6 40e-6 0.5"

LATTICE = """\
units si
dimension 2
boundary f f p
newton on off
atom_style bpm/sphere
comm_modify vel yes
neighbor {skin} bin
{lattice}
region spec block 0 {w} 0 {h} -0.5 0.5 units box
region box block {bxlo} {bxhi} {bylo} {byhi} -1e-3 1e-3 units box
create_box 1 box bond/types 1 extra/bond/per/atom 8 extra/special/per/atom 16
create_atoms 1 region spec
set group all diameter {a}
set group all density/disc 2100
pair_style granular
pair_coeff * * hooke/deform 18.3e9 1.0 0 tangential linear_history/ratio 1.77 0.5 damping velocity
special_bonds lj/coul 0 1 1
create_bonds many all all 1 {blo} {bhi}
{special}
{bond}
compute nb all nbond/atom
compute tbond all reduce sum c_nb
compute fail all bpm/failures
timestep {dt}
thermo_style custom step ke pe c_tbond c_fail[1] c_fail[2] c_fail[3] c_fail[4]
thermo_modify norm no
timer full
"""


HEX = ("lattice custom {a} a1 1 0 0 a2 0 1.7320508075688772 0 a3 0 0 1 basis 0 0 0 "
       "basis 0.5 0.5 0 spacing 1 0.8660254037844386 1 origin 0.25 0.25 0")
SQUARE = "lattice custom {a} a1 1 0 0 a2 0 1 0 a3 0 0 1 basis 0 0 0 origin 0.5 0.5 0"


def lattice_head(style, moments=True, square=False):
    w, h = NX * A, NY * A * (1.0 if square else math.sqrt(3) / 2)
    if style == "parallel":
        special = "special_bonds lj/coul 1 1 1"
        bond = ("bond_style bpm/parallel thickness 1.0 overlay/pair yes"
                + ("" if moments else " moments no") + f"\nbond_coeff 1 {PAR2}")
    else:
        special = "special_bonds lj 0 1 1 coul 1 1 1"
        bond = f"bond_style bpm/softening thickness 1.0 overlay/pair no\nbond_coeff 1 {SOFT2}"
    lattice = (SQUARE if square else HEX).format(a=A)
    return LATTICE.format(skin=0.2 * A, a=A, w=w, h=h, lattice=lattice, bxlo=-0.2 * w, bxhi=1.2 * w,
                          bylo=-0.5 * h, byhi=1.5 * h, blo=0.99 * A, bhi=1.01 * A,
                          special=special, bond=bond, dt=DT2), w, h


def lattice_case(style, moments=True, steps=500):
    head, _, _ = lattice_head(style, moments)
    return head + f"""\
fix 1 all nve/sphere disc
fix 2 all enforce2d
thermo {steps}
run 0
# bonds now hold r0 of the perfect lattice: load them by a random displacement
displace_atoms all random 5e-9 5e-9 0 482957 units box
run {steps}
"""


# kinematic regimes of bpm/softening (u_e^n = Sn/kn = 7.35e-8 m = 7.3e-5 a,
# u_e^s = 1.45e-7 m; u_f 30 / 40 um): positions follow x(t) = (1 + G t) x0 with
# a constant velocity gradient G (fix nve/noforce, omega = 0), set after the bonds
# hold r0: start strain G0, per-step increment G dt.
REGIMES = {
    # name: (start gradient, gradient rate per step) as ((exx, eyy, eyx), ...)
    # uniaxial stretch below u_e: every bond takes the elastic fast path each step
    "elastic": ((1e-5, 0.0, 0.0), (2e-7, 0.0, 0.0)),
    # softening, uniaxial stretch in x: bonds at 0 deg pure mode I, at 60/120 deg mixed
    "uniaxial": ((1.5e-4, 0.0, 0.0), (1.4e-5, 0.0, 0.0)),
    # softening, isotropic stretch: every bond pure mode I (shear only from round-off)
    "isotropic": ((1.5e-4, 1.5e-4, 0.0), (1.4e-5, 1.4e-5, 0.0)),
    # softening, stretch + shear (uy += g x): every bond mixed mode
    "mixed": ((1.5e-4, 1.5e-4, 1.5e-4), (1.4e-5, 1.4e-5, 1.4e-5)),
    # square lattice (bonds along x and y only): isotropic stretch keeps every bond
    # direction exact, so every bond is exactly pure mode I (closed form, no shear)
    "square-elastic": ((1e-5, 1e-5, 0.0), (2e-7, 2e-7, 0.0)),
    "square-pure": ((1.5e-4, 1.5e-4, 0.0), (1.4e-5, 1.4e-5, 0.0)),
}


def regime_case(name, steps=200):
    head, w, h = lattice_head("softening", square=name.startswith("square"))
    (e0x, e0y, g0), (ex, ey, g) = REGIMES[name]
    vx, vy, vg = ex / DT2, ey / DT2, g / DT2      # 1/s
    lines = [head, "fix 1 all nve/noforce", "fix 2 all enforce2d", f"thermo {steps}", "run 0"]
    if e0x: lines.append(f"displace_atoms all ramp x 0 {e0x * w} x 0 {w} units box")
    if e0y: lines.append(f"displace_atoms all ramp y 0 {e0y * h} y 0 {h} units box")
    if g0: lines.append(f"displace_atoms all ramp y 0 {g0 * w} x 0 {w} units box")
    lines.append(f"velocity all ramp vx 0 {vx * w} x 0 {w} units box")
    if vy: lines.append(f"velocity all ramp vy 0 {vy * h} y 0 {h} sum yes units box")
    if vg: lines.append(f"velocity all ramp vy 0 {vg * w} x 0 {w} sum yes units box")
    lines.append(f"run {steps}")
    return "\n".join(lines) + "\n"


# ------------------------------------------------------------------ running

FLOAT = r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?"


def parse_log(text):
    """Measured (last) run of a LAMMPS log: loop time, ranks, steps, atoms,
    sections {name: (min, avg, max)}, first/last thermo rows as dicts."""
    i = text.rfind("Loop time of")
    if i < 0:
        raise RuntimeError("no 'Loop time' in log:\n" + text[-3000:])
    m = re.match(r"Loop time of (%s) on (\d+) procs for (\d+) steps with (\d+) atoms" % FLOAT, text[i:])
    out = {"loop": float(m.group(1)), "procs": int(m.group(2)), "steps": int(m.group(3)),
           "atoms": int(m.group(4)), "sections": {}}
    mc = re.search(r"(%s)%% CPU use" % FLOAT, text[i:])
    out["cpu_use"] = float(mc.group(1)) if mc else None
    out["cpu_frac"] = {}
    for line in text[i:].splitlines():
        mm = re.match(r"^(\w+)\s*\|\s*(%s)\s*\|\s*(%s)\s*\|\s*(%s)\s*\|" % (FLOAT, FLOAT, FLOAT), line)
        if mm:
            out["sections"][mm.group(1)] = tuple(float(mm.group(k)) for k in (2, 3, 4))
            f = [x.strip() for x in line.split("|")]
            if len(f) == 7:    # timer full: ... |%varavg| %CPU | %total
                out["cpu_frac"][mm.group(1)] = float(f[5]) / 100.0
        mo = re.match(r"^Other\s*\|\s*\|\s*(%s)" % FLOAT, line)
        if mo:
            out["sections"]["Other"] = (None, float(mo.group(1)), None)
            break
    # thermo table of the last run: header line starting with 'Step' before i
    j = text.rfind("\n   Step", 0, i)
    if j < 0:
        j = text.rfind("\nStep", 0, i)
    rows = text[j + 1:i].strip().splitlines()
    names = rows[0].split()
    data = [r.split() for r in rows[1:] if re.match(r"^\s*\d+\s", r + " ")]
    out["thermo_first"] = dict(zip(names, map(float, data[0])))
    out["thermo_last"] = dict(zip(names, map(float, data[-1])))
    return out


def run_deck(lmp, deck, np_, workdir, name):
    os.makedirs(workdir, exist_ok=True)
    with open(os.path.join(workdir, f"in.{name}"), "w") as f:
        f.write(deck)
    cmd = lmprun.lmp_command(f"in.{name}", lmp=lmp, np=np_, pre=["-nocite", "-screen", "none"],
                             log=f"log.{name}", always_mpirun=False)
    p = lmprun.run(cmd, cwd=workdir, capture=True, timeout=900)
    with open(os.path.join(workdir, f"log.{name}")) as f:
        text = f.read()
    if p.returncode != 0 or "ERROR" in text:
        raise RuntimeError(f"{name} failed ({p.returncode}):\n{p.output[-4000:]}{text[-2000:]}")
    return parse_log(text)


def metrics(r):
    nb0 = r["thermo_first"]["c_tbond"] / 2
    nb1 = r["thermo_last"]["c_tbond"] / 2
    steps, atoms, procs = r["steps"], r["atoms"], r["procs"]
    bond = r["sections"]["Bond"][1]
    m = {"bonds": nb0, "bonds_end": nb1, "atoms": atoms, "steps": steps, "procs": procs,
         "loop_s": r["loop"], "bond_s": bond, "cpu_use": r["cpu_use"],
         "bond_ns": bond / (nb0 * steps) * 1e9,
         "particle_ns": r["loop"] / (atoms * steps) * 1e9,
         # CPU time (timer full): robust against other jobs time-slicing the cores
         "bond_cpu_ns": bond * r["cpu_frac"].get("Bond", float("nan")) / (nb0 * steps) * 1e9,
         "particle_cpu_ns": r["loop"] * (r["cpu_use"] or float("nan")) / 100.0 * procs / (atoms * steps) * 1e9,
         "sections_s": {k: v[1] for k, v in r["sections"].items()}}
    for k in ("c_fail[3]", "c_fail[4]", "c_fail[1]", "c_fail[2]"):
        if k in r["thermo_last"]:
            m[k] = r["thermo_last"][k]
    return m


def busy_cores(interval=0.5):
    """Cores kept busy by anything (this script is idle while sampling)."""
    def sample():
        with open("/proc/stat") as f:
            v = [int(x) for x in f.readline().split()[1:]]
        return sum(v), v[3] + v[4]    # total, idle + iowait
    t0, i0 = sample()
    time.sleep(interval)
    t1, i1 = sample()
    return (os.cpu_count() or 1) * (1.0 - (i1 - i0) / max(1, t1 - t0))


def wait_idle(max_wait, threshold=0.25):
    """Wait (up to max_wait s) until other jobs keep less than `threshold` cores busy.
    Returns (seconds waited, busy cores at the last sample)."""
    t0 = time.time()
    b = busy_cores()
    while b > threshold and time.time() - t0 < max_wait:
        time.sleep(4.0)
        b = busy_cores()
    return time.time() - t0, b


def loadavg():
    with open("/proc/loadavg") as f:
        return f.read().split()[:3]


def build_info(lmp):
    def git(*a):
        try:
            return subprocess.run(["git", "-C", ROOT] + list(a), capture_output=True, text=True).stdout.strip()
        except OSError:
            return "?"
    st = os.stat(lmp)
    return {"commit": git("rev-parse", "--short", "HEAD"),
            "src_dirty": bool(git("status", "--porcelain", "--", "src")),
            "lmp_mtime": time.strftime("%Y-%m-%d %H:%M:%S", time.gmtime(st.st_mtime)) + " UTC"}


def machine():
    model = "?"
    with open("/proc/cpuinfo") as f:
        for line in f:
            if line.startswith("model name"):
                model = line.split(":", 1)[1].strip()
                break
    return {"nproc": os.cpu_count(), "cpu": model, "uname": " ".join(os.uname()[2:3])}


def cases(only, scale):
    s3, s2, sr = (max(1, int(round(n * scale))) for n in (1000, 500, 200))
    out = []
    if "3d" in only:
        for style in ("rotational", "parallel", "parallel-nomoments", "softening"):
            for np_ in (1, 2):
                out.append((f"3d-{style}-np{np_}", "3d", style, "off", np_, impact_case(style, "off", s3)))
        for np_ in (1, 2):
            out.append((f"3d-parallel-newton-np{np_}", "3d", "parallel", "on", np_,
                        impact_case("parallel", "on", s3)))
    if "2d" in only:
        for style, mom in (("parallel", True), ("parallel-nomoments", False), ("softening", True)):
            for np_ in (1, 2):
                out.append((f"2d-{style}-np{np_}", "2d", style, "off", np_,
                            lattice_case(style.split("-")[0], mom, s2)))
    if "regimes" in only:
        for name in REGIMES:
            out.append((f"reg-{name}-np1", "regimes", name, "off", 1, regime_case(name, sr)))
    return out


CLEAN = 95.0     # % CPU use (LAMMPS' own figure) at or above which a run had the cores to itself


def summarize(runs):
    """runs: list of metrics dicts of one case -> minimum and spread of each measure,
    over all runs, and the wall-clock minimum over the clean runs."""
    out = {}
    for f in ("bond_ns", "bond_cpu_ns", "particle_ns", "particle_cpu_ns"):
        v = [r[f] for r in runs]
        out[f] = min(v)
        out[f + "_spread"] = (max(v) - min(v)) / min(v)
        out["all_" + f] = v
        c = [r[f] for r in runs if (r["cpu_use"] or 0) >= CLEAN]
        out[f + "_clean"] = min(c) if c else None
    out["n"] = len(runs)
    out["n_clean"] = sum((r["cpu_use"] or 0) >= CLEAN for r in runs)
    best = min(runs, key=lambda r: r["bond_cpu_ns"])
    out.update({k: best[k] for k in ("bonds", "bonds_end", "atoms", "steps", "procs")})
    out.update({k: best[k] for k in best if k.startswith("c_fail")})
    out["sections_s_best"] = best["sections_s"]
    out["cpu_use"] = [r["cpu_use"] for r in runs]
    return out


ROWS3 = [("bpm/rotational (LAMMPS)", "3d-rotational"), ("bpm/parallel", "3d-parallel"),
         ("bpm/parallel moments no", "3d-parallel-nomoments"), ("bpm/softening", "3d-softening"),
         ("bpm/parallel, newton_bond on", "3d-parallel-newton")]
ROWS2 = [("bpm/parallel", "2d-parallel"), ("bpm/parallel moments no", "2d-parallel-nomoments"),
         ("bpm/softening", "2d-softening")]


def fmt_table(res):
    lines = []

    def g(key, f):
        return res.get(key, {}).get(f)

    def cell(key, f):
        v = g(key, f)
        if v is None:
            return "-"
        t = f"{v:.0f} ({100 * res[key][f + '_spread']:.0f} %)"
        wall = g(key, f.replace("_cpu", "") + "_clean")
        return t + (f"; clean {wall:.0f}" if wall else "")

    def ratio(x, y):
        return "-" if not x or not y else f"{x / y:.2f}"

    for title, rows in (("3D impact packing", ROWS3), ("2D hexagonal lattice", ROWS2)):
        k0 = rows[0][1] + "-np1"
        if k0 not in res:
            continue
        ref = k0 if rows is ROWS3 else None
        lines.append(f"\n### {title}: {res[k0]['atoms']} particles, {res[k0]['bonds']:.0f} bonds, "
                     f"{res[k0]['steps']} steps\n")
        lines.append("| style | Bond ns/bond-step, 1 rank | 2 ranks (per rank) | Bond speed-up "
                     + ("| vs bpm/rotational, 1 / 2 ranks " if ref else "")
                     + "| total ns/particle-step, 1 rank | 2 ranks (wall-equivalent) | total speed-up | Bond share, 1 rank |")
        lines.append("|---" * (9 if ref else 8) + "|")
        for label, k in rows:
            a, b = k + "-np1", k + "-np2"
            share = "-"
            if a in res:
                sec = res[a]["sections_s_best"]
                share = f"{100 * sec['Bond'] / sum(v for v in sec.values() if v):.0f} %"
            # 2 ranks, total: core-ns of both ranks / 2 = wall-equivalent on idle cores
            p2 = g(b, "particle_cpu_ns")
            p2c = g(b, "particle_ns_clean")
            p2txt = "-" if p2 is None else f"{p2 / 2:.0f}" + (f"; clean {p2c:.0f}" if p2c else "")
            rel = ""
            if ref:
                rel = (f"| {ratio(g(a, 'bond_cpu_ns'), g(ref, 'bond_cpu_ns'))} / "
                       f"{ratio(g(b, 'bond_cpu_ns'), g(ref[:-1] + '2', 'bond_cpu_ns'))} ")
            lines.append(f"| {label} | {cell(a, 'bond_cpu_ns')} | {cell(b, 'bond_cpu_ns')} | "
                         f"{ratio(g(a, 'bond_cpu_ns'), g(b, 'bond_cpu_ns'))} {rel}| "
                         f"{cell(a, 'particle_cpu_ns')} | {p2txt} | "
                         f"{ratio(g(a, 'particle_cpu_ns'), p2 / 2 if p2 else None)} | {share} |")
    regs = [k for k in res if k.startswith("reg-")]
    if regs:
        k0 = regs[0]
        lines.append(f"\n### bpm/softening regimes: 2D lattices of {res[k0]['atoms']} disks, kinematic "
                     f"loading, 1 rank, {res[k0]['steps']} steps\n")
        lines.append("| regime | bonds | Bond ns/bond-step | vs elastic | extra over elastic (ns) | bonds softening at end | broken |")
        lines.append("|---|---|---|---|---|---|---|")
        for k in regs:
            el = g("reg-square-elastic-np1" if "square" in k else "reg-elastic-np1", "bond_cpu_ns")
            v = g(k, "bond_cpu_ns")
            rel = "-" if not el else f"{v / el:.1f}x"
            extra = "-" if not el else f"{v - el:.0f}"
            lines.append(f"| {k[4:-4]} | {res[k]['bonds']:.0f} | {cell(k, 'bond_cpu_ns')} | {rel} | {extra} | "
                         f"{res[k].get('c_fail[3]', float('nan')):.0f} | {res[k].get('c_fail[4]', float('nan')):.0f} |")
    lines.append("\nns = CPU time of the section (LAMMPS `timer full`) per bond-step or particle-step, "
                 "per rank: on idle cores it equals the wall time. Minimum over the runs, in brackets "
                 "the spread (max - min)/min; 'clean' = wall-clock minimum over the runs that had the "
                 f"cores to themselves (LAMMPS CPU use >= {CLEAN:.0f} %). Speed-ups from these per-rank "
                 "figures (1 rank / 2 ranks); 2 ranks total = core-ns of both ranks / 2.")
    return "\n".join(lines)


def plot(res, path):
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        return
    order = {"3d": 0, "2d": 1, "reg": 2}
    keys = sorted((k for k in res if k.endswith("-np1")), key=lambda k: order.get(k.split("-")[0], 3))
    labels = [k[:-4] for k in keys]
    v1 = [res[k]["bond_cpu_ns"] for k in keys]
    v2 = [res.get(k[:-4] + "-np2", {}).get("bond_cpu_ns", 0) * 2 for k in keys]
    fig, ax = plt.subplots(figsize=(9, 4.5))
    y = range(len(keys))
    ax.barh([i + 0.2 for i in y], v1, 0.4, label="1 rank")
    ax.barh([i - 0.2 for i in y], v2, 0.4, label="2 ranks, core-ns (both ranks)")
    ax.set_yticks(list(y))
    ax.set_yticklabels(labels, fontsize=8)
    ax.invert_yaxis()
    ax.set_xscale("log")
    ax.set_xlim(50, 5000)
    for i, (a, b) in enumerate(zip(v1, v2)):
        ax.text(a * 1.03, i + 0.2, f"{a:.0f}", va="center", fontsize=7)
        if b:
            ax.text(b * 1.03, i - 0.2, f"{b:.0f}", va="center", fontsize=7)
    ax.set_xlabel("CPU ns per bond-step (Bond section, LAMMPS timer full)")
    ax.legend(fontsize=8)
    ax.grid(axis="x", which="both", alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=110)


def perf_profile(lmp, deck, workdir, name, top=14):
    if not shutil.which("perf"):
        print("perf not found")
        return ""
    os.makedirs(workdir, exist_ok=True)
    with open(os.path.join(workdir, f"in.{name}"), "w") as f:
        f.write(deck)
    subprocess.run(["perf", "record", "-q", "-o", f"perf.{name}", lmp, "-nocite", "-screen", "none",
                    "-in", f"in.{name}", "-log", f"log.{name}"], cwd=workdir, capture_output=True)
    rep = subprocess.run(["perf", "report", "-i", f"perf.{name}", "--no-children", "--stdio",
                          "--sort", "symbol"], cwd=workdir, capture_output=True, text=True).stdout
    lines = []
    for l in rep.splitlines():
        m = re.match(r"^\s+(\d+\.\d+%)\s+\[(.)\]\s+(.*?)\s+-?\s*-?\s*$", l)
        if m:
            lines.append(f"{m.group(1):>7s} [{m.group(2)}] {m.group(3)}")
    return "\n".join(lines[:top])


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--only", nargs="+", default=["3d", "2d", "regimes"], choices=["3d", "2d", "regimes"])
    ap.add_argument("--steps-scale", type=float, default=1.0, help="scale all run lengths (quick checks)")
    ap.add_argument("--out", default=None, help="keep decks and logs here")
    ap.add_argument("--json", default=os.path.join(HERE, "results.json"))
    ap.add_argument("--png", default=os.path.join(HERE, "bond_cost.png"))
    ap.add_argument("--perf", action="store_true")
    ap.add_argument("--merge", action="store_true",
                    help="add these runs to those already in --json (e.g. a second pass on a quieter machine)")
    ap.add_argument("--budget", type=float, default=840.0,
                    help="s of total wall time after which no more waiting or retrying")
    ap.add_argument("--max-wait", type=float, default=30.0,
                    help="before each run wait up to this many s for other jobs to go idle")
    ap.add_argument("--retries", type=int, default=1,
                    help="rerun a measurement whose LAMMPS 'CPU use' is below 95 %% (other jobs)")
    args = ap.parse_args()

    lmp = find_lmp()
    work = args.out or tempfile.mkdtemp(prefix="cdem_bench_bonds_")
    todo = cases(args.only, args.steps_scale)
    info = {"machine": machine(), "lmp": lmp.replace(os.path.expanduser("~"), "~"), "build": build_info(lmp), "load_start": loadavg(), "load_rounds": [],
            "repeat": args.repeat, "started": time.strftime("%Y-%m-%d %H:%M:%S")}
    print(f"lmp {lmp}  {info['build']}\nwork {work}\nmachine {info['machine']}  load {info['load_start']}",
          flush=True)
    t0 = time.time()
    raw = {name: [] for name, *_ in todo}
    prof = {}
    for rep in range(args.repeat):
        for name, group, style, nb, np_, deck in todo:
            tries = []
            for attempt in range(args.retries + 1):
                late = time.time() - t0 > args.budget
                waited, busy = wait_idle(0.0 if late else args.max_wait)
                m = metrics(run_deck(lmp, deck, np_, os.path.join(work, f"r{rep}"), name))
                m["waited_s"], m["busy_before"], m["attempt"] = waited, busy, attempt
                tries.append(m)
                if m["cpu_use"] is None or m["cpu_use"] >= 95.0 or late or attempt == args.retries:
                    break
                print(f"    {name}: CPU use {m['cpu_use']} % (busy machine), again", flush=True)
            m = max(tries, key=lambda t: t["cpu_use"] or 0.0)    # the least disturbed attempt
            raw[name].append(m)
            flags = " ".join(f"{k}={m[k]:.0f}" for k in m if k.startswith("c_fail"))
            print(f"[{time.time() - t0:6.0f} s] round {rep} {name:32s} bond {m['bond_ns']:8.1f} ns/bond-step"
                  f"  total {m['particle_ns']:8.1f} ns/particle-step  bonds {m['bonds']:.0f}->{m['bonds_end']:.0f} {flags}"
                  f"  cpu {m['cpu_use']} %  busy-before {busy:.2f}",
                  flush=True)
            if m["bonds_end"] != m["bonds"]:
                print(f"WARNING {name}: bonds broke during the measured run", flush=True)
        info["load_rounds"].append(loadavg())
    if args.merge and os.path.exists(args.json):
        with open(args.json) as f:
            old = json.load(f)
        for name, runs in old.get("raw", {}).items():
            raw[name] = runs + raw.get(name, [])
        info["previous_passes"] = old.get("info", {}).get("previous_passes", []) + [
            {k: v for k, v in old.get("info", {}).items() if k != "previous_passes"}]
        if not args.perf:
            prof = old.get("perf", {})
    res = {name: summarize(r) for name, r in raw.items()}
    info["load_end"] = loadavg()
    info["wall_s"] = time.time() - t0
    table = fmt_table(res)
    print(table)
    if args.perf:
        for name, deck in (("3d-parallel", impact_case("parallel", "off", 300)),
                           ("3d-rotational", impact_case("rotational", "off", 300)),
                           ("3d-softening", impact_case("softening", "off", 300)),
                           ("reg-mixed", regime_case("mixed", 100))):
            prof[name] = perf_profile(lmp, deck, os.path.join(work, "perf"), name)
            print(f"\nperf {name}:\n{prof[name]}")
    with open(args.json, "w") as f:
        json.dump({"info": info, "results": res, "raw": raw, "perf": prof}, f, indent=1)
    with open(os.path.splitext(args.json)[0] + "_tables.md", "w") as f:
        f.write(table + "\n")
    plot(res, args.png)
    print(f"\nwall {info['wall_s']:.0f} s, load start {info['load_start']} end {info['load_end']}; "
          f"wrote {args.json}, {args.png}")
    if not args.out:
        shutil.rmtree(work, ignore_errors=True)


if __name__ == "__main__":
    main()
