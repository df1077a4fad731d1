"""concrete-dem specimen and mesostructure generator.

Builds a dense, isotropic, stress-free packing of disks (2D; spheres in 3D for
box-shaped specimens) inside the specimen outline, places graded aggregates,
assigns particles to the matrix or to one aggregate, cuts the notch, bonds
touching particles with three bond types and writes

  <out>.data   LAMMPS data file, atom_style bpm/sphere, SI units
  <out>.vars   LAMMPS include file with the geometry (variable ... equal/string)
  <out>.json   statistics, options, timings, aggregate list

See doc/tools/generator.md for the command line and every choice made.
Python API: cdem.generate.generate(GeneratorConfig(...)); command line: tools/generate.
"""
import os
import platform
import sys
import time
from dataclasses import asdict

import numpy as np
from scipy.spatial import cKDTree

from . import aggregates as ga
from . import bonds as gb
from . import files as gio
from . import multires as gm
from ..errors import InputError
from .geometry import Box
from .pack import draw_radii, morton_order, pack
from .specimen import check_specimen, make_grading, make_specimen

VERSION = "1.1"


# ---------------------------------------------------------------------- pipeline
def generate(cfg, log=None):
    """Run the whole pipeline for a :class:`GeneratorConfig`; returns a dict with arrays and
    statistics (nothing is written: :func:`write_outputs`)."""
    T = {}
    t_all = time.time()
    rng = np.random.default_rng(cfg.seed)
    cfg.check()
    spec = make_specimen(cfg)
    check_specimen(cfg, spec)
    out = spec.outline
    dim = out.dim
    rmin, rmax = cfg.rmin, cfg.rmax
    if log:
        log(f"specimen {spec.kind}: {spec.geom}")

    grading = make_grading(cfg)
    band = gm.make_band(cfg, spec, grading) if cfg.band is not None else None
    rmax_all = band.rmax_c if band is not None else rmax     # largest radius of the specimen
    split = rmax * (1.0 + 1e-9) if band is not None else None  # radius-grouped pair searches
    # the packing's final shrink (at most ovl_tol rmin + 1e-9 rmax) must keep every radius
    # >= rmin, so radii are drawn from rmin (1 + ovl_tol); where [rmin, rmax] has less room
    # than that (equal or nearly equal radii) the relaxation goes on to overlaps below the
    # room there is, at least 1e-9 rmin, and rmin holds to 1e-8 (an equal-disk packing below
    # jamming relaxes to no overlap at all)
    ovl_tol = min(cfg.ovl_tol, max(rmax / rmin - 1.0, 1e-9))
    r_floor = rmin * (1.0 - (1e-8 if ovl_tol < cfg.ovl_tol else 1e-9))

    # ---- packing in the outline itself
    t = time.time()
    if band is None:
        r_lo = min(rmin * (1.0 + ovl_tol), rmax)   # the final shrink stays above rmin
        radii = draw_radii(rng, out.volume, dim, r_lo, rmax, cfg.phi, dist=cfg.radius_dist,
                           count=cfg.count)
        x0 = None
    elif cfg.band_fill == "nested":
        # nested: the uniform fine packing of this seed first (the same random draws as
        # without --band, so the aggregates below are the same too); its fine strip (band
        # and pad) is kept as it is and the graded and coarse particles are packed around it
        # (with their own random stream), so two band widths, or a band and the uniform fine
        # specimen, share every particle of the narrower band
        r_lo = min(rmin * (1.0 + ovl_tol), rmax)
        rf = draw_radii(rng, out.volume, dim, r_lo, rmax, cfg.phi, dist=cfg.radius_dist)
        if log:
            log(f"packing the uniform fine specimen first: {rf.size} particles")
        resf = pack(out, rf, rng, ovl_tol=ovl_tol, max_iter=cfg.max_iter, log=log,
                    log_every=250)
        if resf.r.min() < r_floor:
            raise InputError(f"the uniform fine packing of the nested band did not converge in "
                             f"--max-iter {cfg.max_iter} iterations: lower --phi or raise "
                             f"--max-iter (or --band-fill independent)")
        keep_f = gm.fine_region(band, resf.x)
        rng_fill = np.random.default_rng([cfg.seed, 1])
        xc0, rc0 = gm.initial_state(rng_fill, out, band, cfg.phi, ovl_tol, cfg.radius_dist,
                                    skip_fine=True)
        x0 = np.concatenate([resf.x[keep_f], xc0])
        radii = np.concatenate([resf.r[keep_f], rc0])
        fixed = np.zeros(radii.size, dtype=bool)
        fixed[:int(keep_f.sum())] = True
    else:
        x0, radii = gm.initial_state(rng, out, band, cfg.phi, ovl_tol, cfg.radius_dist)
    if log:
        tgt = f"count {cfg.count}" if cfg.count else f"target phi {cfg.phi}"
        log(f"packing {radii.size} particles ({cfg.radius_dist}-uniform radii), {tgt}")
        if band is not None:
            log(f"  multi-resolution ({cfg.band_fill}): {band.describe()}")
    if band is not None and cfg.band_fill == "nested":
        res = pack(out, radii, rng_fill, ovl_tol=ovl_tol, max_iter=cfg.max_iter, log=log,
                   log_every=250, x0=x0, length_unit=rmax, fixed=fixed)
    else:
        res = pack(out, radii, rng, ovl_tol=ovl_tol, max_iter=cfg.max_iter, log=log,
                   log_every=250, x0=x0, length_unit=rmax if band is not None else None)
    x, r = res.x, res.r
    T["pack"] = time.time() - t
    if r.min() < r_floor:
        raise InputError(f"packing did not converge in --max-iter {cfg.max_iter} iterations (largest "
                         f"overlap left {res.info['max_overlap_before_shrink_over_rmin']:.3g} rmin): "
                         f"removing it would shrink radii to {r.min():.4g} m < --rmin {rmin:g}; "
                         f"lower --phi/--count or raise --max-iter")
    if log:
        log(f"  packed: {res.info}")

    # ---- plates (direct tension): particles with centres in the end layers
    plate = np.zeros(r.size, dtype=np.int64)    # 0 none, 1 bottom, 2 top
    if spec.plate_t > 0:
        plate[x[:, 1] < spec.geom["y_plate_bottom"]] = 1
        plate[x[:, 1] > spec.geom["y_plate_top"]] = 2

    # ---- aggregates
    t = time.time()
    agg_c = np.zeros((0, dim))
    agg_r = np.zeros(0)
    agg_cls = np.zeros(0, dtype=np.int64)
    agg_report = []
    clearance = cfg.agg_clearance if cfg.agg_clearance is not None else 2.0 * rmin
    if grading is not None:
        excl = None
        if spec.plate_t > 0:
            yb, yt = spec.geom["y_plate_bottom"], spec.geom["y_plate_top"]
            excl = lambda c, R: (c[:, 1] - R < yb) | (c[:, 1] + R > yt)
        if cfg.layout:
            try:
                agg_c, agg_r, agg_cls = ga.read_layout(cfg.layout, dim)
            except (OSError, ValueError, KeyError) as e:
                if isinstance(e, InputError):
                    raise
                raise InputError(f"--layout {cfg.layout}: cannot read aggregates ({e})") from None
            agg_report = ga.layout_report(agg_r, agg_cls, grading, dim, spec.net_volume)
            if log:
                log(f"  aggregates: {agg_r.size} read from the layout {cfg.layout}")
        else:
            # the study places its aggregates first and cuts the notch afterwards: an
            # aggregate may sit at the notch tip or be cut by the notch
            # (the grading's fractions then refer to the whole outline, notch included)
            avoid = cfg.aggregates_avoid_notch
            agg_c, agg_r, agg_cls, agg_report = ga.place_aggregates(
                rng, out, grading, dim, net_volume=spec.net_volume if avoid else out.volume,
                clearance=clearance, slot=spec.slot if avoid else None, exclude=excl, log=log)
        nfail = sum(c["failed"] for c in agg_report)
        if nfail:
            print(f"generate: WARNING: {nfail} aggregates could not be placed (target fraction too "
                  f"high for this outline and clearance {clearance:g} m)", file=sys.stderr)
        if grading.classes[-1][0] < 4.0 * rmax:
            print(f"generate: WARNING: smallest aggregates ({grading.classes[-1][0]:g} m) are less "
                  f"than 2 particle diameters ({4 * rmax:g} m) across", file=sys.stderr)
    elif cfg.layout:
        raise InputError(f"--layout {cfg.layout}: material {cfg.material} has no aggregates "
                         "(give a concrete --material or --aggregates on)")
    T["aggregates"] = time.time() - t

    # ---- notch, cut after the aggregates are placed: delete every particle whose disk
    # reaches into the slot (aggregate particles included)
    n_notch = 0
    if spec.slot is not None:
        cut = spec.slot.intersects(x, r)
        n_notch = int(cut.sum())
        x, r, plate = x[~cut], r[~cut], plate[~cut]
        if agg_r.size:
            st_cut = spec.slot.intersects(agg_c, agg_r)
            n_agg_cut = int(st_cut.sum())
        else:
            n_agg_cut = 0
    else:
        n_agg_cut = 0

    # ---- phases
    t = time.time()
    tree = cKDTree(x)
    owner = ga.assign_particles(tree, x, agg_c, agg_r)
    owner[plate > 0] = -1
    T["assign"] = time.time() - t

    # ---- bonds
    t = time.time()
    # gap_tol x the local rmin in a band specimen (rmin in the band); --gap: one length
    gap_tol = cfg.bond_gap(band.limits(x)[0] if band is not None else rmin)
    bonds, gaps = gb.find_bonds(tree, x, r, gap_tol, split)
    pp = (plate[bonds[:, 0]] > 0) & (plate[bonds[:, 1]] > 0)   # no bonds inside a plate
    bonds, gaps = bonds[~pp], gaps[~pp]
    # floaters: particles without any bond (rattlers in the pores of the packing)
    n_floaters = 0
    if not cfg.keep_floaters:
        deg = np.bincount(bonds.ravel(), minlength=r.size)
        fl = (deg == 0) & (plate == 0)
        n_floaters = int(fl.sum())
        if n_floaters:
            keep = ~fl
            remap = np.cumsum(keep) - 1
            x, r, owner, plate = x[keep], r[keep], owner[keep], plate[keep]
            bonds = remap[bonds]
            tree = cKDTree(x)
    btype = gb.bond_types(bonds, owner)
    T["bonds"] = time.time() - t

    # ---- order: bottom plate, specimen, top plate; each along a Morton curve
    t = time.time()
    order = morton_order(x, 2.0 * rmax)
    order = order[np.argsort(np.where(plate[order] == 1, 0, np.where(plate[order] == 2, 2, 1)),
                             kind="stable")]
    new_id = np.empty(r.size, dtype=np.int64)
    new_id[order] = np.arange(r.size)          # 0-based inside, +1 on output
    x, r, owner, plate = x[order], r[order], owner[order], plate[order]
    bonds = new_id[bonds] if bonds.size else bonds.reshape(0, 2)
    bonds = np.sort(bonds, axis=1)
    bo = np.lexsort((bonds[:, 1], bonds[:, 0]))
    bonds, btype, gaps = bonds[bo], btype[bo], gaps[bo]
    typ = np.where(owner >= 0, gb.ATOM_AGGREGATE, gb.ATOM_MATRIX)
    typ[plate > 0] = gb.ATOM_PLATE
    mol = np.where(owner >= 0, owner + 1, 0)
    T["sort"] = time.time() - t

    # ---- statistics
    t = time.time()
    tree = cKDTree(x)
    st = statistics(cfg, spec, x, r, bonds, btype, gaps, typ, owner, agg_c, agg_r, agg_report,
                    grading, tree, rmin, split)
    if band is not None:
        viol = gm.violations(band, x, r)
        st["multires"] = dict(band.describe(), zones=gm.zone_stats(band, x, r, owner, bonds, dim),
                              violations=viol)
        if any(viol.values()):
            print(f"generate: WARNING: multi-resolution zones: {viol} (the relaxation moved "
                  "particles farther than the pad)", file=sys.stderr)
    st["pack"] = res.info
    st["notch_deleted"] = n_notch
    st["aggregates_cut_by_notch"] = n_agg_cut
    st["floaters_deleted"] = n_floaters
    T["stats"] = time.time() - t
    geom = dict(spec.geom)
    if spec.slot is not None:
        geom.update(cmod_points(x, r, spec, rmin))
    if spec.plate_t > 0:
        nb1, nb2 = int((plate == 1).sum()), int((plate == 2).sum())
        geom.update(id_plate_bottom_lo=1, id_plate_bottom_hi=nb1,
                    id_plate_top_lo=r.size - nb2 + 1, id_plate_top_hi=r.size,
                    natoms_plate_bottom=nb1, natoms_plate_top=nb2)
    T["total_before_write"] = time.time() - t_all
    return dict(spec=spec, x=x, r=r, typ=typ, mol=mol, bonds=bonds, btype=btype, stats=st,
                geom=geom, agg_c=agg_c, agg_r=agg_r, agg_cls=agg_cls, grading=grading,
                timings=T, clearance=clearance, band=band, rmax_all=rmax_all)


