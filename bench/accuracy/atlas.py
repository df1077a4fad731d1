#!/usr/bin/python3
"""What accuracy costs: one knob at a time against a stated reference (see README.md here).

    bench/accuracy/atlas.py run [--only seed,rate,...] [--np 1]   # runs what runs.csv lacks
    bench/accuracy/atlas.py collect                              # -> atlas.csv, atlas.png

`run` runs every setting of SETTINGS (a notched C10 beam D1, or the 40 mm M02 cube for the
2D-vs-3D knob) that has no row in runs.csv yet, one at a time, and appends one row per run
(particles, steps, wall time, peak force, CMOD at peak, memory, the command); an
interrupted study resumes where it stopped.  `collect` turns runs.csv (and the measured
rows of bench/speed/adaptive*.csv and bench/quasistatic/resolution.csv, marked by their
source) into atlas.csv: per setting the change of the peak and of the CMOD at peak against
the knob's reference, and the wall time; atlas.png plots |peak change| against wall time
with the Pareto front (no other setting both cheaper and closer) marked.
"""
import argparse
import csv
import glob
import os
import re
import statistics
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))
sys.path.insert(0, os.path.join(ROOT, "tools"))

from cdem import beam  # noqa: E402
from cdem import run as lmprun  # noqa: E402
from cdem.generate import GeneratorConfig, generate_files  # noqa: E402
from cdem.post import derive, lammps_io  # noqa: E402

OUT = os.path.join(ROOT, "bench", "out", "accuracy")
RUNS = os.path.join(HERE, "runs.csv")
ATLAS = os.path.join(HERE, "atlas.csv")
RUN_FIELDS = ["knob", "setting", "specimen", "seed", "particles", "bonds", "steps", "dt",
              "nprocs", "peak_kN", "cmod_peak_um", "strength_MPa", "E_GPa", "wall_s",
              "mem_MB", "stop_reason", "command"]
ATLAS_FIELDS = ["knob", "setting", "specimen", "seed", "particles", "steps", "peak_kN",
                "peak_change_pct", "cmod_peak_change_pct", "wall_s", "wall_ratio", "mem_MB",
                "reference", "source"]

# The base of the beam knobs: C10, D1, radii 1-2 mm, seed 2, 0.01 m/s constant, the deck's
# defaults (dtf 1, damping 0.7, friction and moments on).  Seed 2, not 1: at these radii
# seed 1 is the layout that peaks 55 % above the other seeds.
BASE = dict(size="D1", rmin=1e-3, rmax=2e-3, seed=2, vplaten=0.01, vars={}, gen={})
R = "r1-2"


def beam_setting(knob, setting, reference, **kw):
    s = dict(BASE, kind="beam", knob=knob, setting=setting, reference=reference)
    s["vars"] = dict(BASE["vars"], **kw.pop("vars", {}))
    s["gen"] = dict(BASE["gen"], **kw.pop("gen", {}))
    s.update(kw)
    return s


#: the seeds of the paired deck-knob comparisons (the first is the base's)
PAIRED_SEEDS = (2, 3, 4)

