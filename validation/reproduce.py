#!/usr/bin/python3
"""Reproduce the study's model values with its own parameter sets (potentials/*.params,
unchanged): generate each calibration specimen at the study's radii with a chosen
packing procedure, run its deck with a chosen loading protocol over several seeds, and
record every run.

    validation/reproduce.py run  --procedure NAME [--tests a,b] [--seeds 1,2,3] [--jobs 2]
    validation/reproduce.py table [--procedure NAME ...]   # -> validation/reproduction.csv
    validation/reproduce.py plot --procedure NAME [...] [--seed 1] [--tests a,b] [--png F]   # -> validation/*.png
    validation/reproduce.py poisson [--procedure NAME ...]  # -> validation/poisson_vs_load.csv
    validation/reproduce.py status                         # -> validation/reproduction_status.csv

A procedure is a named set of generator options (PROCEDURES below) plus the deck's
protocol; `run` appends one row per run and quantity to validation/reproduction_runs.csv
(with the command lines that made it) and keeps the run folders in out/reproduction/.
`table` writes validation/reproduction.csv: mean and sample sd over the seeds of each
(procedure, test, quantity), next to the study's model value (validation/study_model.csv).
`status` reads that table for the procedure chosen (CHOSEN below) and the earlier choice
(EARLIER), and says which of the study's values each reproduces within the issue's
tolerances (STATUS_TOL).
Runs are independent single-rank LAMMPS processes, `--jobs` of them at a time (on a 2-core
machine two 1-rank runs give more runs per hour than one 2-rank run).
"""
import argparse
import csv
import os
import shlex
import statistics
import subprocess
import sys
from concurrent.futures import ThreadPoolExecutor

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
#: decks, generator and material files are read from RUN_ROOT (default: this checkout);
#: set CDEM_RUN_ROOT to a frozen copy to keep edits of the working tree out of long runs
RUN_ROOT = os.environ.get("CDEM_RUN_ROOT", ROOT)
sys.path.insert(0, os.path.join(ROOT, "tools"))
from cdem import run as lmprun  # noqa: E402
from cdem.errors import InputError  # noqa: E402
from cdem.post import analysis, derive, lammps_io  # noqa: E402

PY = "/usr/bin/python3"
RUNS_CSV = os.path.join(HERE, "reproduction_runs.csv")
TABLE_CSV = os.path.join(HERE, "reproduction.csv")
STUDY_CSV = os.path.join(HERE, "study_model.csv")
RUN_FIELDS = ["procedure", "material", "test", "quantity", "unit", "seed", "value", "natoms",
              "packing_fraction", "steps", "wall_s", "stop_reason", "generate_command",
              "lammps_command"]

