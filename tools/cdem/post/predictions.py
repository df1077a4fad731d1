"""One row of validation/predictions.csv per bending run (``postprocess row``).

Columns: material,size,bond,params,resolution,protocol,seed,P_max_kN,sigma_N_MPa,
CMOD_peak_mm,FPZ_mm,failures,wall_s,particles,command.  P_max and sigma_N are those of
``postprocess curve`` (RILEM self-weight term added, b of meta.txt); CMOD at the force
peak; FPZ from the failure events up to the peak (:func:`analysis.fpz_from_events`:
events within 0.1 D of mid-span, contiguous from the notch tip with gaps of at most
max(D/40, 4 rmax)); failures = bonds broken up to the end of the run (tension + shear,
or softening bonds broken); wall_s and particles from results.txt.  A row with the same
material, size, bond, params, resolution, protocol and seed is replaced.
"""
import csv
import os

import numpy as np

from . import analysis, lammps_io
from .bending import curve
from .folder import meta_float, read_curve, read_events, read_meta
from ..errors import InputError

COLUMNS = ["material", "size", "bond", "params", "resolution", "protocol", "seed", "P_max_kN",
           "sigma_N_MPa", "CMOD_peak_mm", "FPZ_mm", "failures", "wall_s", "particles", "command"]
KEY = COLUMNS[:7]


def fpz_at_peak(outdir, meta=None, c=None):
    meta = meta if meta is not None else read_meta(outdir)
    c = c if c is not None else read_curve(outdir)
    D, a0 = meta_float(meta, "D"), meta_float(meta, "a0")
    x_mid, y_bottom = meta_float(meta, "x_mid"), meta_float(meta, "y_bottom", 0.0)
    rmax = meta_float(meta, "rmax", 0.0)
    if D is None or a0 is None or x_mid is None:
        raise InputError("%s/meta.txt lacks D, a0 or x_mid: no FPZ" % outdir)
    ipk, _ = analysis.peak(c["force"])
    t_peak = float(np.asarray(c["time"], float)[ipk])
    ev = read_events(outdir)
    if ev is None or "y" not in ev:
        return {"L_fpz": 0.0, "n_events": 0}
    return analysis.fpz_from_events(ev["x"], ev["y"], ev["time"], t_peak, x_mid, y_bottom + a0,
                                    0.1 * D, max(D / 40.0, 4.0 * rmax))


def row(outdir, *, csv_path, material, size, bond, params, resolution, protocol, seed,
        command, no_selfweight=False):
    """Append (or replace) the row of the run in ``outdir`` in ``csv_path``; returns it."""
    res_path = os.path.join(outdir, "results.txt")
    if not os.path.exists(res_path):
        raise InputError("no results.txt in %s (did the run finish?)" % outdir)
    res = lammps_io.read_keyvalue(res_path)
    meta = read_meta(outdir)
    s = curve(outdir, no_selfweight=no_selfweight)
    if "P_max" not in s:
        raise InputError("%s: meta.txt lacks the beam geometry: no P_max / sigma_N" % outdir)
    f = fpz_at_peak(outdir, meta)
    fails = sum(float(res.get(k, 0) or 0) for k in ("n_tension", "n_shear", "n_softening_broken"))
    r = {"material": material, "size": size, "bond": bond, "params": params,
         "resolution": resolution, "protocol": protocol, "seed": str(seed),
         "P_max_kN": "%.4f" % (s["P_max"] * 1e-3), "sigma_N_MPa": "%.4f" % s["sigma_N_MPa"],
         "CMOD_peak_mm": "%.5f" % (s["CMOD_peak"] * 1e3), "FPZ_mm": "%.1f" % (f["L_fpz"] * 1e3),
         "failures": "%d" % fails, "wall_s": "%.0f" % float(res.get("wall_s", 0) or 0),
         "particles": "%d" % int(res.get("natoms", 0) or 0), "command": command}
    rows = []
    if os.path.exists(csv_path):
        with open(csv_path, newline="") as fh:
            rows = [x for x in csv.DictReader(fh)
                    if any(x.get(k) != r[k] for k in KEY)]
    rows.append(r)
    with open(csv_path, "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=COLUMNS, lineterminator="\n")
        w.writeheader()
        w.writerows(rows)
    return r
