#!/usr/bin/python3
"""Quasi-static loading at a bearable cost: convergence and wall-time runs of the notched
C10 beam (examples/beam/in.beam through cdem.beam, the library of tools/run_beam.py).  See README.md here.

    bench/quasistatic/bench.py rate --rmin 1e-3 --rmax 2e-3 --velocities 0.02,0.01,0.005
    bench/quasistatic/bench.py resolution --radii 2e-3:4e-3,1e-3:2e-3,0.75e-3:1.5e-3 --vplaten 0.01
    bench/quasistatic/bench.py sizes --sizes D1,D2,D3 --rmin 1e-3 --rmax 2e-3 --vplaten 0.01
    bench/quasistatic/bench.py report            # tables (markdown) + PNGs from the CSVs

Each study appends one row per run to bench/quasistatic/<study>.csv (size, material,
radii, particles, platen velocity, dt, steps, LAMMPS wall time, peak load, sigma_N, CMOD at
peak, quasi-static warnings); runs go to bench/out/quasistatic/<study>/<tag>/ (not kept in
git).  `rate` runs one specimen (same packing and mesostructure) at every velocity, so the
differences are those of the loading rate alone.
"""
import argparse
import csv
import os
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))
sys.path.insert(0, os.path.join(ROOT, "tools"))

from cdem import beam  # noqa: E402
from cdem.post import lammps_io  # noqa: E402

OUT = os.path.join(ROOT, "bench", "out", "quasistatic")
FIELDS = ["study", "tag", "size", "material", "bond", "rmin", "rmax", "natoms", "nbonds",
          "vplaten", "dt", "steps", "nprocs", "wall_lammps_s", "wall_loop_s", "generate_s", "peak_force_N",
          "P_max_N", "sigma_N_MPa", "CMOD_peak_m", "disp_peak_m", "F_end_over_P0",
          "stop_reason", "qs_warnings_ke", "qs_warnings_balance", "n_tension", "n_shear",
          "n_softening_broken", "seed", "extra"]


def append(study, row):
    path = os.path.join(HERE, study + ".csv")
    new = not os.path.exists(path)
    with open(path, "a", newline="") as fh:
        w = csv.DictWriter(fh, FIELDS, extrasaction="ignore")
        if new:
            w.writeheader()
        w.writerow(row)


def one(study, tag, data, a, vplaten, gen_wall=None, extra=None):
    out = os.path.join(OUT, study, tag)
    print("[bench] %s %s: v = %g m/s -> %s" % (study, tag, vplaten, out), flush=True)
    wall = beam.run(data, out, a.material, a.bond, vplaten, a.np, dict(extra or {}),
                    echo=not a.quiet, every=30.0).wall_s
    beam.postprocess(out, events=False)
    row = beam.summarise(out, wall, gen_wall)
    row.update(study=study, tag=tag, seed=a.seed,
               extra=" ".join("%s=%s" % kv for kv in (extra or {}).items()))
    append(study, row)
    print("[bench]   %s particles, %s steps, %.0f s, peak %.1f N" % (
        row["natoms"], row["steps"], wall, float(row["peak_force_N"])), flush=True)
    return row


def specimen(study, tag, size, a, rmin, rmax):
    prefix = os.path.join(OUT, study, "specimens", "%s_%s_r%g-%g_s%d" % (size, a.material, rmin,
                                                                           rmax, a.seed))
    gw = None
    if not os.path.exists(prefix + ".data"):
        gw = beam.generate(prefix, size, a.material, rmin, rmax, a.seed)
    return prefix, gw


def cmd_rate(a):
    data, gw = specimen("rate", "", a.size, a, a.rmin, a.rmax)
    for v in [float(x) for x in a.velocities.split(",")]:
        one("rate", "%s_r%g_v%g%s" % (a.size, a.rmin, v, a.tag), data, a, v, gw, dict(a.var))
        gw = None


def cmd_resolution(a):
    for pair in a.radii.split(","):
        lo, hi = (float(x) for x in pair.split(":"))
        data, gw = specimen("resolution", "", a.size, a, lo, hi)
        one("resolution", "%s_r%g_v%g%s" % (a.size, lo, a.vplaten, a.tag), data, a, a.vplaten,
            gw, dict(a.var))


def cmd_sizes(a):
    for size in a.sizes.split(","):
        data, gw = specimen("sizes", "", size, a, a.rmin, a.rmax)
        one("sizes", "%s_r%g_v%g%s" % (size, a.rmin, a.vplaten, a.tag), data, a, a.vplaten, gw,
            dict(a.var))


def read(study):
    path = os.path.join(HERE, study + ".csv")
    if not os.path.exists(path):
        return []
    with open(path) as fh:
        return list(csv.DictReader(fh))


