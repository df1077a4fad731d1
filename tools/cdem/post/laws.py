"""Size-effect laws over several runs: Bazant's law (beam depth D), the aggregate size law."""
import json
import os

import numpy as np

from . import analysis, lammps_io
from ..errors import InputError
from .folder import MM, csv_column, log, read_csv
from .bending import curve

#: maximum aggregate size (m) of the study's materials (doc/theory/specimens_measurement.md#aggregate-grading, 2.7)
D_MAX = {"M02": 0.002, "C05": 0.00525, "C10": 0.0105, "C20": 0.021,
         "concrete16": 0.016}


def beam_result(outdir, recompute=False):
    """(D, sigma_N, meta) of a beam folder; runs `curve` if summary.txt is missing."""
    sp = os.path.join(outdir, "summary.txt")
    if not os.path.exists(sp) or recompute:
        curve(outdir)
    s = lammps_io.read_keyvalue(sp)
    if "sigma_N" not in s:
        raise InputError("%s: no sigma_N (meta.txt incomplete?)" % sp)
    return float(s["D"]), float(s["sigma_N"]), s


def sizeeffect(outdirs=(), *, csv=None, E=None, ft=None, alpha0=None, span_ratio=None, out=None,
               recompute=False):
    """Bazant size-effect fit over beams (folders or a CSV of D, sigma_N): sizeeffect.json,
    .txt, .png in ``out``."""
    from . import plots
    metas = []
    if csv:
        rows = read_csv(csv)
        D = csv_column(rows, ["D", "D_m", "D_mm"], [1, 1, 1e-3])
        sig = csv_column(rows, ["sigma_N", "sigma_N_Pa", "sigma_N_MPa"], [1, 1, 1e6])
    else:
        if not outdirs:
            raise InputError("give beam output folders or --csv")
        D, sig = [], []
        for o in outdirs:
            d, s, m = beam_result(o, recompute)
            D.append(d)
            sig.append(s)
            metas.append(m)
        D, sig = np.array(D), np.array(sig)
    alpha0, span = alpha0, span_ratio
    if metas and alpha0 is None:
        a = [float(m["a0"]) / float(m["D"]) for m in metas]
        sr = [float(m["S"]) / float(m["D"]) for m in metas]
        if max(a) - min(a) > 1e-6 or max(sr) - min(sr) > 1e-6:
            log("warning: beams are not geometrically similar (a0/D %s, S/D %s)" % (a, sr))
        alpha0, span = float(np.mean(a)), float(np.mean(sr))
    alpha0 = 0.2 if alpha0 is None else alpha0
    span = 3.0 if span is None else span
    E = E
    if E is None:
        Es = [float(m["E"]) for m in metas if "E" in m]
        E = Es[0] if Es else None
    fit = analysis.size_effect_fit(D, sig, E=E, alpha0=alpha0, span_ratio=span, ft=ft)
    out = out or (os.path.dirname(os.path.abspath(csv)) if csv else ".")
    os.makedirs(out, exist_ok=True)
    with open(os.path.join(out, "sizeeffect.json"), "w") as fh:
        json.dump(fit, fh, indent=1)
    lines = ["Bazant size-effect fit, %d beams (alpha0 = %.4g, S/D = %.4g)" % (
        len(D), alpha0, span),
        "regression 1/sigma_N^2 = A D + C: A = %.6g 1/(Pa^2 m), C = %.6g 1/Pa^2, r = %.5f"
        % (fit["A"], fit["C"], fit["rvalue"]),
        "B f_t = %.4g MPa, D0 = %.4g mm" % (fit["Bft"] * 1e-6, fit["D0"] * MM),
        "g(alpha0) = %.5g, g'(alpha0) = %.5g, g/g' = %.5f (Guinea et al. 1998, "
        "normalised to sigma_N = 3PS/(2b(D-a0)^2))" % (fit["g0"], fit["dg0"],
                                                        fit["g0"] / fit["dg0"]),
        "c_f = %.4g mm" % (fit["cf"] * MM)]
    if fit["Gf"] is not None:
        lines.append("E = %.4g GPa: G_f = %.4g N/m, K_IC = %.4g MPa m^0.5" % (
            E * 1e-9, fit["Gf"], fit["KIC"] * 1e-6))
    else:
        lines.append("G_f, K_IC, l_ch: need E (--E or E in meta.txt)")
    if fit["lch"] is not None:
        lines.append("f_t = %.4g MPa: l_ch = %.4g mm" % (ft * 1e-6, fit["lch"] * MM))
    if fit["beta"] is not None:
        lines.append("brittleness beta = " + ", ".join(
            "%.3g (D = %.0f mm)" % (b, d * MM) for b, d in zip(fit["beta"], D)))
    if not fit["valid"]:
        lines.append("WARNING: A <= 0 or C <= 0: no size effect of Bazant type in these data")
    with open(os.path.join(out, "sizeeffect.txt"), "w") as fh:
        fh.write("\n".join(lines) + "\n")
    plots.plot_size_effect(fit, os.path.join(out, "sizeeffect.png"))
    for ln in lines:
        log(ln)


def aggsize(outdirs=(), *, csv=None, a0=None, out=None, recompute=False):
    """Aggregate size-effect law (same D, varying d_max): aggsize.json, .png in ``out``."""
    a0_given = a0
    from . import plots
    if csv:
        rows = read_csv(csv)
        d = csv_column(rows, ["d_max", "d_max_m", "d_max_mm"], [1, 1, 1e-3])
        sig = csv_column(rows, ["sigma_N", "sigma_N_Pa", "sigma_N_MPa"], [1, 1, 1e6])
        try:
            a0 = csv_column(rows, ["a0", "a0_m", "a0_mm"], [1, 1, 1e-3])
        except InputError:
            a0 = None
    else:
        if not outdirs:
            raise InputError("give beam output folders or --csv")
        d, sig, a0 = [], [], []
        for o in outdirs:
            _, s, m = beam_result(o, recompute)
            dm = m.get("d_max")
            if dm is None:
                mat = str(m.get("material", ""))
                if mat not in D_MAX:
                    raise InputError("%s: no d_max in meta.txt and unknown material %r"
                                     % (o, mat))
                dm = D_MAX[mat]
            d.append(float(dm))
            sig.append(s)
            a0.append(float(m["a0"]))
        d, sig, a0 = np.array(d), np.array(sig), np.array(a0)
    if a0_given is not None:
        a0 = np.full(d.shape, a0_given)
    if a0 is None:
        raise InputError("give --a0 (m) or an a0 column")
    fit = analysis.aggregate_size_fit(a0, d, sig)
    out = out or "."
    os.makedirs(out, exist_ok=True)
    with open(os.path.join(out, "aggsize.json"), "w") as fh:
        json.dump(fit, fh, indent=1)
    plots.plot_aggregate_size(fit, float(np.mean(a0)), os.path.join(out, "aggsize.png"))
    log("aggregate size-effect law: B f_t = %.4g MPa, n = %.4g (r = %.4f, %d points)" % (
        fit["Bft"] * 1e-6, fit["n"], fit["rvalue"], len(d)))
