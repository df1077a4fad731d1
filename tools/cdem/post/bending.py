"""Bending runs: force-CMOD curve and sigma_N, crack-event maps, fracture process zone."""
import os

import numpy as np

from . import analysis, lammps_io
from ..errors import InputError
from .folder import (MM, atom_files, bond_files, fmt_mm, frame, geometry, log, meta_float,
                     read_curve, read_events, read_meta, stage_for_step, stages_from_curve)


def curve(outdir, *, no_selfweight=False, g_acc=analysis.G_ACC, smooth=1, D=None, L=None,
          S=None, a0=None, b=None, rho=None, gravity=None):
    """force_cmod.csv/.png, stages.csv, summary.txt (peak load, RILEM self-weight term,
    sigma_N) of a bending run; D ... gravity override meta.txt.  Returns the summary."""
    meta = read_meta(outdir)
    curve = read_curve(outdir)
    g = geometry(meta, D, L, S, a0, b, rho, gravity)
    from . import plots          # after the input checks (matplotlib is slow to load)
    F = curve["force"]
    cmod = curve["cmod"] if "cmod" in curve else curve["disp"]
    ipk, P0 = analysis.peak(F)
    summary = {"P0_max": P0}
    have_geo = all(g[k] is not None for k in ("D", "L", "S", "a0", "b"))
    if have_geo:
        if g["rho"] is None and not g["gravity"] and not no_selfweight:
            raise InputError("meta.txt lacks rho: give --rho or --no-selfweight")
        if no_selfweight:
            Pm, corr = P0, 0.0
        else:
            Pm, corr = analysis.corrected_peak_load(P0, g["S"], g["L"], g["D"], g["b"],
                                                   g["rho"], gravity=g["gravity"],
                                                   g=g_acc)
        sN = analysis.nominal_strength(Pm, g["S"], g["b"], g["D"], g["a0"])
        summary.update({"P_max": Pm, "selfweight_correction": corr, "sigma_N": sN,
                        "sigma_N_MPa": sN * 1e-6})
    else:
        log("meta.txt incomplete (D L S a0 b): peak only, no sigma_N")
    summary["CMOD_peak"] = float(cmod[ipk])
    for k in ("disp", "step", "time"):
        if k in curve:
            summary[k + "_peak"] = curve[k][ipk].item()
    summary["F_end_over_P0"] = float(F[-1] / P0) if P0 else float("nan")
    summary["gravity"] = int(g["gravity"])
    summary["selfweight_applied"] = int(have_geo and not g["gravity"] and not no_selfweight)
    for k in ("material", "size", "D", "L", "S", "a0", "b", "rho", "E"):
        if k in meta:
            summary[k] = meta[k]
    lammps_io.write_keyvalue(
        os.path.join(outdir, "summary.txt"), summary,
        comments=["concrete-dem postprocess curve: SI units (N, m, Pa, s)",
                  "P0_max measured platen peak force for thickness b; P_max with the "
                  "RILEM self-weight correction (P0_max if the run had gravity)",
                  "sigma_N = 3 P_max S / (2 b (D - a0)^2)"])
    # CSV
    names = [n for n in curve.columns]
    units = {"step": "step", "time": "time_s", "disp": "disp_m", "force": "force_N",
             "cmod": "cmod_m"}
    cols = {units.get(n, n): curve[n] for n in names}
    lammps_io.write_csv(os.path.join(outdir, "force_cmod.csv"), cols,
                        [units.get(n, n) for n in names])
    stages = stages_from_curve(curve, smooth)
    with open(os.path.join(outdir, "stages.csv"), "w") as fh:
        fh.write("label,index,step,time_s,force_N,cmod_m\n")
        for st in stages:
            i = st["index"]
            fh.write("%s,%s,%s,%s,%s,%s\n" % (
                st["label"], "" if i is None else i, "" if st["step"] is None else st["step"],
                "" if st["time"] is None else "%.10g" % st["time"],
                "" if i is None else "%.10g" % F[i], "" if i is None else "%.10g" % cmod[i]))
    title = " ".join(str(meta[k]) for k in ("material", "size") if k in meta)
    if "sigma_N" in summary:
        title += (" " if title else "") + "P_max = %.3f kN, sigma_N = %.3f MPa" % (
            summary["P_max"] * 1e-3, summary["sigma_N"] * 1e-6)
    xlabel_cmod = "cmod" in curve
    plots.plot_force_cmod(cmod, F, os.path.join(outdir, "force_cmod.png"), ipk,
                          title=title or None, stages=stages)
    if not xlabel_cmod:
        log("curve.txt has no cmod column: force_cmod.png shows disp instead")
    log("%s: P0_max = %.4g N, P_max = %s N, sigma_N = %s MPa, CMOD at peak = %.4g mm" % (
        outdir, P0, "%.4g" % summary["P_max"] if "P_max" in summary else "-",
        "%.4g" % (summary["sigma_N"] * 1e-6) if "sigma_N" in summary else "-",
        summary["CMOD_peak"] * MM))
    return summary