def cmod_points(x, r, spec, rmin):
    """Ids of the particles at the notch mouth, one each side, on the bottom face."""
    sl = spec.slot
    bottom = (x[:, 1] - r) <= spec.geom["y_bottom"] + 0.5 * rmin
    left = np.flatnonzero(bottom & (x[:, 0] < sl.xc))
    right = np.flatnonzero(bottom & (x[:, 0] > sl.xc))
    if left.size == 0 or right.size == 0:
        return {}
    i1 = left[np.argmax(x[left, 0])]
    i2 = right[np.argmin(x[right, 0])]
    return dict(cmod_id1=int(i1 + 1), cmod_id2=int(i2 + 1), cmod_x1=x[i1, 0], cmod_y1=x[i1, 1],
                cmod_x2=x[i2, 0], cmod_y2=x[i2, 1], cmod_l0=float(np.linalg.norm(x[i2] - x[i1])))


def _vol(r, dim):
    return np.pi * r ** 2 if dim == 2 else 4.0 / 3.0 * np.pi * r ** 3


def statistics(cfg, spec, x, r, bonds, btype, gaps, typ, owner, agg_c, agg_r, agg_report, grading,
               tree, rmin, split=None):
    dim = x.shape[1]
    out = spec.outline
    vp = _vol(r, dim)
    st = {}
    st["natoms"] = int(r.size)
    st["natoms_per_type"] = {str(k): int((typ == k).sum()) for k in (1, 2, 3)}
    st["nbonds"] = int(bonds.shape[0])
    st["nbonds_per_type"] = {str(k): int((btype == k).sum()) for k in (1, 2, 3)}
    st["radius"] = {"min": float(r.min()), "max": float(r.max()), "mean": float(r.mean())}
    st["packing_fraction"] = float(vp.sum() / spec.net_volume)
    # interior packing fraction, away from the walls (5 rmax) -- wall layers are looser
    m = 5.0 * cfg.rmax
    inner = out.depth(x) > m
    if spec.slot is not None:
        inner &= spec.slot.distance(x) > m
    if isinstance(out, Box):
        v_in = float(np.prod(out.hi - out.lo - 2 * m))
    else:
        v_in = float(np.pi * (out.R - m) ** 2)
    if spec.slot is not None:
        v_in -= (spec.slot.w + 2 * m) * (spec.slot.a0 + m) * (spec.b if dim == 3 else 1.0)
    st["packing_fraction_interior"] = float(vp[inner].sum() / v_in) if v_in > 0 else None
    # coordination = bonds per particle, over specimen particles (plates excluded)
    cs, deg = gb.coordination_stats(r.size, bonds, typ != gb.ATOM_PLATE)
    st["coordination"] = cs
    inner &= typ != gb.ATOM_PLATE
    st["coordination_interior_mean"] = float(deg[inner].mean()) if inner.any() else None
    F, ratio = gb.fabric(x, bonds)
    st["fabric_tensor"] = F.tolist()
    st["fabric_eig_ratio"] = ratio
    bi = inner[bonds[:, 0]] & inner[bonds[:, 1]] if bonds.size else np.zeros(0, bool)
    st["fabric_eig_ratio_interior"] = gb.fabric(x, bonds[bi])[1] if bi.any() else None
    st["bond_gap_tol"] = cfg.bond_gap(rmin)
    st["bond_gap"] = {"min": float(gaps.min()) if gaps.size else None,
                      "max": float(gaps.max()) if gaps.size else None,
                      "mean": float(gaps.mean()) if gaps.size else None}
    st["max_overlap"] = gb.max_overlap(tree, x, r, split)
    cst = gb.contact_stats(tree, x, r, typ != gb.ATOM_PLATE, split)
    st["contacts"] = cst
    st["locked_in_mean_stress_over_Estar"] = gb.locked_in_mean_stress(
        tree, x, r, spec.net_volume, dim, split)
    st["max_overlap_over_rmin"] = st["max_overlap"] / rmin
    st["max_wall_overlap"] = float((r - out.depth(x)).max())
    # aggregates
    if grading is not None:
        av = _vol(agg_r, dim)
        # the volume the grading's fractions refer to: the whole outline when the notch is cut
        # after the aggregates are placed, the net volume when they avoid it
        ref_volume = spec.net_volume if cfg.aggregates_avoid_notch else out.volume
        st["aggregates"] = {
            "grading_source": grading.source,
            "target_total": grading.total,
            "achieved_total_geometric": float(av.sum() / ref_volume),
            "achieved_total_particles": float(vp[owner >= 0].sum() / vp.sum()),
            "count": int(agg_r.size),
            "reference_volume": ref_volume,
            "clearance": None,
            "classes": agg_report,
        }
    return st