#: packing procedures: generator options (the study's radii are per test below)
PROCEDURES = {
    # stress-free packing, radii uniform in number, phi 0.83 (the project's default)
    "number083": dict(gen=["--radius-dist", "number", "--phi", "0.83"], protocol="study"),
    # stress-free packing, equal solid area per radius interval, phi 0.83
    "volume083": dict(gen=["--radius-dist", "volume", "--phi", "0.83"], protocol="study"),
    # ... with frictionless platens and supports (PFC walls carry the friction one gives them)
    "volume083_mu0": dict(gen=["--radius-dist", "volume", "--phi", "0.83"], protocol="study",
                          vars=["-var", "mu_plat", "0"]),
    # bending supports: rollers / flat walls; the notch of generator 1.0 (4 rmax, aggregates
    # clear of it) -- for the sensitivity study
    "number083_roller": dict(gen=["--radius-dist", "number", "--phi", "0.83"], protocol="study",
                             vars=["-var", "supports", "roller"]),
    "number083_wall": dict(gen=["--radius-dist", "number", "--phi", "0.83"], protocol="study",
                           vars=["-var", "supports", "wall"]),
    "number083_roller_notch8": dict(gen=["--radius-dist", "number", "--phi", "0.83",
                                         "--notch-width", "8e-3", "--aggregates-avoid-notch"],
                                    protocol="study", vars=["-var", "supports", "roller"]),
    "volume083_roller": dict(gen=["--radius-dist", "volume", "--phi", "0.83"], protocol="study",
                             vars=["-var", "supports", "roller"]),
    # ... with the bond gap tolerance halved (0.05 rmin)
    "volume083_gap005": dict(gen=["--radius-dist", "volume", "--phi", "0.83", "--gap-tol", "0.05"],
                             protocol="study"),
    # ... 0.02 rmin: bonds nearly only between touching particles
    "volume083_gap002": dict(gen=["--radius-dist", "volume", "--phi", "0.83", "--gap-tol", "0.02"],
                             protocol="study"),
    # ... with the Brazilian disc between curved jaws of radius 1.5 R (ISRM) instead of
    # flat platens (the deck's platen variable; the other decks ignore it)
    "volume083_jaw": dict(gen=["--radius-dist", "volume", "--phi", "0.83"], protocol="study",
                          vars=["-var", "platen", "jaw"]),
    # volume-uniform radii packed at the particle count the study states for the specimen
    # (the packing fraction follows; above jamming the most overlapped particles go)
    "volume_count": dict(gen=["--radius-dist", "volume", "--count", "{count}"], protocol="study"),
    # volume083 with the decks' speed knobs: every particle at least as heavy as one of the
    # test's largest radius ({rmax}: dt x rmax/rmin), and/or the time-step factor 1.3
    # (doc/examples.md, "Quasi-static loading"). Both together need the cap raised
    # (dtf_floor_max, default 1.2): with every mass equal, 1.3 is inside the band where the
    # local damping leaves a fast mode alive, and the concrete16 cylinder came out 7 %
    # stiffer (doc/theory/motion_damping.md, "Stable time step"); measured, not for use
    "volume083_floor": dict(gen=["--radius-dist", "volume", "--phi", "0.83"], protocol="study",
                            vars=["-var", "mfloor", "{rmax}"]),
    # ... with frictionless platens (the floor's specimens): the platen friction's share of
    # the cylinder/cube ratio
    "volume083_floor_mu0": dict(gen=["--radius-dist", "volume", "--phi", "0.83"], protocol="study",
                                vars=["-var", "mfloor", "{rmax}", "-var", "mu_plat", "0"]),
    # ... with the bond gap tolerance doubled (0.2 rmin): at radii 0.25-0.5 mm the same
    # absolute tolerance (50 um) as 0.1 rmin gives at the first mortar's 0.5-0.75 mm; the
    # same packing with more bonds (4.29 -> 4.54 per particle on the M02 cube)
    "volume083_floor_gap02": dict(gen=["--radius-dist", "volume", "--phi", "0.83", "--gap-tol", "0.2"],
                                  protocol="study", vars=["-var", "mfloor", "{rmax}"]),
    # ... with the platens 5x slower (0.002 m/s each): the 40 mm cube at about the strain
    # rate that 0.01 m/s gives the 220 mm cylinder; is the cylinder/cube ratio a rate effect?
    "volume083_floor_v0.002": dict(gen=["--radius-dist", "volume", "--phi", "0.83"],
                                   protocol="study",
                                   vars=["-var", "mfloor", "{rmax}", "-var", "vplaten", "0.002"]),
    # ... the same without the floor (paired with volume083: the bending prism)
    "volume083_gap02": dict(gen=["--radius-dist", "volume", "--phi", "0.83", "--gap-tol", "0.2"],
                            protocol="study"),
    # ... denser: phi 0.85 (above the jamming of a stress-free packing, the generator
    # shrinks the overlapped particles), with the floor: does the coordination close the
    # modulus gap of the 0.25-0.5 mm specimens?
    "volume085_floor": dict(gen=["--radius-dist", "volume", "--phi", "0.85"], protocol="study",
                            vars=["-var", "mfloor", "{rmax}"]),
    # ... with the contact as the two particles' springs in series (k_n = E* t in 2D for
    # any radii; the study writes its contact so) instead of the min-radius form
    "volume083_floor_series": dict(gen=["--radius-dist", "volume", "--phi", "0.83"],
                                   protocol="study",
                                   vars=["-var", "mfloor", "{rmax}", "-var", "contact", "series"]),
    # ... the floor at twice the smallest radius (dt x 2, as the floor at rmax gives at
    # radii 0.25-0.5 mm), to measure that step on the 0.5-0.75 mm cylinder
    "volume083_floor2x": dict(gen=["--radius-dist", "volume", "--phi", "0.83"], protocol="study",
                              vars=["-var", "mfloor", "{2rmin}"]),
    "volume083_dtf1.3": dict(gen=["--radius-dist", "volume", "--phi", "0.83"], protocol="study",
                             vars=["-var", "dtf", "1.3"]),
    # ... the floor with 1.2, the decks' cap before it was measured here (the concrete16
    # cylinder came out 10 % stronger: the cap is now 1.0)
    "volume083_floor_dtf1.2": dict(gen=["--radius-dist", "volume", "--phi", "0.83"],
                                   protocol="study",
                                   vars=["-var", "mfloor", "{rmax}", "-var", "dtf", "1.2",
                                         "-var", "dtf_floor_max", "1.2"]),
    "volume083_floor_dtf1.3": dict(gen=["--radius-dist", "volume", "--phi", "0.83"],
                                   protocol="study",
                                   vars=["-var", "mfloor", "{rmax}", "-var", "dtf", "1.3",
                                         "-var", "dtf_floor_max", "1.3"]),
}