SETTINGS = (
    # the layout scatter every other change is read against
    [beam_setting("seed", "seed%d" % k, "mean of seeds 1-5", seed=k) for k in (1, 2, 3, 4, 5)]
    # resolution (radii); reference the finest run here
    + [beam_setting("resolution", "r%g-%g" % (lo * 1e3, hi * 1e3), "r0.5-1", rmin=lo, rmax=hi)
       for lo, hi in ((2e-3, 4e-3), (0.75e-3, 1.5e-3), (0.5e-3, 1e-3))]
    # multi-resolution: fine 0.5-1 mm in the band, coarse 1-2 mm outside; reference uniform.
    # band_*: the first generator (band_fill independent: the band holds another layout
    # than the uniform beam); nested_*: the band cut from the uniform fine packing
    + [beam_setting("band", "%s_%s" % (pre, name), "uniform r0.5-1", rmin=0.5e-3, rmax=1e-3,
                    gen=dict(band=band, coarse_rmin=1e-3, coarse_rmax=2e-3, band_fill=fill))
       for pre, fill in (("band", "independent"), ("nested", "nested"))
       for name, band in (("auto", "auto"), ("2x_auto", 0.12))]
    + [beam_setting("band", "nested_4x_auto", "uniform r0.5-1", rmin=0.5e-3, rmax=1e-3,
                    gen=dict(band=0.24, coarse_rmin=1e-3, coarse_rmax=2e-3, band_fill="nested"))]
    # ... and a second layout (seed 3): the uniform fine beam and the two bands
    + [beam_setting("band", "uniform_s3", "uniform_s3", rmin=0.5e-3, rmax=1e-3, seed=3)]
    + [beam_setting("band", "%s_%s_s3" % (pre, name), "uniform_s3", rmin=0.5e-3, rmax=1e-3,
                    seed=3, gen=dict(band=band, coarse_rmin=1e-3, coarse_rmax=2e-3,
                                     band_fill=fill))
       for pre, fill in (("band", "independent"), ("nested", "nested"))
       for name, band in (("auto", "auto"), ("2x_auto", 0.12))]
    + [beam_setting("band", "nested_4x_auto_s3", "uniform_s3", rmin=0.5e-3, rmax=1e-3, seed=3,
                    gen=dict(band=0.24, coarse_rmin=1e-3, coarse_rmax=2e-3, band_fill="nested"))]
    # ... and a third layout (seed 4) for the nested bands of 120 and 240 mm
    + [beam_setting("band", "uniform_s4", "uniform_s4", rmin=0.5e-3, rmax=1e-3, seed=4)]
    + [beam_setting("band", "nested_%s_s4" % name, "uniform_s4", rmin=0.5e-3, rmax=1e-3,
                    seed=4, gen=dict(band=band, coarse_rmin=1e-3, coarse_rmax=2e-3,
                                     band_fill="nested"))
       for name, band in (("2x_auto", 0.12), ("4x_auto", 0.24))]
    # loading rate; reference constant 0.002 m/s (the study's)
    + [beam_setting("rate", "v%g" % v, "v0.002", vplaten=v) for v in (0.005, 0.002)]
    + [beam_setting("rate", "v0.002_adaptive", "v0.002", vplaten=0.002,
                    vars={"rate": "adaptive"})]
    # time-step factor; reference the smaller step
    + [beam_setting("dtf", "dtf0.5", "dtf0.5", vars={"dtf": 0.5})]
    # local damping; reference the study's 0.7 (= the base)
    + [beam_setting("damping", "damping%g" % d, "damping0.7", vars={"damping": d})
       for d in (0.5, 0.8)]
    # contact friction off, the platen's kept (0.5 = C10's ct_mu): friction 0 alone would
    # take the platen's too, and the deck refuses a beam that nothing holds sideways
    + [beam_setting("friction", "friction_off", "friction_on (base)",
                    vars={"friction": 0, "mu_plat": 0.5})]
    + [beam_setting("moments", "moments_off", "moments_on (base)", vars={"moments": 0})]
    # the deck knobs again on the layouts of seeds 3 and 4 (setting name + "_s<seed>"),
    # each against the base or reference run of its own seed: a paired change over three
    # seeds (2-4), which collect() averages
    + [beam_setting(knob, "%s_s%d" % (setting, k), ref % k, seed=k, **kw)
       for k in PAIRED_SEEDS[1:]
       for knob, setting, ref, kw in (
           ("rate", "v0.002", "v0.002_s%d", dict(vplaten=0.002)),
           ("rate", "v0.005", "v0.002_s%d", dict(vplaten=0.005)),
           ("dtf", "dtf0.5", "dtf0.5_s%d", dict(vars={"dtf": 0.5})),
           ("damping", "damping0.5", "seed%d", dict(vars={"damping": 0.5})),
           ("damping", "damping0.8", "seed%d", dict(vars={"damping": 0.8})),
           ("friction", "friction_off", "seed%d", dict(vars={"friction": 0, "mu_plat": 0.5})),
           ("moments", "moments_off", "seed%d", dict(vars={"moments": 0})))]
    # mass floor (doc/examples.md "Mass floor"): the disks lighter than one of radius mfloor
    # get its mass, dt grows with mfloor / rmin; each seed against its constant 0.002 m/s run
    # (a reference "knob:setting" names a run of another knob)
    + [beam_setting("mfloor", name + ("" if k == PAIRED_SEEDS[0] else "_s%d" % k),
                    "rate:v0.002" + ("" if k == PAIRED_SEEDS[0] else "_s%d" % k), seed=k,
                    vplaten=0.002, vars=dict(v, mfloor=mf))
       for k in PAIRED_SEEDS
       for name, mf, v in (("mfloor_rmax", 2e-3, {}), ("mfloor_1.5rmin", 1.5e-3, {}),
                           ("mfloor_rmax_adaptive", 2e-3, {"rate": "adaptive"}))]
    # larger time-step factors at the study's rate, against dtf 1 at constant 0.002 m/s
    + [beam_setting("dtf", name + ("" if k == PAIRED_SEEDS[0] else "_s%d" % k),
                    "rate:v0.002" + ("" if k == PAIRED_SEEDS[0] else "_s%d" % k), seed=k,
                    vplaten=0.002, vars={"dtf": f})
       for k in PAIRED_SEEDS for name, f in (("dtf1.5_v0.002", 1.5),)]
    # 2D vs 3D: the 40 mm M02 cube at radii 0.75-1.5 mm, reference the 2D square
    + [dict(kind="cube", knob="dim", setting="2D", reference="2D", dim=2, seed=1),
       dict(kind="cube", knob="dim", setting="3D", reference="2D", dim=3, seed=1)]
)
# the base itself stands for: resolution r1-2, rate v0.01, dtf1, damping0.7, friction_on,
# moments_on (collect() adds those rows from the seed-2 run)
BASE_ALIASES = [("resolution", "r1-2", "r0.5-1"), ("rate", "v0.01", "v0.002"),
                ("dtf", "dtf1", "dtf0.5"), ("damping", "damping0.7", "damping0.7"),
                ("friction", "friction_on (base)", "friction_on (base)"),
                ("moments", "moments_on (base)", "moments_on (base)")]
