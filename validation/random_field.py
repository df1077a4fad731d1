#!/usr/bin/python3
"""Random bond strengths (fix random/field) against the deterministic model: notched
C10 beams over several layout seeds, with and without a correlated strength field.

    validation/random_field.py run   --sizes D1 --seeds 1-5 [--cov 0.15 --length 0.01]
                                     [--rmin 1e-3 --rmax 2e-3] [--vplaten 0.01] [--jobs 2]
                                     [--band W --coarse-rmin R --coarse-rmax R]
    validation/random_field.py table    # -> validation/random_field.csv, random_field.png,
                                        #    random_field_sizes.csv

`run` generates each specimen (tools/generate beam --size S --material C10 --rmin --rmax
--seed N; with --band the fine radii only in a band of width W on the notch, coarser
outside, tools/generate's nested fill), runs examples/beam/in.beam on it once deterministic (params `study`) and once
with the field (params `random:<cov>:<length>`, field seed = layout seed), one 1-rank
LAMMPS process per run, `--jobs` at a time, and records each run as a row of
validation/predictions.csv (tools/postprocess row: P_max, sigma_N, CMOD at peak, FPZ
from the events, failures, wall time, the command).  `--only random|study` runs one kind.
`table` groups the rows (of the specimens and protocols run both ways) by size and params: number of
seeds, mean, sample sd and CoV of sigma_N and P_max, and writes the table and a plot of
sigma_N per seed and size; and, per params, the slope of log sigma_N against log D over all
seeds and sizes (random_field_sizes.csv).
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
RUN_ROOT = os.environ.get("CDEM_RUN_ROOT", ROOT)    # a frozen copy for long runs
sys.path.insert(0, os.path.join(ROOT, "tools"))
from cdem import run as lmprun  # noqa: E402
from cdem.post import predictions  # noqa: E402

PY = "/usr/bin/python3"
PRED_CSV = os.path.join(HERE, "predictions.csv")
TABLE_CSV = os.path.join(HERE, "random_field.csv")
PLOT = os.path.join(HERE, "random_field.png")
SIZES_CSV = os.path.join(HERE, "random_field_sizes.csv")


def seeds(text):
    out = []
    for part in text.split(","):
        a, _, b = part.partition("-")
        out += list(range(int(a), int(b or a) + 1))
    return out


def specimen(size, seed, a):
    """The specimen of a size and seed (generated once, before the runs start)."""
    res = "r%g-%g" % (a.rmin * 1e3, a.rmax * 1e3)
    extra = []
    if a.band:
        cmin, cmax = a.coarse_rmin or 2 * a.rmin, a.coarse_rmax or 2 * a.rmax
        res += "_band%g_c%g-%g" % (a.band, cmin * 1e3, cmax * 1e3)
        extra = ["--band", repr(a.band), "--coarse-rmin", repr(cmin), "--coarse-rmax", repr(cmax)]
    spec_dir = os.path.join(a.out, "specimens")
    os.makedirs(spec_dir, exist_ok=True)
    spec = os.path.join(spec_dir, "%s_C10_%s_s%d" % (size, res, seed))
    if not os.path.exists(spec + ".data"):
        subprocess.run([PY, os.path.join(RUN_ROOT, "tools", "generate"), "beam", "--size", size,
                        "--material", "C10", "--rmin", repr(a.rmin), "--rmax", repr(a.rmax),
                        "--seed", str(seed), "-q", "-o", spec] + extra, check=True)
    return spec, res


def one_run(job):
    size, seed, params, a = job
    spec, res = specimen(size, seed, a)
    tag = "det" if params == "study" else "rf"
    outdir = os.path.join(a.out, "%s_%s_%s_s%d" % (size, res, tag, seed))
    os.makedirs(outdir, exist_ok=True)
    var = {"root": RUN_ROOT, "data": spec, "outdir": outdir, "material": "C10",
           "vplaten": repr(a.vplaten), "dumps": "0"}
    if params != "study":
        var.update({"field_cov": repr(a.cov), "field_length": repr(a.length),
                    "field_seed": str(seed)})
    cmd = lmprun.lmp_command(os.path.join(RUN_ROOT, "examples", "beam", "in.beam"),
                             lmp=a.lmp, np=1, pre=["-nocite"],
                             log=os.path.join(outdir, "log.lammps"), variables=var,
                             always_mpirun=False) + ["-screen", "none"]
    p = subprocess.run(cmd, capture_output=True, text=True)
    if p.returncode != 0:
        return "%s seed %d %s: lmp failed (%d)" % (size, seed, params, p.returncode)
    predictions.row(outdir, csv_path=a.csv, material="C10", size=size, bond="parallel",
                    params=params, resolution=res, protocol="v%g" % a.vplaten, seed=seed,
                    command=" ".join(shlex.quote(c) for c in cmd))
    return "%s seed %d %s: done" % (size, seed, params)


def cmd_run(a):
    a.lmp = a.lmp or lmprun.find_lmp()
    params = "random:%g:%g" % (a.cov, a.length)
    kinds = {"random": [params], "study": ["study"], "both": ["study", params]}[a.only]
    jobs = [(size, s, p, a) for size in a.sizes.split(",") for s in seeds(a.seeds) for p in kinds]
    for size, s, _, _ in jobs:    # specimens first: two runs of a seed must not both make it
        specimen(size, s, a)
    with ThreadPoolExecutor(max_workers=a.jobs) as ex:
        for msg in ex.map(one_run, jobs):
            print(msg, flush=True)


def write_rows(path, rows):
    """rows (dicts of one shape) as a CSV file, and each as one line on stdout"""
    with open(path, "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(rows[0]), lineterminator="\n")
        w.writeheader()
        w.writerows(rows)
    for r in rows:
        print(", ".join("%s=%s" % kv for kv in r.items()))


def size_trend(rows):
    """Per params: least-squares slope of log sigma_N against log D over every seed's row
    (of the sizes run both ways), with its standard error and 95 % interval (scipy's
    linregress, Student t).  The deterministic and the field slopes differ by the
    statistical part of the size effect."""
    import numpy as np
    from scipy import stats
    from cdem.generate.specimen import BEAMS
    out = []
    for params in sorted({r["params"] for r in rows}):
        g = [r for r in rows if r["params"] == params]
        sizes = sorted({r["size"] for r in g})
        if len(sizes) < 2:
            continue
        x = np.log([BEAMS[r["size"]]["D"] for r in g])
        y = np.log([float(r["sigma_N_MPa"]) for r in g])
        fit = stats.linregress(x, y)
        half = stats.t.ppf(0.975, len(g) - 2) * fit.stderr
        out.append({"params": params, "sizes": " ".join(sizes), "n": len(g),
                    "slope": "%.4f" % fit.slope, "slope_se": "%.4f" % fit.stderr,
                    "slope_ci95": "%.4f %.4f" % (fit.slope - half, fit.slope + half)})
    return out


def cmd_table(a):
    with open(a.csv, newline="") as fh:
        rows = [r for r in csv.DictReader(fh) if r["material"] == "C10"
                and r["bond"] == "parallel"
                and (r["params"] == "study" or r["params"].startswith("random:"))]
    # only the specimens and protocols run both ways (other rows of predictions.csv, e.g.
    # a deterministic beam at another resolution, are not part of this comparison)
    both = {}
    for r in rows:
        both.setdefault((r["size"], r["resolution"], r["protocol"]), set()).add(
            r["params"] == "study")
    rows = [r for r in rows if len(both[(r["size"], r["resolution"], r["protocol"])]) == 2]
    groups = {}
    for r in rows:
        groups.setdefault((r["size"], r["resolution"], r["protocol"], r["params"]), []).append(r)
    out = []
    for (size, res, prot, params), g in sorted(groups.items()):
        sN = [float(r["sigma_N_MPa"]) for r in g]
        P = [float(r["P_max_kN"]) for r in g]
        sd = statistics.stdev(sN) if len(sN) > 1 else float("nan")
        out.append({"size": size, "resolution": res, "protocol": prot, "params": params,
                    "seeds": " ".join(sorted((r["seed"] for r in g), key=int)),
                    "n": len(g), "sigma_N_mean_MPa": "%.4f" % statistics.mean(sN),
                    "sigma_N_sd_MPa": "%.4f" % sd, "sigma_N_cov": "%.4f" % (sd / statistics.mean(sN)),
                    "P_max_mean_kN": "%.4f" % statistics.mean(P),
                    "FPZ_mean_mm": "%.1f" % statistics.mean(float(r["FPZ_mm"]) for r in g),
                    "wall_mean_s": "%.0f" % statistics.mean(float(r["wall_s"]) for r in g)})
    write_rows(a.table, out)
    trend = size_trend(rows)
    if trend:
        write_rows(a.sizes, trend)
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(6, 4))
    sizes = sorted({(r["size"], r["resolution"]) for r in rows})
    kinds = sorted({r["params"] for r in rows})
    for k, params in enumerate(kinds):
        for i, (size, res) in enumerate(sizes):
            g = [r for r in rows if (r["size"], r["resolution"]) == (size, res)
                 and r["params"] == params]
            x = [i + (k - (len(kinds) - 1) / 2) * 0.2] * len(g)
            ax.plot(x, [float(r["sigma_N_MPa"]) for r in g], "o", mfc="none",
                    color="C%d" % k, label=params if i == 0 else None)
            if g:
                m = statistics.mean(float(r["sigma_N_MPa"]) for r in g)
                ax.plot([x[0] - 0.08, x[0] + 0.08], [m, m], "-", color="C%d" % k, lw=2)
    ax.set_xticks(range(len(sizes)))
    ax.set_xticklabels(["%s\n%s" % (sz, res.replace("_", " ")) for sz, res in sizes], fontsize=7)
    ax.set_ylabel("sigma_N (MPa)")
    ax.set_title("C10 beams: layout seeds, deterministic vs random strengths\n(bars: means)")
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(a.plot, dpi=120)
    print("wrote", a.table, a.plot)


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = p.add_subparsers(dest="cmd", required=True)
    r = sub.add_parser("run")
    r.add_argument("--sizes", default="D1")
    r.add_argument("--seeds", default="1-5")
    r.add_argument("--cov", type=float, default=0.15)
    r.add_argument("--length", type=float, default=0.01)
    r.add_argument("--rmin", type=float, default=1e-3)
    r.add_argument("--rmax", type=float, default=2e-3)
    r.add_argument("--band", type=float, help="fine radii only in a band of this width (m)")
    r.add_argument("--coarse-rmin", type=float, help="outside the band (default 2 rmin)")
    r.add_argument("--coarse-rmax", type=float, help="outside the band (default 2 rmax)")
    r.add_argument("--vplaten", type=float, default=0.01)
    r.add_argument("--only", choices=("both", "random", "study"), default="both")
    r.add_argument("--jobs", type=int, default=2)
    r.add_argument("--lmp")
    r.add_argument("--out", default=os.path.join(ROOT, "out", "random_field"))
    r.add_argument("--csv", default=PRED_CSV)
    t = sub.add_parser("table")
    t.add_argument("--csv", default=PRED_CSV)
    t.add_argument("--table", default=TABLE_CSV)
    t.add_argument("--plot", default=PLOT)
    t.add_argument("--sizes", default=SIZES_CSV, help="size trend per params (log-log slope)")
    a = p.parse_args(argv)
    (cmd_run if a.cmd == "run" else cmd_table)(a)


if __name__ == "__main__":
    main()