#: which procedure's rows stand for a study value: (material, test, quantity) -> procedure.
#: CHOSEN (25 December): bonds within 50 um at each parameter set's own radii, i.e. 0.1 rmin
#: at 0.5-0.75 mm (the first mortar, concrete16: the generator's default) and 0.2 rmin at
#: 0.25-0.5 mm (M02, C10); the 110 x 220 cylinders and the M02 cube with the mass floor.
#: The direct-tension elongation is the middle half's (the study measures the specimen,
#: not the plates' travel).
_V, _F, _G, _FG = "volume083", "volume083_floor", "volume083_gap02", "volume083_floor_gap02"
#: (material, test, quantity) -> (chosen procedure, earlier choice: 0.1 rmin at every radii)
STATUS_ROWS = {
    ("first_mortar", "compression", "strength"): (_V, _V),
    ("first_mortar", "compression", "E"): (_V, _V),
    ("first_mortar", "compression", "poisson"): (_V, _V),
    ("first_mortar", "direct_tension", "strength"): (_V, _V),
    ("first_mortar", "direct_tension", "gauge_elongation_at_peak"): (_V, _V),
    ("concrete16", "compression", "strength"): (_V, _V),
    ("concrete16", "compression", "E"): (_V, _V),
    ("concrete16", "brazilian", "strength"): (_V, _V),
    ("M02", "compression_cube40", "strength"): (_FG, _V),
    ("M02", "compression_cylinder110x220", "strength"): (_FG, _F),
    ("M02", "compression_cylinder110x220", "E"): (_FG, _F),
    ("M02", "bending_prism40x40x160", "peak_force"): (_G, _V),
    ("C10", "compression_cylinder110x220", "strength"): (_FG, _F),
    ("C10", "compression_cylinder110x220", "E"): (_FG, _F),
    ("C10", "brazilian", "strength"): (_G, _V),
}
CHOSEN = {k: v[0] for k, v in STATUS_ROWS.items()}
EARLIER = {k: v[1] for k, v in STATUS_ROWS.items()}
#: the issue's tolerances on the mean of three seeds, %
STATUS_TOL = {"strength": 5.0, "peak_force": 5.0, "E": 10.0, "gauge_elongation_at_peak": 10.0,
              "poisson": 25.0}
STATUS_CSV = os.path.join(HERE, "reproduction_status.csv")


def procedure_gen(proc, study_count):
    """Generator options of a procedure; '{count}' becomes the study's particle count."""
    out = []
    for x in PROCEDURES[proc]["gen"]:
        if x == "{count}":
            if not study_count:
                raise SystemExit(f"procedure {proc} needs the study's particle count of the test")
            x = str(study_count)
        out.append(x)
    return out

#: test -> material, test name, generator arguments, deck, deck variables, quantities
#: (quantity name of validation/study_model.csv, results.txt key, scale, unit)
R1 = ["--rmin", "0.5e-3", "--rmax", "0.75e-3"]      # the first mortar's series
R2 = ["--rmin", "0.25e-3", "--rmax", "0.5e-3"]      # the size-effect series (M02, C10)


def m02_rect(w_mm, h_mm):
    """An M02 rectangle W x H mm at the size-effect series' radii between the platens
    (label cube<W> if square, else rect<W>x<H>; its E has no study value)."""
    label = f"cube{w_mm}" if w_mm == h_mm else f"rect{w_mm}x{h_mm}"
    return dict(material="M02", test=f"compression_{label}", params="M02",
                gen=["rect", "--width", "%g" % (w_mm * 1e-3), "--height", "%g" % (h_mm * 1e-3)] + R2,
                deck="calibration/in.compression", vars=["-var", "specimen", label],
                q=[("strength", "strength", 1e-6, "MPa"), (f"E_{label}", "E", 1e-9, "GPa")])