# ... and the base run of seed k stands for the unchanged deck knobs of that seed
SEED_ALIASES = [(k, knob, setting + "_s%d" % k, ref % k) for k in PAIRED_SEEDS[1:]
                for knob, setting, ref in (("rate", "v0.01", "v0.002_s%d"),
                                           ("dtf", "dtf1", "dtf0.5_s%d"))]
#: knobs whose settings are paired over PAIRED_SEEDS (one mean row per setting)
PAIRED_KNOBS = ("rate", "dtf", "damping", "friction", "moments", "mfloor")


def memory_mb(log):
    """The largest 'Per MPI rank memory allocation' max of a LAMMPS log (MB), or ''."""
    best = None
    with open(log) as fh:
        for line in fh:
            m = re.search(r"memory allocation \(min/avg/max\) = \S+ \| \S+ \| (\S+) Mbytes", line)
            if m:
                best = max(best or 0.0, float(m.group(1)))
    return "" if best is None else "%.1f" % best


def done():
    if not os.path.exists(RUNS):
        return set()
    with open(RUNS) as fh:
        return {(r["knob"], r["setting"]) for r in csv.DictReader(fh)}


def append(row):
    new = not os.path.exists(RUNS)
    with open(RUNS, "a", newline="") as fh:
        w = csv.DictWriter(fh, RUN_FIELDS)
        if new:
            w.writeheader()
        w.writerow(row)


def command_of(out):
    with open(os.path.join(out, "command.txt")) as fh:
        c = fh.read().strip()
    c = c.replace(lmprun.find_lmp(), "lmp").replace(ROOT + "/", "")
    return re.sub(r"(?<=-var root )%s(?= )" % re.escape(ROOT), ".", c)