def parse_stage_list(text):
    return [s.strip() for s in text.split(",") if s.strip()]


def events(outdir, *, stages="peak,post80,post60,post36", classes=4, edges=None, smooth=1,
           zoom=None):
    """Crack-event maps at load stages (events_map_mode/energy.png), AE-like energy classes
    (events_classified.csv, events_summary.csv, events_classes.txt)."""
    from . import plots
    meta = read_meta(outdir)
    path = os.path.join(outdir, "events.txt")
    if not os.path.exists(path):
        raise InputError("no events.txt in %s" % outdir)
    ev = lammps_io.concat_snapshots(lammps_io.read_dump_local(path), dedupe=True)
    if not ev or len(ev.get("time", [])) == 0:
        log("events.txt holds no events")
        ev = {"time": np.zeros(0), "x": np.zeros(0), "y": np.zeros(0),
              "mode": np.zeros(0, int), "energy": np.zeros(0)}
    edges = None
    if edges:
        edges = [float(v) for v in edges.split(",")]
    cls, edges = analysis.classify_energy(ev["energy"], classes, edges)
    wanted = parse_stage_list(stages)
    stages = []
    if os.path.exists(os.path.join(outdir, "curve.txt")):
        curve = read_curve(outdir)
        all_st = {s["label"]: s for s in stages_from_curve(
            curve, smooth, post=sorted(set(analysis.POST_STAGES) | _post_fracs(wanted)))}
        for w in wanted:
            st = all_st.get(w)
            if st is None or st["time"] is None:
                log("stage %s not reached or unknown: skipped" % w)
                continue
            stages.append(st)
    else:
        log("no curve.txt: one map with all events")
    if not stages:
        stages = [{"label": "all events", "time": float(np.max(ev["time"])) if len(ev["time"]) else 0.0}]
    atoms_p = atom_files(outdir)
    outline = None
    if atoms_p:
        a = next(lammps_io.iter_dump(atoms_p), None)
        if a is not None:
            outline = (a["x"], a["y"])
    elif all(k in meta for k in ("L", "D")):
        xm, yb = frame(outdir, meta)
        outline = {"rect": [(xm - 0.5 * float(meta["L"]), yb, float(meta["L"]), float(meta["D"]))]}
    xlim = ylim = None
    if zoom and "D" in meta:
        xm, yb = frame(outdir, meta)
        D = float(meta["D"])
        xlim, ylim = (xm - zoom * D, xm + zoom * D), (yb, yb + D)
    p1 = plots.plot_event_maps(ev, stages, os.path.join(outdir, "events_map_mode.png"),
                               outline, "mode", cls, edges, xlim, ylim)
    p2 = plots.plot_event_maps(ev, stages, os.path.join(outdir, "events_map_energy.png"),
                               outline, "class", cls, edges, xlim, ylim)
    cols = {"time_s": ev["time"], "x_m": ev["x"], "y_m": ev["y"], "mode": ev["mode"],
            "energy_J": ev["energy"], "class": cls}
    for k in ("id1", "id2"):
        if k in ev:
            cols[k] = ev[k]
    lammps_io.write_csv(os.path.join(outdir, "events_classified.csv"), cols)
    with open(os.path.join(outdir, "events_summary.csv"), "w") as fh:
        ncls = len(edges) - 1 if len(edges) else 0
        fh.write("stage,time_s,total," + ",".join("mode%d" % m for m in (1, 2, 3, 4)) + ","
                 + ",".join("class%d" % k for k in range(ncls + 1)) + ",energy_J\n")
        for st in stages:
            sel = ev["time"] <= st["time"]
            fh.write("%s,%.10g,%d,%s,%s,%.6g\n" % (
                st["label"], st["time"], sel.sum(),
                ",".join(str(int(np.sum(sel & (ev["mode"] == m)))) for m in (1, 2, 3, 4)),
                ",".join(str(int(np.sum(sel & (cls == k)))) for k in range(ncls + 1)),
                float(np.sum(ev["energy"][sel]))))
    with open(os.path.join(outdir, "events_classes.txt"), "w") as fh:
        fh.write("# AE-like energy classes (J, per model thickness); class 0 = E <= 0\n")
        for k in range(1, len(edges)):
            fh.write("class%d %.6g %.6g\n" % (k, edges[k - 1], edges[k]))
    log("%d events, %d stages -> %s, %s" % (len(ev["time"]), len(stages), p1, p2))