TESTS = {
    "first_mortar_compression": dict(
        material="first_mortar", test="compression", count=1137, params="modified_mortar",
        gen=["rect", "--width", "0.04", "--height", "0.04"] + R1, deck="calibration/in.compression",
        vars=["-var", "specimen", "cube40"],
        q=[("strength", "strength", 1e-6, "MPa"), ("E", "E", 1e-9, "GPa"),
           ("poisson", "poisson", 1.0, "-")]),
    "first_mortar_direct_tension": dict(
        material="first_mortar", test="direct_tension", count=35029, params="modified_mortar",
        gen=["tension"] + R1, deck="calibration/in.tension", vars=[],
        # displacement_at_peak: of the plates (the whole 450 mm); gauge_elongation_at_peak:
        # over the middle half (L_gauge = H/2), the study's measuring length is not stated
        q=[("strength", "strength", 1e-6, "MPa"),
           ("displacement_at_peak", "disp_at_peak", 1e6, "um"),
           ("gauge_elongation_at_peak", "gauge_elong_at_peak", 1e6, "um")]),
    "concrete16_compression": dict(
        material="concrete16", test="compression", count=17118, params="concrete16",
        gen=["cylinder"] + R1, deck="calibration/in.compression", vars=["-var", "specimen", "cylinder110x220"],
        q=[("strength", "strength", 1e-6, "MPa"), ("E", "E", 1e-9, "GPa")]),
    "concrete16_brazilian": dict(
        material="concrete16", test="brazilian", count=6828, params="concrete16",
        gen=["disc"] + R1, deck="calibration/in.brazilian", vars=[],
        q=[("strength", "strength", 1e-6, "MPa")]),
    "M02_compression_cube40": m02_rect(40, 40),
    # the cube's width at the cylinder's slenderness 2: does the cylinder/cube ratio come
    # from the slenderness (platen confinement) or from the size (110 against 40 mm)?
    "M02_compression_rect40x80": m02_rect(40, 80),
    # the size effect at slenderness 1 (20, 40, 80 mm squares) and 2 (20 x 40, 40 x 80,
    # the 110 x 220 cylinder)
    "M02_compression_cube20": m02_rect(20, 20),
    "M02_compression_cube80": m02_rect(80, 80),
    "M02_compression_rect20x40": m02_rect(20, 40),
    "M02_compression_cylinder110x220": dict(
        material="M02", test="compression_cylinder110x220", count=49627, params="M02",
        gen=["cylinder"] + R2, deck="calibration/in.compression", vars=["-var", "specimen", "cylinder110x220"],
        q=[("strength", "strength", 1e-6, "MPa"), ("E", "E", 1e-9, "GPa")]),
    "M02_bending_prism40x40x160": dict(
        material="M02", test="bending_prism40x40x160", count=13134, params="M02",
        gen=["prism"] + R2, deck="calibration/in.prism_bending", vars=[],
        q=[("peak_force", "peak_force", 1e-3, "kN")]),
    "C10_compression_cylinder110x220": dict(
        material="C10", test="compression_cylinder110x220", count=46428, params="C10",
        gen=["cylinder"] + R2, deck="calibration/in.compression", vars=["-var", "specimen", "cylinder110x220"],
        q=[("strength", "strength", 1e-6, "MPa"), ("E", "E", 1e-9, "GPa")]),
    # the D1 beam at radii 1-2 mm and 0.01 m/s: the cheapest beam, for the sensitivity to
    # what the study leaves open (supports, notch)
    "C10_D1_beam_r1-2": dict(
        material="C10", test="beam_D1_r1-2_v0.01", params="C10",
        gen=["beam", "--size", "D1", "--rmin", "1e-3", "--rmax", "2e-3"], deck="beam/in.beam",
        vars=["-var", "vplaten", "0.01"],
        q=[("peak_force", "peak_force", 1e-3, "kN"), ("cmod_at_peak", "cmod_peak", 1e6, "um"),
           ("tension_failures", "n_tension", 1.0, "-")]),
    "C10_brazilian": dict(
        material="C10", test="brazilian", count=19639, params="C10",
        gen=["disc"] + R2, deck="calibration/in.brazilian", vars=[],
        q=[("strength", "strength", 1e-6, "MPa")]),
}


def procedure_vars(proc, t):
    """Deck variables of a procedure; '{rmax}' becomes the test's largest radius, '{2rmin}'
    twice its smallest."""
    g = t["gen"]
    radius = {"{rmax}": g[g.index("--rmax") + 1] if "--rmax" in g else None,
              "{2rmin}": "%g" % (2 * float(g[g.index("--rmin") + 1])) if "--rmin" in g else None}
    out = []
    for x in PROCEDURES[proc].get("vars", []):
        if x in radius:
            if radius[x] is None:
                raise SystemExit(f"procedure {proc} needs {x[1:-1].lstrip('2')} in the generator options of the test")
            x = radius[x]
        out.append(x)
    return out