def run_beam(s, np_):
    tag = "%s_%s" % (s["knob"], s["setting"])
    out = os.path.join(OUT, tag)
    gen = dict(s["gen"])
    spec = os.path.join(OUT, "specimens", "D1_C10_r%g-%g_s%d%s" % (
        s["rmin"] * 1e3, s["rmax"] * 1e3, s["seed"],
        "".join("_%s%s" % kv for kv in sorted(gen.items()))))
    if not os.path.exists(spec + ".data"):
        beam.generate(spec, s["size"], "C10", s["rmin"], s["rmax"], s["seed"], **gen)
    res = beam.run(spec, out, "C10", "parallel", s["vplaten"], np_,
                   dict(s["vars"], dumps=0), echo=False)
    beam.postprocess(out, events=False)
    row = beam.summarise(out, res.wall_s)
    return dict(particles=row["natoms"], bonds=row["nbonds"], steps=row["steps"],
                dt=row["dt"], nprocs=row["nprocs"],
                peak_kN="%.5g" % (float(row["P_max_N"]) / 1e3),
                cmod_peak_um="%.4g" % (float(row["CMOD_peak_m"]) * 1e6),
                wall_s="%.0f" % res.wall_s, mem_MB=memory_mb(os.path.join(out, "log.lammps")),
                stop_reason=row["stop_reason"], command=command_of(out),
                specimen="D1 C10 %s" % os.path.basename(spec))


def run_cube(s, np_):
    out = os.path.join(OUT, "dim_%s" % s["setting"])
    dim = s["dim"]
    spec = os.path.join(OUT, "specimens", "cube40_M02_%dd_s%d" % (dim, s["seed"]))
    if not os.path.exists(spec + ".data"):
        extra = dict(dim=3, b=0.04, phi=0.6) if dim == 3 else {}
        generate_files(GeneratorConfig(kind="rect", out=spec, material="M02", width=0.04,
                                       height=0.04, rmin=0.75e-3, rmax=1.5e-3, seed=s["seed"],
                                       **extra))
    deck = os.path.join(ROOT, "examples", "calibration",
                        "in.compression3d" if dim == 3 else "in.compression")
    res = lmprun.run_deck(deck, out, np=np_, variables={
        "root": ROOT, "data": spec, "outdir": out, "material": "M02", "dumps": 0,
        "specimen": "cube40_3d" if dim == 3 else "cube40"})
    res.check("LAMMPS")
    d = derive.derive("compression", out)
    r = lammps_io.read_keyvalue(os.path.join(out, "results.txt"))
    return dict(particles=r.get("natoms"), bonds="", steps=r.get("steps"), dt=r.get("dt"),
                nprocs=r.get("nprocs"), peak_kN="%.5g" % (float(d["peak_force"]) / 1e3),
                strength_MPa="%.4g" % (float(d["strength"]) / 1e6),
                E_GPa="%.4g" % (float(d["E"]) / 1e9), wall_s="%.0f" % res.wall_s,
                mem_MB=memory_mb(os.path.join(out, "log.lammps")),
                stop_reason=r.get("stop_reason"), command=command_of(out),
                specimen="cube40 M02 %dD r0.75-1.5" % dim)


def cmd_run(a):
    only = set(a.only.split(",")) if a.only else None
    os.makedirs(OUT, exist_ok=True)
    for s in SETTINGS:
        # runs.csv is read again before each setting and a setting another `run` process is
        # running is marked, so that two processes can share the list
        marker = os.path.join(OUT, "%s_%s.running" % (s["knob"], s["setting"]))
        if (only and s["knob"] not in only) or (s["knob"], s["setting"]) in done() \
                or os.path.exists(marker):
            continue
        print("[atlas] %s %s ..." % (s["knob"], s["setting"]), flush=True)
        open(marker, "w").close()
        try:
            row = (run_beam if s["kind"] == "beam" else run_cube)(s, a.np)
        finally:
            os.remove(marker)
        row.update(knob=s["knob"], setting=s["setting"], seed=s["seed"])
        append(row)
        print("[atlas]   %s particles, %s steps, %s s, peak %s kN" % (
            row["particles"], row["steps"], row["wall_s"], row["peak_kN"]), flush=True)
    return 0


def _f(x):
    try:
        return float(x)
    except (TypeError, ValueError):
        return None