def cmd_report(a):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    lines = []
    rate = read("rate")
    if rate:
        lines.append("### Loading rate (same specimen, halving the platen velocity)\n")
        lines.append("| radii (mm) | particles | v (m/s) | steps | wall (s) | P_max (kN) | "
                     "change vs 2v | sigma_N (MPa) | CMOD at peak (um) | qs warnings (KE, balance) |")
        lines.append("| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |")
        groups = {}
        for r in rate:
            groups.setdefault((r["size"], r["rmin"], r["rmax"], r["extra"]), []).append(r)
        fig, ax = plt.subplots(1, 2, figsize=(10, 4))
        for key, rows in groups.items():
            rows.sort(key=lambda r: -float(r["vplaten"]))
            prev = None
            for r in rows:
                P = float(r["P_max_N"])
                ch = "" if prev is None else "%+.1f %%" % (100 * (P - prev) / prev)
                lines.append("| %.2f-%.2f | %s | %g | %s | %.0f | %.3f | %s | %.3f | %.1f | %s, %s |" % (
                    float(r["rmin"]) * 1e3, float(r["rmax"]) * 1e3, r["natoms"],
                    float(r["vplaten"]), r["steps"], float(r["wall_lammps_s"]), P * 1e-3, ch,
                    float(r["sigma_N_MPa"]), float(r["CMOD_peak_m"]) * 1e6,
                    r["qs_warnings_ke"], r["qs_warnings_balance"]))
                prev = P
                out = os.path.join(OUT, "rate", r["tag"])
                if os.path.exists(os.path.join(out, "curve.txt")):
                    c = lammps_io.read_columns(os.path.join(out, "curve.txt"))
                    ax[0].plot(c["cmod"] * 1e3, c["force"] * 1e-3,
                               label="%s r %.2f mm, v %g m/s" % (r["size"], float(r["rmin"]) * 1e3,
                                                                float(r["vplaten"])))
            v = [float(r["vplaten"]) for r in rows]
            P = [float(r["P_max_N"]) * 1e-3 for r in rows]
            ax[1].semilogx(v, P, "o-", label="%s r %.2f-%.2f mm" % (key[0], float(key[1]) * 1e3,
                                                                     float(key[2]) * 1e3))
        ax[0].set_xlabel("CMOD (mm)")
        ax[0].set_ylabel("force P (kN)")
        ax[0].legend(fontsize=7)
        ax[0].grid(alpha=0.3)
        ax[1].set_xlabel("platen velocity (m/s)")
        ax[1].set_ylabel("P_max (kN)")
        ax[1].legend(fontsize=7)
        ax[1].grid(alpha=0.3)
        fig.tight_layout()
        fig.savefig(os.path.join(HERE, "rate.png"), dpi=120)
        lines.append("")
    for study, title in (("resolution", "Resolution (D1 C10)"), ("sizes", "Beam size")):
        rows = read(study)
        if not rows:
            continue
        lines.append("### %s\n" % title)
        lines.append("| beam | radii (mm) | particles | bonds | v (m/s) | dt (s) | steps | wall, loading loop (s) | "
                     "us / particle-step | P_max (kN) | sigma_N (MPa) |")
        lines.append("| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |")
        for r in rows:
            w, n, s = float(r["wall_lammps_s"]), float(r["natoms"]), float(r["steps"])
            if r.get("wall_loop_s"):
                w = float(r["wall_loop_s"])     # LAMMPS' own timer of the loading loop
            capped = str(r["stop_reason"]).startswith("step_cap")
            lines.append("| %s | %.2f-%.2f | %s | %s | %g | %.3g | %s%s | %.0f | %.2f | %s | %s |" % (
                r["size"], float(r["rmin"]) * 1e3, float(r["rmax"]) * 1e3, r["natoms"],
                r["nbonds"], float(r["vplaten"]), float(r["dt"]), r["steps"],
                " (capped)" if capped else "", w, 1e6 * w / (n * s),
                "-" if capped else "%.3f" % (float(r["P_max_N"]) * 1e-3),
                "-" if capped else "%.3f" % float(r["sigma_N_MPa"])))
        lines.append("")
    res = [r for r in read("resolution") + read("rate")
           if not str(r["stop_reason"]).startswith("step_cap")]
    if res:
        fig, ax = plt.subplots(figsize=(5, 4))
        for r in res:
            ax.loglog(float(r["wall_lammps_s"]), float(r["natoms"]), "o",
                      color="C0" if r["study"] == "resolution" else "C1")
            ax.annotate("v %g, r %.2g" % (float(r["vplaten"]), float(r["rmin"]) * 1e3),
                        (float(r["wall_lammps_s"]), float(r["natoms"])), fontsize=6)
        ax.set_xlabel("LAMMPS wall time (s, 2 MPI ranks)")
        ax.set_ylabel("particles")
        ax.grid(alpha=0.3, which="both")
        fig.tight_layout()
        fig.savefig(os.path.join(HERE, "cost.png"), dpi=120)
    text = "\n".join(lines)
    with open(os.path.join(HERE, "tables.md"), "w") as fh:
        fh.write(text + "\n")
    print(text)


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = p.add_subparsers(dest="cmd", required=True)

    def common(q):
        q.add_argument("--size", default="D1")
        q.add_argument("--material", default="C10")
        q.add_argument("--bond", default="parallel")
        q.add_argument("--seed", type=int, default=1)
        q.add_argument("--np", type=int, default=2)
        q.add_argument("--tag", default="", help="suffix of the run folders")
        q.add_argument("--var", nargs=2, action="append", default=[], metavar=("NAME", "VALUE"))
        q.add_argument("--quiet", action="store_true")
    q = sub.add_parser("rate")
    common(q)
    q.add_argument("--rmin", type=float, default=1e-3)
    q.add_argument("--rmax", type=float, default=2e-3)
    q.add_argument("--velocities", default="0.02,0.01,0.005")
    q.set_defaults(func=cmd_rate)
    q = sub.add_parser("resolution")
    common(q)
    q.add_argument("--radii", default="2e-3:4e-3,1e-3:2e-3,0.75e-3:1.5e-3")
    q.add_argument("--vplaten", type=float, default=0.01)
    q.set_defaults(func=cmd_resolution)
    q = sub.add_parser("sizes")
    common(q)
    q.add_argument("--sizes", default="D1,D2,D3")
    q.add_argument("--rmin", type=float, default=1e-3)
    q.add_argument("--rmax", type=float, default=2e-3)
    q.add_argument("--vplaten", type=float, default=0.01)
    q.set_defaults(func=cmd_sizes)
    q = sub.add_parser("report")
    q.set_defaults(func=cmd_report)
    a = p.parse_args(argv)
    a.func(a)
    return 0


if __name__ == "__main__":
    sys.exit(main())
