"""Compression prisms: stress-strain curve, chord modulus, Poisson's ratio."""
import math
import os

import numpy as np

from . import analysis, lammps_io
from ..errors import InputError
from .folder import log, meta_float, read_curve, read_meta


def modulus(outdir, *, height=None, width=None, b=None, disp_col="disp", force_col="force",
            lat_col=None, eps1=5e-5, frac2=0.4):
    """Stress-strain (stress_strain.csv/.png), chord modulus and Poisson's ratio
    (modulus.txt) of a compression run; height/width/b override meta.txt H/W/b."""
    from . import plots
    o = outdir
    meta = read_meta(o)
    # compression tests may report the force with either sign (the analysis flips it)
    cols = (disp_col,) + ((lat_col,) if lat_col else ())
    curve = read_curve(o, force_col, sign=False, also=cols)
    for k in cols:
        if k not in curve:
            raise InputError("%s: no %s column (columns: %s)" % (
                os.path.join(o, "curve.txt"), k, " ".join(curve.columns)))
    H = height or meta.get("H") or meta.get("L")
    W = width or meta.get("W") or meta.get("D")
    t = b or meta.get("b")
    if not (H and W and t):
        raise InputError("need --height, --width, --b (or H/W/b in meta.txt)")
    H = meta_float({"height": H}, "height")
    W = meta_float({"width": W}, "width")
    t = meta_float({"b": t}, "b")
    for k, v in (("height", H), ("width", W), ("thickness b", t)):
        if not (math.isfinite(v) and v > 0):
            raise InputError("%s: specimen %s = %g must be > 0" % (o, k, v))
    strain, stress = analysis.stress_strain_from_curve(curve[disp_col],
                                                       curve[force_col], H, W * t)
    cm = analysis.chord_modulus(strain, stress, eps1, frac2)
    res = {"E": cm["E"], "E_GPa": cm["E"] * 1e-9, "peak_stress": cm["peak"],
           "peak_stress_MPa": cm["peak"] * 1e-6, "strain_at_peak": cm["eps_peak"],
           "eps1": cm["eps1"], "sig1": cm["sig1"], "eps2": cm["eps2"], "sig2": cm["sig2"]}
    cols = {"strain": strain, "stress_Pa": stress}
    if lat_col:
        lat = -np.asarray(curve[lat_col], float) / W   # expansion -> negative
        nu = analysis.poisson_ratio(strain, lat, stress, eps1, frac2)
        res["poisson"] = nu
        cols["lateral_strain"] = lat
    lammps_io.write_keyvalue(os.path.join(o, "modulus.txt"), res, comments=[
        "chord modulus between strain %g and %g x peak stress; SI units" % (eps1, frac2),
        "stress = force/(width b), strain = disp/height (compression positive)"])
    lammps_io.write_csv(os.path.join(o, "stress_strain.csv"), cols)
    plots.plot_stress_strain(strain, stress, os.path.join(o, "stress_strain.png"), cm,
                             title="peak %.3g MPa, E = %.3g GPa%s" % (
                                 cm["peak"] * 1e-6, cm["E"] * 1e-9,
                                 ", nu = %.3f" % res["poisson"] if "poisson" in res else ""))
    log("%s: peak = %.4g MPa, chord E = %.4g GPa%s" % (
        o, cm["peak"] * 1e-6, cm["E"] * 1e-9,
        ", nu = %.4f" % res["poisson"] if "poisson" in res else ""))