def external_rows():
    """Measured rows of the other benchmarks: the adaptive protocol against constant
    0.002 m/s (bench/speed, D1 radii 0.75-1.5 mm, seeds 1-3), the servo rate (radii 1-2 mm)
    and the resolution series at
    0.01 m/s up to the study's radii (bench/quasistatic, seed 1)."""
    rows = []
    for path in sorted(glob.glob(os.path.join(ROOT, "bench", "speed", "adaptive*.csv"))):
        with open(path) as fh:
            for r in csv.DictReader(fh):
                # adaptive.csv: the kfrac 0.9 protocol; adaptive_variants.csv names its own
                name = r["pair"] if "_" in r["pair"] else r["pair"] + "_kfrac0.9"
                rows.append(dict(knob="rate", setting="adaptive_" + name,
                                 specimen="D1 C10 r0.75-1.5", seed=r["pair"][1:2],
                                 particles="", steps=r["steps"], peak_kN=r["peak_kN"],
                                 peak_change_pct="%.2f" % float(r["peak_change_pct"]),
                                 cmod_peak_change_pct="%.2f" % float(r["cmod_peak_change_pct"]),
                                 wall_s="%.0f" % float(r["wall_s"]),
                                 wall_ratio="%.3f" % (float(r["wall_s"]) / float(r["wall_ref_s"])),
                                 mem_MB="", reference="constant v0.002 (same seed)",
                                 source=os.path.relpath(path, ROOT)))
    # the servo rate against constant 0.002 m/s (bench/speed/servo.csv, D1 radii 1-2 mm,
    # seeds 1-3); wall times left out: those runs were paused and shared the cores
    path = os.path.join(ROOT, "bench", "speed", "servo.csv")
    if os.path.exists(path):
        with open(path) as fh:
            for r in csv.DictReader(fh):
                rows.append(dict(knob="rate", setting="servo_" + r["pair"], specimen="D1 C10 r1-2",
                                 seed=r["pair"][1:2], particles="", steps=r["steps"],
                                 peak_kN="%.5g" % float(r["peak_kN"]),
                                 peak_change_pct="%.2f" % float(r["peak_change_pct"]),
                                 cmod_peak_change_pct="%.2f" % float(r["cmod_peak_change_pct"]),
                                 wall_s="", wall_ratio="", mem_MB="",
                                 reference="constant v0.002 (same seed, %s steps)" % r["steps_ref"],
                                 source=os.path.relpath(path, ROOT)))
    path = os.path.join(ROOT, "bench", "quasistatic", "resolution.csv")
    if os.path.exists(path):
        with open(path) as fh:
            res = [r for r in csv.DictReader(fh) if r["stop_reason"].startswith("force_below")
                   and r["vplaten"] == "0.01"]
        ref = [r for r in res if r["rmin"] == "0.00025"]
        if ref:
            ref = ref[-1]
            for r in res:
                rows.append(dict(knob="resolution", setting="r%g-%g (seed 1)" % (
                    float(r["rmin"]) * 1e3, float(r["rmax"]) * 1e3),
                    specimen="D1 C10", seed=r["seed"], particles=r["natoms"], steps=r["steps"],
                    peak_kN="%.4g" % (float(r["P_max_N"]) / 1e3),
                    peak_change_pct="%.2f" % (100 * (float(r["P_max_N"]) / float(ref["P_max_N"]) - 1)),
                    cmod_peak_change_pct="%.2f" % (100 * (float(r["CMOD_peak_m"]) / float(ref["CMOD_peak_m"]) - 1)),
                    wall_s="%.0f" % float(r["wall_lammps_s"]), wall_ratio="", mem_MB="",
                    reference="r0.25-0.5 (the study's radii, seed 1)",
                    source="bench/quasistatic/resolution.csv"))
    return rows