# -------------------------------------------------------------------------- output
def write_outputs(cfg, g, prefix, log=None):
    t = time.time()
    d = os.path.dirname(prefix)
    if d:
        os.makedirs(d, exist_ok=True)
    spec, x, r = g["spec"], g["x"], g["r"]
    dim = x.shape[1]
    lo, hi = spec.outline.bbox
    W, H = hi[0] - lo[0], hi[1] - lo[1]
    rmax = g.get("rmax_all", cfg.rmax)      # the coarse rmax of a multi-resolution specimen
    mx = max(0.05 * W, 10.0 * rmax)
    my = 0.2 * H
    box = [(lo[0] - mx, hi[0] + mx), (lo[1] - my, hi[1] + my)]
    if dim == 2:
        box.append((-2.0 * rmax, 2.0 * rmax))
    else:
        mz = max(0.05 * (hi[2] - lo[2]), 4.0 * rmax)
        box.append((lo[2] - mz, hi[2] + mz))
    n = r.size
    ids = np.arange(1, n + 1)
    title = (f"concrete-dem generator {VERSION}: {spec.kind} {cfg.material} seed {cfg.seed} "
             f"({dim}D, atom_style bpm/sphere, SI units)")
    gio.write_data(prefix + ".data", title, box, ids, g["mol"], g["typ"], 2.0 * r,
                   np.full(n, cfg.density), x, g["bonds"] + 1, g["btype"])
    st = g["stats"]
    num = {"dimension": dim}
    num.update(g["geom"])
    band = g.get("band")
    if band is not None:
        bd = band.describe()
        num.update(band_w=bd["width"], band_x_left=bd["x_left"], band_x_right=bd["x_right"],
                   band_transition=bd["transition"], band_pad=bd["pad"],
                   band_coarse_from=bd["coarse_from"], rmin_fine=bd["rmin_fine"],
                   rmax_fine=bd["rmax_fine"], rmin_coarse=bd["rmin_coarse"],
                   rmax_coarse=bd["rmax_coarse"])
    num.update(rmin=cfg.rmin, rmax=rmax, density=cfg.density,
               natoms=n, nbonds=st["nbonds"],
               natoms_1=st["natoms_per_type"]["1"], natoms_2=st["natoms_per_type"]["2"],
               natoms_3=st["natoms_per_type"]["3"],
               nbonds_1=st["nbonds_per_type"]["1"], nbonds_2=st["nbonds_per_type"]["2"],
               nbonds_3=st["nbonds_per_type"]["3"], naggregates=int(g["agg_r"].size),
               bond_gap_tol=st["bond_gap_tol"], seed=cfg.seed,
               box_xlo=box[0][0], box_xhi=box[0][1], box_ylo=box[1][0], box_yhi=box[1][1],
               box_zlo=box[2][0], box_zhi=box[2][1])
    if "b" not in num:
        num["b"] = spec.b
    header = [f"geometry of {os.path.basename(prefix)}.data -- concrete-dem generator {VERSION}",
              "SI units; origin at the lower left corner of the specimen's bounding box",
              "command: " + cfg.command_line()]
    gio.write_vars(prefix + ".vars", header, num,
                   {"spec_kind": spec.kind, "spec_material": cfg.material})
    g["timings"]["write"] = time.time() - t
    js = {"generator": VERSION, "command": cfg.command_line(), "seed": cfg.seed,
          "options": {k: v for k, v in asdict(cfg).items() if k != "command"},
          "specimen": {"kind": spec.kind, "outline": spec.outline.describe(),
                       "slot": spec.slot.describe() if spec.slot is not None else None,
                       "plate_thickness": spec.plate_t, "net_volume": spec.net_volume,
                       "geometry": g["geom"]},
          "stats": st, "timings_s": g["timings"],
          "machine": {"python": platform.python_version(), "numpy": np.__version__,
                      "node": platform.node(), "cpus": os.cpu_count()}}
    if g["grading"] is not None:
        js["stats"]["aggregates"]["clearance"] = g["clearance"]
        js["aggregates"] = {"columns": ["x", "y"] + (["z"] if dim == 3 else []) + ["R", "class"],
                            "rows": np.column_stack([g["agg_c"], g["agg_r"], g["agg_cls"]]).tolist()}
    gio.write_json(prefix + ".json", js)
    if log:
        log(f"wrote {prefix}.data/.vars/.json ({n} atoms, {st['nbonds']} bonds) in "
            f"{time.time() - t:.1f} s")


def generate_files(cfg, log=None):
    """:func:`generate`, then :func:`write_outputs` to ``cfg.out``; returns the result."""
    if not cfg.out:
        raise InputError("no output prefix: set GeneratorConfig.out")
    g = generate(cfg, log)
    write_outputs(cfg, g, cfg.out, log)
    return g