def _post_fracs(labels):
    out = set()
    for w in labels:
        if w.startswith("post"):
            try:
                out.add(int(w[4:]) / 100.0)
            except ValueError:
                pass
    return out


def fpz(outdir, *, half_width=None, max_gap=None, x_mid=None, y_bottom=None, step_tol=1000,
        smooth=1, path_bin=None, max_panels=8, thickness=1.0, circle_radius=None,
        circle_spacing=None, method="corrected"):
    """FPZ length at the load stages (fpz.csv/.png, fpz_map.png), crack path, bonds in
    tension, ligament stress profile (stress_profile.csv/.png); thickness: model t."""
    from . import plots
    meta = read_meta(outdir)
    bpath = bond_files(outdir)
    stages = []
    if os.path.exists(os.path.join(outdir, "curve.txt")):
        stages = stages_from_curve(read_curve(outdir), smooth)
    D = meta_float(meta, "D")
    a0 = meta_float(meta, "a0")
    analysis.check_beam_geometry(D=D, a0=a0, source=os.path.join(outdir, "meta.txt"))
    hw = half_width if half_width is not None else (0.1 * D if D else None)
    if max_gap is None and hw is not None and "rmax" in meta:
        # consecutive broken bonds of a crack are about one particle diameter apart: the
        # contiguity gap must not be smaller than that (coarse runs), default h/4
        max_gap = max(0.25 * hw, 4.0 * float(meta["rmax"]))
    steps_tol = step_tol
    results = []
    snaps = []
    apath = atom_files(outdir)
    if bpath:
        snaps = lammps_io.read_dump_local(bpath)
        # the decks' bond dumps hold ids, no positions, and no broken bonds: join with the
        # particle snapshots of the same steps and add the broken bonds from events.txt
        if snaps and ("x" not in snaps[0] or os.path.exists(os.path.join(outdir, "events.txt"))):
            asnaps = lammps_io.read_dump_custom(apath) if apath and "x" not in snaps[0] else None
            snaps = lammps_io.complete_bond_snapshots(snaps, asnaps, read_events(outdir))
    xm, yb = frame(outdir, meta, bonds=snaps[0] if snaps else None)
    if x_mid is not None:
        xm = x_mid
    if y_bottom is not None:
        yb = y_bottom
    y_tip0 = yb + a0 if a0 is not None else None
    if snaps:
        if hw is None:
            raise InputError("give --half-width (meta.txt has no D)")
        labels = []
        for s in snaps:
            r = analysis.fpz_length(s, xm, hw, y_tip0, max_gap)
            lab = stage_for_step(stages, s.timestep, steps_tol)
            r.update({"step": s.timestep, "stage": lab})
            results.append(r)
            labels.append(lab)
        with open(os.path.join(outdir, "fpz.csv"), "w") as fh:
            fh.write("step,stage,L_fpz_m,y_tip_m,y_end_m,crack_length_m,n_soft,n_crack\n")
            for r in results:
                fh.write("%d,%s,%.6g,%s,%s,%s,%d,%d\n" % (
                    r["step"], r["stage"], r["L_fpz"],
                    "" if r["y_tip"] is None else "%.6g" % r["y_tip"],
                    "" if r["y_end"] is None else "%.6g" % r["y_end"],
                    "" if r["y_tip"] is None else "%.6g" % (r["y_tip"] - yb),
                    r["n_soft"], r["n_crack"]))
        plots.plot_fpz_lengths(labels, [r["L_fpz"] for r in results],
                               os.path.join(outdir, "fpz.png"),
                               [None if r["y_tip"] is None else r["y_tip"] - yb for r in results])
        xlim = (xm - 2 * hw, xm + 2 * hw)
        ylim = (yb, yb + D) if D else None
        pick = list(range(len(snaps)))[-max_panels:]
        plots.plot_damage_maps([snaps[i] for i in pick], [results[i] for i in pick],
                               [labels[i] for i in pick], os.path.join(outdir, "fpz_map.png"),
                               xm, hw, xlim, ylim)
        # crack path and bonds in tension for the last snapshot (and each stage)
        last = snaps[-1]
        crack, _ = analysis.bond_states(last)
        yc, xc, cnt = analysis.crack_path(last["x"][crack], last["y"][crack],
                                          path_bin if path_bin else (D / 50 if D else 1e-3))
        lammps_io.write_csv(os.path.join(outdir, "crack_path.csv"),
                            {"y_m": yc, "x_median_m": xc, "n_broken": cnt})
        for s, lab in zip(snaps, labels):
            tag = lab.replace(" ", "")
            plots.plot_bond_map(s, os.path.join(outdir, "bonds_tension_%s.png" % tag),
                                title="%s (step %d): bonds in tension, broken, softening"
                                % (lab, s.timestep), xlim=None, ylim=None)
        for r in results:
            log("step %d (%s): L_FPZ = %s, crack tip at %s above the bottom" % (
                r["step"], r["stage"], fmt_mm(r["L_fpz"]),
                "-" if r["y_tip"] is None else fmt_mm(r["y_tip"] - yb)))
    else:
        log("no bonds.txt / bonds.*.txt: FPZ from bonds skipped")
    # stress profile
    if apath and D:
        t_model = thickness
        rc = circle_radius if circle_radius else D / 40.0
        profiles = []
        rows = []
        tips = {r["step"]: r["y_tip"] for r in results}
        for a in lammps_io.read_dump_custom(apath):
            if not all(k in a for k in ("c_s[1]", "radius")):
                log("atoms.txt lacks c_s[1] or radius: no stress profile")
                break
            S = {"xx": a["c_s[1]"], "yy": a.get("c_s[2]"), "xy": a.get("c_s[4]")}
            yk, res = analysis.ligament_profile(a["x"], a["y"], a["radius"], S, xm,
                                                yb + (a0 or 0.0), yb + D, rc,
                                                circle_spacing, t_model, method)
            lab = stage_for_step(stages, a.timestep, steps_tol)
            profiles.append((lab, yk - yb, res["xx"]))
            tip = tips.get(a.timestep, y_tip0)
            fz = analysis.fracture_zone_from_profile(yk, res["xx"], tip) if tip is not None \
                else (None, None)
            for y, s, n in zip(yk, res["xx"], res["porosity"]):
                rows.append((a.timestep, lab, y - yb, s, n, fz[0]))
        if profiles:
            with open(os.path.join(outdir, "stress_profile.csv"), "w") as fh:
                fh.write("step,stage,y_m,sigma_xx_Pa,porosity,fracture_zone_from_profile_m\n")
                for r in rows:
                    fh.write("%d,%s,%.6g,%.6g,%.4f,%s\n" % (
                        r[0], r[1], r[2], r[3], r[4], "" if r[5] is None else "%.6g" % r[5]))
            plots.plot_stress_profiles(profiles[-max_panels:],
                                       os.path.join(outdir, "stress_profile.png"),
                                       a0 if a0 is not None else None)
            log("stress profile on the ligament: %d snapshots, circles r = %s, method %s"
                % (len(profiles), fmt_mm(rc), method))


def all_outputs(outdir, *, no_selfweight=False, g_acc=analysis.G_ACC, smooth=1, step_tol=1000):
    """curve, then events and fpz (with their defaults) if their files are there."""
    curve(outdir, no_selfweight=no_selfweight, g_acc=g_acc, smooth=smooth)
    if os.path.exists(os.path.join(outdir, "events.txt")):
        events(outdir, smooth=smooth)
    if bond_files(outdir) or atom_files(outdir):
        fpz(outdir, smooth=smooth, step_tol=step_tol)