def cmd_collect(a):
    with open(RUNS) as fh:
        runs = {(r["knob"], r["setting"]): r for r in csv.DictReader(fh)}
    ref_of = {(s["knob"], s["setting"]): s["reference"] for s in SETTINGS}
    base = runs.get(("seed", "seed2"))
    if base:
        for knob, setting, ref in BASE_ALIASES:
            runs.setdefault((knob, setting), dict(base, knob=knob, setting=setting))
            ref_of[(knob, setting)] = ref
    for k, knob, setting, ref in SEED_ALIASES:
        b = runs.get(("seed", "seed%d" % k))
        if b:
            runs.setdefault((knob, setting), dict(b, knob=knob, setting=setting))
            ref_of[(knob, setting)] = ref
    seeds = [float(r["peak_kN"]) for (k, _), r in runs.items() if k == "seed"]
    seed_cmod = [float(r["cmod_peak_um"]) for (k, _), r in runs.items() if k == "seed"]

    def reference(knob, ref):
        if ref.startswith("mean of seeds"):
            return statistics.mean(seeds), statistics.mean(seed_cmod), None
        if ref.startswith("uniform "):
            ref = ref.split()[1]
            knob = "resolution"
        if ":" in ref:
            knob, ref = ref.split(":", 1)
        r = runs.get(("seed", ref) if re.fullmatch(r"seed\d+", ref) else (knob, ref))
        if r is None:
            return None, None, None
        return _f(r["peak_kN"]), _f(r["cmod_peak_um"]), _f(r["wall_s"])

    out = []
    for (knob, setting), r in runs.items():
        ref = ref_of.get((knob, setting), "")
        pk, cm, wall = reference(knob, ref)
        val = _f(r["strength_MPa"]) if knob == "dim" else _f(r["peak_kN"])
        if knob == "dim":
            rr = runs.get(("dim", "2D"))
            pk = _f(rr["strength_MPa"]) if rr else None
            ref = "2D (strength)"
        row = dict(knob=knob, setting=setting, specimen=r["specimen"], seed=r["seed"],
                   particles=r["particles"], steps=r["steps"], peak_kN=r["peak_kN"],
                   peak_change_pct="%.2f" % (100 * (val / pk - 1)) if pk and val else "",
                   cmod_peak_change_pct="%.2f" % (100 * (_f(r["cmod_peak_um"]) / cm - 1))
                   if cm and _f(r["cmod_peak_um"]) else "",
                   wall_s=r["wall_s"],
                   wall_ratio="%.3f" % (float(r["wall_s"]) / wall) if wall else "",
                   mem_MB=r["mem_MB"], reference=ref, source="bench/accuracy/runs.csv")
        out.append(row)
    if len(seeds) > 1:
        out.append(dict(knob="seed", setting="scatter (sd of seeds 1-%d)" % len(seeds),
                        specimen="D1 C10 r1-2", seed="", particles="", steps="",
                        peak_kN="%.4g" % statistics.stdev(seeds),
                        peak_change_pct="%.2f" % (100 * statistics.stdev(seeds) / statistics.mean(seeds)),
                        cmod_peak_change_pct="%.2f" % (100 * statistics.stdev(seed_cmod) / statistics.mean(seed_cmod)),
                        wall_s="", wall_ratio="", mem_MB="",
                        reference="coefficient of variation", source="bench/accuracy/runs.csv"))
    out += paired_rows(out)
    out += external_rows()
    with open(ATLAS, "w", newline="") as fh:
        w = csv.DictWriter(fh, ATLAS_FIELDS)
        w.writeheader()
        w.writerows(out)
    plot(out)
    for r in out:
        print("%-10s %-28s %8s kN %7s %% (cmod %7s %%) %6s s  ref %s" % (
            r["knob"], r["setting"], r["peak_kN"], r["peak_change_pct"],
            r["cmod_peak_change_pct"], r["wall_s"], r["reference"]))
    return 0