def lmp_path():
    return lmprun.find_lmp()


def one_run(name, proc, seed, lmp, outroot, extra_vars, reuse=False, quantities=None, np_=1,
            resume=False, wall_limit=None):
    """One run of a test (generating its specimen if missing) and its rows.  np_ > 1 runs
    it with mpirun; resume: a run folder with a checkpoint (-var restart_every K) and no
    results continues from it (the deck's -var resume 1, log log.lammps.<n>); its rows carry
    the command of the uninterrupted run, which gives the same result.  wall_limit (s): the
    run pauses at its first checkpoint after it (-var wall_limit), without rows; --resume
    continues it."""
    wl = ["-var", "wall_limit", str(wall_limit)] if wall_limit else []
    t = TESTS[name]
    p = PROCEDURES[proc]
    d = os.path.join(outroot, proc, f"{name}_s{seed}")
    os.makedirs(d, exist_ok=True)
    spec = os.path.join(d, "specimen")
    gcmd = ([PY, os.path.join(RUN_ROOT, "tools", "generate")] + t["gen"] + procedure_gen(proc, t.get("count"))
            + ["--material", t["params"], "--seed", str(seed), "-q", "-o", spec])
    if not os.path.exists(spec + ".data"):
        subprocess.run(gcmd, check=True, cwd=ROOT)
    lcmd = lmprun.lmp_command(
        os.path.join(RUN_ROOT, "examples", t["deck"]), lmp=lmp, np=np_,
        mpirun="mpirun" if np_ > 1 else None,
        variables={"root": RUN_ROOT, "data": spec, "outdir": d, "material": t["params"],
                   "protocol": p["protocol"], "dumps": "0"},
        args=t["vars"] + procedure_vars(proc, t) + extra_vars
        + ["-log", os.path.join(d, "log.lammps"), "-screen", "none"])
    res_path = os.path.join(d, "results.txt")
    old = lammps_io.read_keyvalue(res_path) if reuse and os.path.exists(res_path) else {}
    ck = os.path.join(d, "checkpoint.state")
    resumed = False
    if old.get("stop_reason"):       # --reuse: the finished run's results, not a new run
        r = lmprun.RunResult(cmd=lcmd, returncode=0, wall_s=float(old.get("wall_s", "nan")))
    elif resume and os.path.exists(ck) and not os.path.exists(res_path):
        n = 1
        while os.path.exists(os.path.join(d, f"log.lammps.{n}")):
            n += 1
        rcmd = lmprun.lmp_command(
            os.path.join(RUN_ROOT, "examples", t["deck"]), lmp=lmp, np=np_,
            mpirun="mpirun" if np_ > 1 else None,
            variables={"root": RUN_ROOT, "outdir": d, "resume": "1"},
            args=wl + ["-log", os.path.join(d, f"log.lammps.{n}"), "-screen", "none"])
        print(f"[reproduce] {proc} {name} seed {seed}: resuming {d}", flush=True)
        r = lmprun.run(rcmd, cwd=ROOT, capture=True)
        resumed = True
    else:
        at = lcmd.index("-log")       # the limit is run-time only: not in the rows' command
        r = lmprun.run(lcmd[:at] + wl + lcmd[at:], cwd=ROOT, capture=True)
    wall = r.wall_s
    rows = []
    if r.returncode == 0 and os.path.exists(res_path):
        try:        # peak_force, strength, ... (the decks write the raw outputs only)
            derive.derive_deck(os.path.join(ROOT, "examples", t["deck"]), d)
        except InputError as e:
            print(f"[reproduce] {proc} {name} seed {seed}: no derived quantities ({e})", flush=True)
    if r.returncode == 0 and not os.path.exists(res_path) and os.path.exists(ck) and wl:
        print(f"[reproduce] {proc} {name} seed {seed}: paused at its checkpoint (wall limit "
              f"{wall_limit} s), no rows yet: --resume continues {d}", flush=True)
        return rows
    if r.returncode != 0 or not os.path.exists(res_path):
        print(f"[reproduce] {proc} {name} seed {seed}: FAILED (exit {r.returncode}), see {d}",
              flush=True)
        return rows
    res = lammps_io.read_keyvalue(res_path)
    if resumed:     # the loop's wall time, with the earlier processes' (results.txt)
        wall = float(res.get("wall_s", wall))
    meta = lammps_io.read_keyvalue(os.path.join(d, "meta.txt"))
    if "strain_at_peak" in res and float(meta.get("L_gauge", 0) or 0) > 0:
        res["gauge_elong_at_peak"] = float(res["strain_at_peak"]) * float(meta["L_gauge"])
    import json
    with open(spec + ".json") as fh:
        st = json.load(fh)["stats"]
    def rel(c):   # paths relative to the checkout, lmp as "lmp"
        out = []
        for x in c:
            for base in (RUN_ROOT, ROOT):
                if x.startswith(base + "/"):
                    x = os.path.relpath(x, base)
                    break
                if x == base:
                    x = "."
                    break
            out.append(shlex.quote("lmp" if x == lmp else x))
        return " ".join(out)
    for qname, key, sc, unit in t["q"]:
        if quantities and qname not in quantities:
            continue
        v = res.get(key)
        rows.append(dict(procedure=proc, material=t["material"], test=t["test"], quantity=qname,
                         unit=unit, seed=seed,
                         value="" if v is None else "%.6g" % (float(v) * sc),
                         natoms=st["natoms"], packing_fraction="%.4f" % st["packing_fraction"],
                         steps=res.get("steps", ""), wall_s="%.0f" % wall,
                         stop_reason=res.get("stop_reason", ""),
                         generate_command=rel(gcmd), lammps_command=rel(lcmd)))
    print(f"[reproduce] {proc} {name} seed {seed}: "
          + ", ".join(f"{x['quantity']} {x['value']} {x['unit']}" for x in rows)
          + f" ({st['natoms']} particles, {wall:.0f} s)", flush=True)
    return rows


