"""Brazilian discs: splitting strength, Hondros stress comparison, splitting size law."""
import json
import math
import os

import numpy as np

from . import analysis, lammps_io
from ..errors import InputError
from .folder import (MM, atom_files, csv_column, log, meta_float, read_csv, read_curve,
                     read_meta)


def brazilian(outdirs=(), *, diameter=None, b=None, thickness=1.0, arc_deg=15.0, step=None,
              hondros_fraction=0.5, circles=10, circle_radius=None, method="corrected",
              no_hondros=False, size_csv=None, out=None):
    """Splitting strength (brazilian.txt) of each folder, the Hondros comparison
    (hondros.csv/.png; thickness: model t), and the size law of ``size_csv``."""
    from . import plots
    out_rows = []
    for o in outdirs:
        meta = read_meta(o)
        curve = read_curve(o)
        Dd = diameter if diameter is not None else meta_float(meta, "D", 0.0)
        t = b if b is not None else meta_float(meta, "b", 0.0)
        if not Dd or not t:
            raise InputError("%s: need disc diameter and thickness (meta D, b or options)" % o)
        for k, v in (("diameter D", Dd), ("thickness b", t)):
            if not (math.isfinite(v) and v > 0):
                raise InputError("%s: disc %s = %g must be > 0" % (o, k, v))
        ipk, Fp = analysis.peak(curve["force"])
        fs = analysis.splitting_strength(Fp, Dd, t)
        res = {"F_peak": Fp, "splitting_strength": fs, "splitting_strength_MPa": fs * 1e-6,
               "D": Dd, "b": t}
        if "step" in curve:
            res["step_peak"] = int(curve["step"][ipk])
        lammps_io.write_keyvalue(os.path.join(o, "brazilian.txt"), res,
                                 comments=["splitting strength 2 F / (pi D t), SI units"])
        log("%s: F_peak = %.4g N, splitting strength = %.4g MPa" % (o, Fp, fs * 1e-6))
        out_rows.append((o, meta.get("material", ""), fs))
        apath = atom_files(o)
        if apath and not no_hondros:
            snaps = lammps_io.read_dump_custom(apath)
            if not snaps:
                continue
            target = step if step is not None else (
                int(curve["step"][ipk] * hondros_fraction) if "step" in curve else None)
            if target is None:
                a = snaps[-1]
            else:
                a = lammps_io.nearest_snapshot(snaps, target)
            if not all(k in a for k in ("c_s[1]", "c_s[2]", "radius")):
                log("atoms.txt lacks c_s[1], c_s[2] or radius: no Hondros comparison")
                continue
            # force at that snapshot
            if "step" in curve:
                j = int(np.argmin(np.abs(curve["step"] - a.timestep)))
                F = float(curve["force"][j])
            else:
                F = Fp
            r = a["radius"]
            cx = 0.5 * (np.min(a["x"] - r) + np.max(a["x"] + r))
            cy = 0.5 * (np.min(a["y"] - r) + np.max(a["y"] + r))
            R = 0.5 * Dd
            rc = circle_radius or R / 12.0
            rho = np.linspace(-1, 1, 2 * circles + 1)
            rho = rho[np.abs(rho) * R <= R - rc]
            S = {"xx": a["c_s[1]"], "yy": a["c_s[2]"], "xy": a.get("c_s[4]")}
            tm = thickness
            cv = np.column_stack([np.full(rho.shape, cx), cy + rho * R])
            ch = np.column_stack([cx + rho * R, np.full(rho.shape, cy)])
            rv = analysis.circle_stress(a["x"], a["y"], r, S, cv, rc, tm, method)
            rh = analysis.circle_stress(a["x"], a["y"], r, S, ch, rc, tm, method)
            # stresses are per model thickness tm; F is for thickness b:
            # normalise by F_model/(pi R tm) = F/(pi R b)
            norm = F / (math.pi * R * t)
            alpha = math.radians(arc_deg) / 2.0
            sim_v = {"rho": rho, "xx": rv["xx"] / norm, "yy": rv["yy"] / norm}
            sim_h = {"rho": rho, "xx": rh["xx"] / norm, "yy": rh["yy"] / norm}
            plots.plot_hondros(sim_v, sim_h, alpha, os.path.join(o, "hondros.png"),
                               title="step %d, F = %.4g N (%.0f %% of peak)" % (
                                   a.timestep, F, 100 * F / Fp))
            hv = analysis.hondros(rho, F, R, t, alpha)
            hh = analysis.hondros_horizontal(rho, F, R, t, alpha)
            lammps_io.write_csv(os.path.join(o, "hondros.csv"), {
                "rho": rho, "v_sxx_Pa": rv["xx"], "v_syy_Pa": rv["yy"],
                "v_sxx_hondros_Pa": hv[0], "v_syy_hondros_Pa": hv[1],
                "h_sxx_Pa": rh["xx"], "h_syy_Pa": rh["yy"],
                "h_sxx_hondros_Pa": hh[0], "h_syy_hondros_Pa": hh[1]})
            log("%s: Hondros comparison at step %d -> hondros.png" % (o, a.timestep))
    if size_csv:
        rows = read_csv(size_csv)
        d = csv_column(rows, ["d_max", "d_max_m", "d_max_mm"], [1, 1, 1e-3])
        sig = csv_column(rows, ["sigma_N", "sigma_N_Pa", "sigma_N_MPa", "strength_MPa"],
                   [1, 1, 1e6, 1e6])
        fit = analysis.brazilian_size_fit(d, sig)
        out = out or os.path.dirname(os.path.abspath(size_csv))
        with open(os.path.join(out, "brazilian_size.json"), "w") as fh:
            json.dump(fit, fh, indent=1)
        plots.plot_brazilian_size(fit, os.path.join(out, "brazilian_size.png"))
        log("Brazilian size law: B f_t = %.4g MPa, d0 = %.4g mm (rms rel. residual %.3g)"
            % (fit["Bft"] * 1e-6, fit["d0"] * MM, fit["rms_rel"]))