def paired_rows(rows):
    """One row per deck-knob setting measured on every seed of PAIRED_SEEDS: the mean and
    sample sd of its paired changes (each against the reference run of its own seed)."""
    groups = {}
    for r in rows:
        if r["knob"] not in PAIRED_KNOBS or not r["peak_change_pct"]:
            continue
        m = re.fullmatch(r"(.*)_s(\d+)", r["setting"])
        name, seed = (m.group(1), int(m.group(2))) if m else (r["setting"], PAIRED_SEEDS[0])
        name = name.replace(" (base)", "")
        if seed in PAIRED_SEEDS and str(r["seed"]) == str(seed):
            groups.setdefault((r["knob"], name), {})[seed] = r
    out = []
    for (knob, name), by_seed in groups.items():
        if len(by_seed) < len(PAIRED_SEEDS):
            continue
        rs = [by_seed[k] for k in PAIRED_SEEDS]
        dp = [float(r["peak_change_pct"]) for r in rs]
        dc = [float(r["cmod_peak_change_pct"]) for r in rs if r["cmod_peak_change_pct"]]
        if all(abs(x) < 1e-9 for x in dp):      # the reference itself
            continue
        ratios = [float(r["wall_ratio"]) for r in rs if r["wall_ratio"]]
        out.append(dict(
            knob=knob, setting="%s (mean of seeds %s)" % (name, ",".join(map(str, PAIRED_SEEDS))),
            specimen=rs[0]["specimen"].split(" D1_")[0] + " " + R, seed="",
            particles="", steps="%.0f" % statistics.mean(float(r["steps"]) for r in rs),
            peak_kN="%.4g" % statistics.mean(float(r["peak_kN"]) for r in rs),
            peak_change_pct="%.2f" % statistics.mean(dp),
            cmod_peak_change_pct="%.2f" % statistics.mean(dc) if len(dc) == len(rs) else "",
            wall_s="%.0f" % statistics.mean(float(r["wall_s"]) for r in rs),
            wall_ratio="%.3f" % statistics.mean(ratios) if len(ratios) == len(rs) else "",
            mem_MB="",
            reference="paired, per seed against %s; sd of the peak change %.2f %%; seeds %s" % (
                rs[0]["reference"], statistics.stdev(dp),
                " / ".join("%+.2f" % x for x in dp)),
            source="bench/accuracy/runs.csv (mean)"))
    return out


def pareto(points):
    """Indices of the points (cost, error) no other point beats in both."""
    idx = sorted(range(len(points)), key=lambda i: (points[i][0], points[i][1]))
    front, best = [], float("inf")
    for i in idx:
        if points[i][1] < best:
            front.append(i)
            best = points[i][1]
    return front


def plot(rows):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    pts = [(float(r["wall_s"]), abs(float(r["peak_change_pct"])), r) for r in rows
           if r["source"] == "bench/accuracy/runs.csv" and r["wall_s"] and r["peak_change_pct"]
           and r["knob"] not in ("seed", "dim") and r["reference"] != r["setting"]
           and not r["reference"].startswith(r["setting"])]
    fig, ax = plt.subplots(figsize=(8, 5.5))
    knobs = sorted({p[2]["knob"] for p in pts})
    for k, knob in enumerate(knobs):
        sel = [p for p in pts if p[2]["knob"] == knob]
        ax.scatter([p[0] for p in sel], [max(p[1], 0.05) for p in sel], label=knob,
                   marker="osD^v<>p*h"[k % 10], s=40)
        for p in sel:
            ax.annotate(p[2]["setting"], (p[0], max(p[1], 0.05)), fontsize=7,
                        xytext=(3, 3), textcoords="offset points")
    front = pareto([(p[0], p[1]) for p in pts])
    fp = sorted((pts[i][0], max(pts[i][1], 0.05)) for i in front)
    if fp:
        ax.step([p[0] for p in fp], [p[1] for p in fp], where="post", color="k", lw=1,
                label="Pareto front")
    scatter = [r for r in rows if r["knob"] == "seed" and r["setting"].startswith("scatter")]
    if scatter:
        ax.axhline(float(scatter[0]["peak_change_pct"]), color="gray", ls="--",
                   label="seed scatter (cov)")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("wall time of the run (s, 1 rank)")
    ax.set_ylabel("|change of the peak force| against the knob's reference (%)")
    ax.set_title("D1 C10 beam, base radii 1-2 mm, seed 2, 0.01 m/s")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(os.path.join(HERE, "atlas.png"), dpi=110)


def main(argv=None):
    global RUNS
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    sub = p.add_subparsers(dest="cmd", required=True)
    q = sub.add_parser("run")
    q.add_argument("--only", help="comma-separated knobs")
    q.add_argument("--np", type=int, default=1)
    q.add_argument("--runs", default=RUNS, help="runs file (default bench/accuracy/runs.csv)")
    q = sub.add_parser("collect")
    q.add_argument("--runs", default=RUNS)
    a = p.parse_args(argv)
    RUNS = a.runs
    return {"run": cmd_run, "collect": cmd_collect}[a.cmd](a)


if __name__ == "__main__":
    sys.exit(main())