def append_rows(rows):
    new = not os.path.exists(RUNS_CSV)
    with open(RUNS_CSV, "a", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=RUN_FIELDS)
        if new:
            w.writeheader()
        for r in rows:
            w.writerow(r)


def cmd_run(a):
    lmp = lmp_path()
    tests = a.tests.split(",") if a.tests else list(TESTS)
    for t in tests:
        if t not in TESTS:
            raise SystemExit(f"unknown test {t!r}: use {', '.join(TESTS)}")
    for p in a.procedure:
        if p not in PROCEDURES:
            raise SystemExit(f"unknown procedure {p!r}: use {', '.join(PROCEDURES)}")
    seeds = [int(s) for s in a.seeds.split(",")]
    jobs = [(t, p, s) for t in tests for p in a.procedure for s in seeds]
    extra = []
    for kv in a.var or []:
        k, v = kv.split("=", 1)
        extra += ["-var", k, v]
    with ThreadPoolExecutor(max_workers=a.jobs) as ex:
        futs = [ex.submit(one_run, t, p, s, lmp, a.out, extra, a.reuse,
                          a.quantities.split(",") if a.quantities else None, a.np, a.resume,
                          a.wall_limit)
                for t, p, s in jobs]
        for f in futs:
            append_rows(f.result())
    return 0


def cmd_table(a):
    with open(RUNS_CSV) as fh:
        runs = list(csv.DictReader(fh))
    study = {}
    with open(STUDY_CSV) as fh:
        for r in csv.DictReader(fh):
            study[(r["material"], r["test"], r["quantity"])] = r["study_model"]
    groups = {}
    for r in runs:
        if a.procedure and r["procedure"] not in a.procedure:
            continue
        if r["value"] == "":
            continue
        k = (r["procedure"], r["material"], r["test"], r["quantity"], r["unit"])
        groups.setdefault(k, {})[r["seed"]] = float(r["value"])   # the latest row per seed
    out = []
    for (proc, mat, test, q, unit), vals in sorted(groups.items()):
        v = list(vals.values())
        # the study's displacement at the tensile peak against both our measures of it
        qs = "displacement_at_peak" if q == "gauge_elongation_at_peak" else q
        sm = study.get((mat, test, qs), study.get((mat, "compression", q)) if q == "E" else None)
        out.append(dict(material=mat, test=test, quantity=q, unit=unit, seeds=len(v),
                        mean="%.4g" % statistics.mean(v),
                        sd="%.2g" % statistics.stdev(v) if len(v) > 1 else "",
                        study_model=sm or "", procedure=proc))
    with open(TABLE_CSV, "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=["material", "test", "quantity", "unit", "seeds", "mean",
                                           "sd", "study_model", "procedure"])
        w.writeheader()
        w.writerows(out)
    for r in out:
        dev = ""
        if r["study_model"]:
            dev = "%+.1f %%" % (100 * (float(r["mean"]) / float(r["study_model"]) - 1))
        print(f"{r['procedure']:10s} {r['material']:13s} {r['test']:28s} {r['quantity']:22s} "
              f"{r['mean']:>8s} +- {r['sd']:6s} {r['unit']:4s} (n {r['seeds']})  "
              f"study {r['study_model']:6s} {dev}")
    return 0


def cmd_status(a):
    """Each study value against the mean of the chosen procedure's (and the earlier
    choice's) seeds in reproduction.csv: deviation, tolerance, within -> STATUS_CSV."""
    with open(TABLE_CSV) as fh:
        table = {(r["procedure"], r["material"], r["test"], r["quantity"]): r
                 for r in csv.DictReader(fh)}
    rows = []
    for name, mapping in (("chosen", CHOSEN), ("earlier", EARLIER)):
        devs = []
        for (mat, test, q), proc in mapping.items():
            r = table.get((proc, mat, test, q))
            if r is None or not r["study_model"]:
                raise SystemExit(f"status: no row {proc} {mat} {test} {q} with a study value "
                                 f"in {TABLE_CSV} (run `table` first)")
            dev = 100 * (float(r["mean"]) / float(r["study_model"]) - 1)
            tol = STATUS_TOL[q]
            devs.append(abs(dev))
            rows.append(dict(set=name, material=mat, test=test, quantity=q, unit=r["unit"],
                             seeds=r["seeds"], mean=r["mean"], sd=r["sd"],
                             study_model=r["study_model"], deviation_pct="%+.1f" % dev,
                             tolerance_pct="%g" % tol, within=int(abs(dev) <= tol and
                                                                  int(r["seeds"]) >= 3),
                             procedure=proc))
        n_in = sum(x["within"] for x in rows if x["set"] == name)
        print(f"{name}: {n_in} of {len(mapping)} study values within tolerance on >= 3 seeds; "
              f"mean |deviation| {statistics.mean(devs):.1f} %")
    with open(STATUS_CSV, "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    for r in rows:
        print(f"{r['set']:8s} {r['material']:13s} {r['test']:28s} {r['quantity']:25s} "
              f"{r['mean']:>8s} (n {r['seeds']}) study {r['study_model']:6s} "
              f"{r['deviation_pct']:>6s} % (tol {r['tolerance_pct']}) {'in' if r['within'] else 'out'}")
    print(STATUS_CSV)
    return 0

def cmd_plot(a):
    """One seed per test: stress (compression, tension) or splitting stress (Brazilian) or
    force (bending) against the platen travel, for each procedure -> validation/*.png."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    done = lambda p, t: os.path.exists(os.path.join(a.out, p, f"{t}_s{a.seed}", "results.txt"))
    tests = [t for t in (a.tests.split(",") if a.tests else TESTS) if any(done(p, t) for p in a.procedure)]
    if not tests:
        raise SystemExit("no run folders to plot")
    n = len(tests)
    fig, axs = plt.subplots(1, n, figsize=(4.2 * n, 3.6), squeeze=False)
    for ax, t in zip(axs[0], tests):
        for p in a.procedure:
            d = os.path.join(a.out, p, f"{t}_s{a.seed}")
            if not done(p, t):      # finished runs only
                continue
            c = lammps_io.read_columns(os.path.join(d, "curve.txt"))
            m = lammps_io.read_keyvalue(os.path.join(d, "meta.txt"))
            deck = TESTS[t]["deck"]
            if deck in ("calibration/in.compression", "calibration/in.tension"):
                y = c["force"] / (float(m["W"]) * float(m["b"])) * 1e-6
                x = c["disp"] / float(m["H"]) * 1e3
                ax.set_xlabel("platen strain (1e-3)")
                ax.set_ylabel("stress (MPa)")
            elif deck == "calibration/in.brazilian":
                y = 2 * c["force"] / (3.141592653589793 * float(m.get("D", m.get("H"))) * float(m["b"])) * 1e-6
                x = c["disp"] * 1e3
                ax.set_xlabel("platen travel (mm)")
                ax.set_ylabel("2F/(pi D b) (MPa)")
            else:
                y = c["force"] * 1e-3
                x = c["disp"] * 1e6
                ax.set_xlabel("platen travel (um)")
                ax.set_ylabel("force (kN)")
            ax.plot(x, y, label=p)
        ax.set_title(t.replace("_", " "), fontsize=9)
        ax.legend(fontsize=7)
        ax.grid(alpha=0.3)
    fig.tight_layout()
    path = a.png or os.path.join(HERE, f"reproduction_curves_seed{a.seed}.png")
    fig.savefig(path, dpi=110)
    print(path)
    return 0


POISSON_CSV = os.path.join(HERE, "poisson_vs_load.csv")
POISSON_FRACS = (0.2, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9)


def cmd_poisson(a):
    """Poisson's ratio of the compression runs against the load level where it is read:
    the chord of the mid-height gauges (lateral over axial strain) from axial strain 5e-5
    to each fraction of the peak on the rising branch (the decks report 0.4), per run ->
    validation/poisson_vs_load.csv; mean and sd over the seeds on stdout."""
    rows = []
    for proc in sorted(os.listdir(a.out)):
        if a.procedure and proc not in a.procedure:
            continue
        for t in sorted(TESTS):
            if TESTS[t]["deck"] != "calibration/in.compression":
                continue
            for seed in range(1, 100):
                d = os.path.join(a.out, proc, f"{t}_s{seed}")
                if not os.path.exists(os.path.join(d, "results.txt")):
                    continue
                c = lammps_io.read_columns(os.path.join(d, "curve.txt"))
                m = lammps_io.read_keyvalue(os.path.join(d, "meta.txt"))
                W, b, Lg = (float(m[k]) for k in ("W", "b", "L_gauge"))
                stress = c["force"] / (W * b)
                eps, lat = c["gauge"] / Lg, -c["lat"] / W
                for f in POISSON_FRACS:
                    try:
                        nu = analysis.poisson_ratio(eps, lat, stress, frac2=f)
                    except ValueError:
                        continue
                    rows.append(dict(procedure=proc, test=t, seed=seed, fraction_of_peak=f,
                                     poisson="%.4f" % nu))
    if not rows:
        raise SystemExit("no finished compression runs under " + a.out)
    with open(POISSON_CSV, "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(rows[0]), lineterminator="\n")
        w.writeheader()
        w.writerows(rows)
    groups = {}
    for r in rows:
        groups.setdefault((r["procedure"], r["test"], r["fraction_of_peak"]), []).append(
            float(r["poisson"]))
    for (proc, t, f), v in sorted(groups.items()):
        sd = statistics.stdev(v) if len(v) > 1 else float("nan")
        print(f"{proc:18s} {t:30s} chord to {f:.1f} x peak: {statistics.mean(v):.3f} +- {sd:.3f} (n {len(v)})")
    print(POISSON_CSV)
    return 0


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    sub = p.add_subparsers(dest="cmd", required=True)
    r = sub.add_parser("run")
    r.add_argument("--procedure", action="append", required=True)
    r.add_argument("--tests", default=None)
    r.add_argument("--seeds", default="1,2,3")
    r.add_argument("--jobs", type=int, default=2)
    r.add_argument("--out", default=os.path.join(ROOT, "out", "reproduction"))
    r.add_argument("--var", action="append", help="NAME=VALUE passed to every deck")
    r.add_argument("--reuse", action="store_true",
                   help="a run whose results.txt is complete is read, not run again")
    r.add_argument("--np", type=int, default=1, help="MPI ranks per run (mpirun -np)")
    r.add_argument("--resume", action="store_true",
                   help="a run folder with a checkpoint and no results continues from it "
                        "(write checkpoints with --var restart_every=K)")
    r.add_argument("--wall-limit", type=float, default=None,
                   help="s of wall time per run: it pauses at its first checkpoint after it "
                        "(with --var restart_every=K); --resume continues it")
    r.add_argument("--quantities", help="comma-separated: only these rows (with --reuse: "
                   "add a quantity to finished runs)")
    t = sub.add_parser("table")
    t.add_argument("--procedure", action="append")
    g = sub.add_parser("plot")
    g.add_argument("--procedure", action="append", required=True)
    g.add_argument("--seed", type=int, default=1)
    g.add_argument("--tests", default=None, help="comma-separated: only these tests")
    g.add_argument("--png", default=None, help="output file (default validation/reproduction_curves_seed<N>.png)")
    g.add_argument("--out", default=os.path.join(ROOT, "out", "reproduction"))
    q = sub.add_parser("poisson")
    q.add_argument("--procedure", action="append")
    q.add_argument("--out", default=os.path.join(ROOT, "out", "reproduction"))
    sub.add_parser("status")
    a = p.parse_args(argv)
    return {"run": cmd_run, "table": cmd_table, "plot": cmd_plot, "poisson": cmd_poisson,
            "status": cmd_status}[a.cmd](a)


if __name__ == "__main__":
    sys.exit(main())
