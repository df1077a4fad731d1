"""concrete-dem specimen and mesostructure generator.

Builds a dense, isotropic, stress-free packing of disks (2D; spheres in 3D for
box-shaped specimens) inside the specimen outline, places graded aggregates,
assigns particles to the matrix or to one aggregate, cuts the notch, bonds
touching particles with three bond types and writes

  <out>.data   LAMMPS data file, atom_style bpm/sphere, SI units
  <out>.vars   LAMMPS include file with the geometry (variable ... equal/string)
  <out>.json   statistics, options, timings, aggregate list

See doc/tools/generator.md for the command line and every choice made.
Entry point: tools/generate (argparse CLI, `main()` below).
"""
import argparse
import os
import platform
import sys
import time

import numpy as np
from scipy.spatial import cKDTree

from . import gen_aggregates as ga
from . import gen_bonds as gb
from . import gen_io as gio
from .errors import InputError, cli_error
from .gen_geometry import Ball, Box, Slot
from .gen_pack import RADIUS_DISTRIBUTIONS, draw_radii, morton_order, pack

VERSION = "1.1"
DEFAULT_NOTCH_WIDTH = 2.0e-3    # m, independent of the resolution (scaled with --scale)

BEAMS = {  # doc/theory/specimens_measurement.md#notched-beams-d1-d3 / data/beams.csv, metres
    "D1": dict(D=0.100, L=0.400, S=0.300, a0=0.020, b=0.100),
    "D2": dict(D=0.200, L=0.800, S=0.600, a0=0.040, b=0.100),
    "D3": dict(D=0.400, L=1.600, S=1.200, a0=0.080, b=0.100),
}

MORTARS = {"mortar", "M02", "classic_mortar", "modified_mortar", "parametric_mortar",
           "calibrated_mortar", "two_particle"}
CONCRETES = {"concrete16", "C05", "C10", "C20", "softening_C10"}
GRADING_OF = {"softening_C10": "C10"}      # material sets that reuse a concrete's grading


# ------------------------------------------------------------------- specimens
class Specimen:
    """Outline, optional notch slot and plate layers, and the geometry variables."""

    def __init__(self, kind, outline, geom, slot=None, plate_t=0.0, thickness=1.0):
        self.kind, self.outline, self.geom = kind, outline, geom
        self.slot, self.plate_t, self.thickness = slot, plate_t, thickness

    @property
    def net_volume(self):
        v = self.outline.volume
        if self.slot is not None:
            v -= self.slot.w * self.slot.a0 * (self.thickness if self.outline.dim == 3 else 1.0)
        return v


def _box(dim, w, h, t):
    return Box([0.0, 0.0] + ([0.0] if dim == 3 else []), [w, h] + ([t] if dim == 3 else []))


def make_specimen(a):
    s, dim = a.scale, a.dim
    kind = a.kind
    geom = {}
    slot = None
    plate_t = 0.0
    if kind == "disc":
        if dim == 3:
            raise InputError("disc: 3D (a cylinder outline) is not implemented")
        D = a.diameter * s
        out = Ball([0.5 * D, 0.5 * D], 0.5 * D)
        t = a.thickness if a.thickness else 1.0
        geom = dict(D=D, R=0.5 * D, x_centre=0.5 * D, y_centre=0.5 * D, x_left=0.0, x_right=D,
                    y_bottom=0.0, y_top=D, x_mid=0.5 * D, width=D, height=D)
        return Specimen(kind, out, geom, thickness=t)
    if kind in ("rect", "cylinder", "tension"):
        W, H = a.width * s, a.height * s
        t = a.thickness if a.thickness else (1.0 if dim == 2 else W)
        out = _box(dim, W, H, t)
        geom = dict(width=W, height=H, x_left=0.0, x_right=W, y_bottom=0.0, y_top=H,
                    x_mid=0.5 * W, y_mid=0.5 * H)
        if kind == "tension":
            plate_t = (a.plate_thickness if a.plate_thickness else 6.0 * a.rmax)
            if 2 * plate_t >= H:
                raise InputError("tension: plates thicker than half the prism")
            geom.update(plate_t=plate_t, y_plate_bottom=plate_t, y_plate_top=H - plate_t)
        return Specimen(kind, out, geom, plate_t=plate_t, thickness=t)
    # beams: beam (D1-D3 or any depth), prism (40 x 160 unnotched), notched40
    if kind == "beam":
        if a.depth:
            D = a.depth
            g = dict(D=D, L=4 * D, S=3 * D, a0=0.2 * D, b=0.1)
        else:
            g = dict(BEAMS[a.size])
        notched = True
    elif kind == "prism":
        g = dict(D=0.040, L=0.160, S=0.100, a0=0.0, b=0.040)
        notched = False
    elif kind == "notched40":
        g = dict(D=0.040, L=0.160, S=0.100, a0=0.008, b=0.040)
        notched = True
    else:
        raise InputError(f"unknown specimen kind {kind}")
    if a.notch_depth_ratio is not None and notched:
        g["a0"] = a.notch_depth_ratio * g["D"]
    D, L, S, a0 = g["D"] * s, g["L"] * s, g["S"] * s, g["a0"] * s
    b = a.thickness if a.thickness else g["b"]
    out = _box(dim, L, D, b)
    geom = dict(D=D, L=L, S=S, b=b, width=L, height=D, x_left=0.0, x_right=L, y_bottom=0.0,
                y_top=D, x_mid=0.5 * L, x_support_left=0.5 * L - 0.5 * S,
                x_support_right=0.5 * L + 0.5 * S)
    if notched:
        w = a.notch_width if a.notch_width else DEFAULT_NOTCH_WIDTH * s
        slot = Slot(0.5 * L, w, a0, 0.0)
        geom.update(a0=a0, notch_w=w, x_notch_left=0.5 * L - 0.5 * w, x_notch_right=0.5 * L + 0.5 * w,
                    y_notch_tip=a0)
    return Specimen(kind, out, geom, slot=slot, thickness=b)


def make_grading(a):
    """Grading (or None for mortar) from --material/--grading/--dmax/--agg-fraction."""
    mode = a.aggregates
    mat = GRADING_OF.get(a.material, a.material)
    if mode == "off":
        return None
    if a.grading:
        g = ga.read_grading(a.grading, a.grading_set)
    elif a.dmax:
        g = ga.scaled_grading(a.dmax, a.agg_fraction or ga.SCALED_TOTAL_FRACTION)
    elif mat in ga.DMAX_MM:
        g = ga.scaled_grading(ga.DMAX_MM[mat] * 1e-3, a.agg_fraction or ga.SCALED_TOTAL_FRACTION)
    elif mat == "concrete16":
        g = ga.reference_grading()
    elif mode == "on":
        raise InputError("--aggregates on needs --grading, --dmax or a concrete --material")
    else:
        if mat not in MORTARS:
            raise InputError(f"unknown material {mat!r}: use one of {sorted(MORTARS | CONCRETES)}, "
                             "or give --grading/--dmax, or --aggregates off")
        return None
    if a.agg_fraction and not a.dmax and mat not in ga.DMAX_MM:
        g = g.with_total(a.agg_fraction)
    if a.scale != 1.0 and not a.dmax:
        g = g.scaled(a.scale)
    return g


# ------------------------------------------------------------------- validation
PHI_MAX = {2: 0.90, 3: 0.74}     # densest random stress-free packings are below these
MIN_SIZE_OVER_RMAX = 6.0         # smallest specimen dimension >= 3 largest particle diameters


def check_options(a):
    """Refuse inconsistent options before any work (InputError naming the value)."""
    for k in ("rmin", "rmax", "density", "scale", "ovl_tol"):
        v = getattr(a, k)
        if not (np.isfinite(v) and v > 0):
            raise InputError(f"--{k.replace('_', '-')} {v:g}: must be a finite number > 0")
    if not a.rmin <= a.rmax:
        raise InputError(f"--rmin {a.rmin:g} > --rmax {a.rmax:g}")
    if not (np.isfinite(a.gap_tol) and a.gap_tol >= 0):
        raise InputError(f"--gap-tol {a.gap_tol:g}: must be >= 0")
    if a.thickness is not None and not a.thickness > 0:
        raise InputError(f"--thickness {a.thickness:g}: must be > 0")
    if a.count is None and not (0 < a.phi <= PHI_MAX[a.dim]):
        raise InputError(f"--phi {a.phi:g}: a stress-free packing of {'disks' if a.dim == 2 else 'spheres'} "
                         f"needs 0 < phi <= {PHI_MAX[a.dim]} (jamming is near 0.84 in 2D, 0.64 in 3D)")
    if a.count is not None and a.count < 1:
        raise InputError(f"--count {a.count}: need a positive number of particles")
    if a.max_iter < 1:
        raise InputError(f"--max-iter {a.max_iter}: must be >= 1")
    for k in ("width", "height", "diameter", "depth", "notch_width", "plate_thickness"):
        v = getattr(a, k, None)
        if v is not None and not v > 0:
            raise InputError(f"--{k.replace('_', '-')} {v:g}: must be > 0")
    if a.layout and not os.path.isfile(a.layout):
        raise InputError(f"--layout {a.layout}: no such file")
    r = getattr(a, "notch_depth_ratio", None)
    if r is not None and not 0 <= r < 1:
        raise InputError(f"--notch-depth-ratio {r:g}: must be in [0, 1)")


def check_specimen(a, spec):
    """Specimen vs particles and notch vs specimen."""
    lo, hi = spec.outline.bbox
    size = float(np.min(hi - lo))
    if size < MIN_SIZE_OVER_RMAX * a.rmax:
        raise InputError(f"specimen {spec.kind} is {size:g} m across, smaller than "
                         f"{MIN_SIZE_OVER_RMAX:g} rmax = {MIN_SIZE_OVER_RMAX * a.rmax:g} m "
                         f"(3 particle diameters): use smaller --rmax or a larger specimen")
    sl = spec.slot
    if sl is not None:
        L, D = hi[0] - lo[0], hi[1] - lo[1]
        if sl.w >= L:
            raise InputError(f"--notch-width {sl.w:g} m is not narrower than the beam ({L:g} m)")
        if sl.a0 >= D:
            raise InputError(f"notch depth {sl.a0:g} m is not smaller than the depth D = {D:g} m")


# ---------------------------------------------------------------------- pipeline
def generate(a, log=None):
    """Run the whole pipeline; returns a dict with arrays and statistics."""
    T = {}
    t_all = time.time()
    rng = np.random.default_rng(a.seed)
    check_options(a)
    spec = make_specimen(a)
    check_specimen(a, spec)
    out = spec.outline
    dim = out.dim
    rmin, rmax = a.rmin, a.rmax
    if log:
        log(f"specimen {spec.kind}: {spec.geom}")

    # ---- packing in the outline itself
    t = time.time()
    r_lo = min(rmin * (1.0 + a.ovl_tol), rmax)   # the final shrink stays above rmin
    radii = draw_radii(rng, out.volume, dim, r_lo, rmax, a.phi, dist=a.radius_dist,
                       count=a.count)
    if log:
        tgt = f"count {a.count}" if a.count else f"target phi {a.phi}"
        log(f"packing {radii.size} particles ({a.radius_dist}-uniform radii), {tgt}")
    res = pack(out, radii, rng, ovl_tol=a.ovl_tol, max_iter=a.max_iter, log=log,
               log_every=250)
    x, r = res.x, res.r
    T["pack"] = time.time() - t
    if r.min() < rmin * (1.0 - 1e-9):
        raise InputError(f"packing did not converge in --max-iter {a.max_iter} iterations (largest "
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
    grading = make_grading(a)
    agg_c = np.zeros((0, dim))
    agg_r = np.zeros(0)
    agg_cls = np.zeros(0, dtype=np.int64)
    agg_report = []
    clearance = a.agg_clearance if a.agg_clearance is not None else 2.0 * rmin
    if grading is not None:
        excl = None
        if spec.plate_t > 0:
            yb, yt = spec.geom["y_plate_bottom"], spec.geom["y_plate_top"]
            excl = lambda c, R: (c[:, 1] - R < yb) | (c[:, 1] + R > yt)
        if a.layout:
            try:
                agg_c, agg_r, agg_cls = ga.read_layout(a.layout, dim)
            except (OSError, ValueError, KeyError) as e:
                if isinstance(e, InputError):
                    raise
                raise InputError(f"--layout {a.layout}: cannot read aggregates ({e})") from None
            agg_report = ga.layout_report(agg_r, agg_cls, grading, dim, spec.net_volume)
            if log:
                log(f"  aggregates: {agg_r.size} read from the layout {a.layout}")
        else:
            # the study places its aggregates first and cuts the notch afterwards: an
            # aggregate may sit at the notch tip or be cut by the notch
            # (the grading's fractions then refer to the whole outline, notch included)
            avoid = a.aggregates_avoid_notch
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
    elif a.layout:
        raise InputError(f"--layout {a.layout}: material {a.material} has no aggregates "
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
    gap_tol = a.gap_tol * rmin
    bonds, gaps = gb.find_bonds(tree, x, r, gap_tol)
    pp = (plate[bonds[:, 0]] > 0) & (plate[bonds[:, 1]] > 0)   # no bonds inside a plate
    bonds, gaps = bonds[~pp], gaps[~pp]
    # floaters: particles without any bond (rattlers in the pores of the packing)
    n_floaters = 0
    if not a.keep_floaters:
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
    st = statistics(a, spec, x, r, bonds, btype, gaps, typ, owner, agg_c, agg_r, agg_report,
                    grading, tree, rmin)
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
                timings=T, clearance=clearance)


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


def statistics(a, spec, x, r, bonds, btype, gaps, typ, owner, agg_c, agg_r, agg_report, grading,
               tree, rmin):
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
    m = 5.0 * a.rmax
    inner = out.depth(x) > m
    if spec.slot is not None:
        inner &= spec.slot.distance(x) > m
    if isinstance(out, Box):
        v_in = float(np.prod(out.hi - out.lo - 2 * m))
    else:
        v_in = float(np.pi * (out.R - m) ** 2)
    if spec.slot is not None:
        v_in -= (spec.slot.w + 2 * m) * (spec.slot.a0 + m) * (spec.thickness if dim == 3 else 1.0)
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
    st["bond_gap_tol"] = a.gap_tol * rmin
    st["bond_gap"] = {"min": float(gaps.min()) if gaps.size else None,
                      "max": float(gaps.max()) if gaps.size else None,
                      "mean": float(gaps.mean()) if gaps.size else None}
    st["max_overlap"] = gb.max_overlap(tree, x, r)
    cst = gb.contact_stats(tree, x, r, typ != gb.ATOM_PLATE)
    st["contacts"] = cst
    st["locked_in_mean_stress_over_Estar"] = gb.locked_in_mean_stress(
        tree, x, r, spec.net_volume, dim)
    st["max_overlap_over_rmin"] = st["max_overlap"] / rmin
    st["max_wall_overlap"] = float((r - out.depth(x)).max())
    # aggregates
    if grading is not None:
        av = _vol(agg_r, dim)
        # the volume the grading's fractions refer to: the whole outline when the notch is cut
        # after the aggregates are placed, the net volume when they avoid it
        ref_volume = spec.net_volume if a.aggregates_avoid_notch else out.volume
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
def write_outputs(a, g, prefix, log=None):
    t = time.time()
    d = os.path.dirname(prefix)
    if d:
        os.makedirs(d, exist_ok=True)
    spec, x, r = g["spec"], g["x"], g["r"]
    dim = x.shape[1]
    lo, hi = spec.outline.bbox
    W, H = hi[0] - lo[0], hi[1] - lo[1]
    mx = max(0.05 * W, 10.0 * a.rmax)
    my = 0.2 * H
    box = [(lo[0] - mx, hi[0] + mx), (lo[1] - my, hi[1] + my)]
    if dim == 2:
        box.append((-2.0 * a.rmax, 2.0 * a.rmax))
    else:
        mz = max(0.05 * (hi[2] - lo[2]), 4.0 * a.rmax)
        box.append((lo[2] - mz, hi[2] + mz))
    n = r.size
    ids = np.arange(1, n + 1)
    title = (f"concrete-dem generator {VERSION}: {spec.kind} {a.material} seed {a.seed} "
             f"({dim}D, atom_style bpm/sphere, SI units)")
    gio.write_data(prefix + ".data", title, box, ids, g["mol"], g["typ"], 2.0 * r,
                   np.full(n, a.density), x, g["bonds"] + 1, g["btype"])
    st = g["stats"]
    num = {"dimension": dim}
    num.update(g["geom"])
    num.update(rmin=a.rmin, rmax=a.rmax, density=a.density, thickness=spec.thickness,
               natoms=n, nbonds=st["nbonds"],
               natoms_1=st["natoms_per_type"]["1"], natoms_2=st["natoms_per_type"]["2"],
               natoms_3=st["natoms_per_type"]["3"],
               nbonds_1=st["nbonds_per_type"]["1"], nbonds_2=st["nbonds_per_type"]["2"],
               nbonds_3=st["nbonds_per_type"]["3"], naggregates=int(g["agg_r"].size),
               bond_gap_tol=st["bond_gap_tol"], seed=a.seed,
               box_xlo=box[0][0], box_xhi=box[0][1], box_ylo=box[1][0], box_yhi=box[1][1],
               box_zlo=box[2][0], box_zhi=box[2][1])
    if "b" not in num:
        num["b"] = spec.thickness
    header = [f"geometry of {os.path.basename(prefix)}.data -- concrete-dem generator {VERSION}",
              "SI units; origin at the lower left corner of the specimen's bounding box",
              "command: " + " ".join(a.argv)]
    gio.write_vars(prefix + ".vars", header, num,
                   {"spec_kind": spec.kind, "spec_material": a.material})
    g["timings"]["write"] = time.time() - t
    js = {"generator": VERSION, "command": " ".join(a.argv), "seed": a.seed,
          "options": {k: v for k, v in vars(a).items() if k not in ("argv", "func")},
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


# ----------------------------------------------------------------------------- CLI
def build_parser():
    p = argparse.ArgumentParser(
        prog="generate",
        description="concrete-dem specimen generator: dense stress-free packing of disks in the "
                    "specimen outline, graded aggregates, notch, three bond types; writes "
                    "OUT.data (LAMMPS, atom_style bpm/sphere), OUT.vars (geometry variables) and "
                    "OUT.json (statistics). SI units. See doc/tools/generator.md.",
        formatter_class=argparse.ArgumentDefaultsHelpFormatter)
    sub = p.add_subparsers(dest="kind", required=True, metavar="SPECIMEN")

    def common(sp):
        g = sp.add_argument_group("particles and packing")
        g.add_argument("-o", "--out", required=True, help="output prefix (OUT.data, OUT.vars, OUT.json)")
        g.add_argument("--seed", type=int, default=1, help="random seed (numpy Generator)")
        g.add_argument("--rmin", type=float, default=0.25e-3, help="smallest particle radius (m)")
        g.add_argument("--rmax", type=float, default=0.5e-3, help="largest particle radius (m)")
        g.add_argument("--radius-dist", choices=RADIUS_DISTRIBUTIONS, default="number",
                       help="radius distribution between rmin and rmax: 'number' = uniform in "
                            "number; 'volume' = equal solid area (volume) per radius interval "
                            "(number density ~ r^-dim; more small particles, a finer mean)")
        g.add_argument("--count", type=int, default=None,
                       help="pack exactly this many particles (the packing fraction follows "
                            "from the drawn radii) instead of filling --phi")
        g.add_argument("--phi", type=float, default=0.83,
                       help="target packing fraction (area of the disks drawn / specimen area); "
                            "jamming of this packing is near 0.835-0.84, above it overlaps remain "
                            "and are removed by shrinking radii")
        g.add_argument("--gap-tol", type=float, default=0.1,
                       help="bond gap tolerance as a fraction of rmin: particles whose surfaces "
                            "are closer than gap_tol*rmin are bonded")
        g.add_argument("--ovl-tol", type=float, default=1e-2,
                       help="stop the relaxation when the largest overlap is below ovl_tol*rmin; "
                            "what is left is removed exactly by shrinking radii")
        g.add_argument("--max-iter", type=int, default=20000, help="relaxation iteration cap")
        g.add_argument("--density", type=float, default=2100.0, help="particle density (kg/m^3)")
        g.add_argument("--scale", type=float, default=1.0,
                       help="shrink (or grow) the specimen geometrically: outline, span, notch "
                            "depth and aggregate sizes (not the particle radii, not an explicit "
                            "--notch-width)")
        g.add_argument("--dim", type=int, choices=(2, 3), default=2,
                       help="2 = disks (z = 0); 3 = spheres in a box (box-shaped specimens only)")
        g.add_argument("--thickness", type=float, default=None,
                       help="out-of-plane thickness b (m), written to OUT.vars; in 3D the box "
                            "extent in z. Default: 0.1 for D1-D3, 0.04 for prism/notched40, "
                            "1 (unit thickness) otherwise")
        g.add_argument("--keep-floaters", action="store_true",
                       help="keep particles that end up with no bond (default: delete them)")
        g.add_argument("-q", "--quiet", action="store_true", help="no progress output")
        m = sp.add_argument_group("material and aggregates")
        m.add_argument("--material", default="mortar",
                       help="mortar sets (mortar, M02, classic_mortar, modified_mortar, "
                            "parametric_mortar, calibrated_mortar) have no aggregates; concrete16 "
                            "uses the reference grading (37 %%); C05/C10/C20 the reference "
                            "grading scaled to d_max 5.25/10.5/21.0 mm (total 0.35)")
        m.add_argument("--aggregates", choices=("auto", "on", "off"), default="auto",
                       help="off = mortar whatever the material")
        m.add_argument("--grading", default=None,
                       help="grading CSV (columns d_lo_mm,d_hi_mm,volume_fraction_of_concrete"
                            "[,concrete])")
        m.add_argument("--grading-set", default=None, help="value of the 'concrete' column to use")
        m.add_argument("--dmax", type=float, default=None,
                       help="scale the reference grading to this maximum aggregate size (m)")
        m.add_argument("--agg-fraction", type=float, default=None,
                       help="total aggregate volume fraction (rescales the class fractions)")
        m.add_argument("--layout", default=None,
                       help="reuse the aggregate layout of another specimen: its OUT.json or a "
                            "CSV with columns x,y[,z],R[,class] (m); no aggregates are placed")
        m.add_argument("--aggregates-avoid-notch", action="store_true",
                       help="keep aggregates clear of the notch (default: as the study, the "
                            "notch is cut after the aggregates are placed and may cut one)")
        m.add_argument("--agg-clearance", type=float, default=None,
                       help="minimum gap between two aggregates and between an aggregate and the "
                            "specimen surface or notch (m); default 2*rmin")
        return sp

    sp = common(sub.add_parser("beam", help="single-edge-notched beam, L = 4D, S = 3D, a0 = 0.2D",
                               formatter_class=argparse.ArgumentDefaultsHelpFormatter))
    sp.add_argument("--size", choices=sorted(BEAMS), default="D1", help="beam by name")
    sp.add_argument("--depth", type=float, default=None, help="any depth D (m), overrides --size")
    sp.add_argument("--notch-width", type=float, default=None,
                    help="notch slot width (m); default 2 mm (x --scale), independent of the "
                         "particle radii")
    sp.add_argument("--notch-depth-ratio", type=float, default=None, help="a0/D (default 0.2)")
    sp = common(sub.add_parser("notched40", help="notched 40 mm mortar beam: W 40, length 160, "
                                                 "notch 0.2W, span 2.5W",
                               formatter_class=argparse.ArgumentDefaultsHelpFormatter))
    sp.add_argument("--notch-width", type=float, default=None,
                    help="notch slot width (m); default 2 mm (x --scale)")
    sp.add_argument("--notch-depth-ratio", type=float, default=None, help="a0/W (default 0.2)")
    common(sub.add_parser("prism", help="40 x 160 mortar prism for bending, span 100",
                          formatter_class=argparse.ArgumentDefaultsHelpFormatter))
    sp = common(sub.add_parser("rect", help="rectangle (compression prism), e.g. 40 x 40",
                               formatter_class=argparse.ArgumentDefaultsHelpFormatter))
    sp.add_argument("--width", type=float, default=0.04, help="width (m)")
    sp.add_argument("--height", type=float, default=0.04, help="height (m)")
    sp = common(sub.add_parser("cylinder", help="compression cylinder in 2D: 110 x 220 rectangle",
                               formatter_class=argparse.ArgumentDefaultsHelpFormatter))
    sp.add_argument("--width", type=float, default=0.11, help="width = diameter (m)")
    sp.add_argument("--height", type=float, default=0.22, help="height (m)")
    sp = common(sub.add_parser("disc", help="Brazilian disc, packed inside its circle",
                               formatter_class=argparse.ArgumentDefaultsHelpFormatter))
    sp.add_argument("--diameter", type=float, default=0.11, help="diameter (m)")
    sp = common(sub.add_parser("tension", help="direct-tension prism 110 x 450 with end plates "
                                               "(atom type 3)",
                               formatter_class=argparse.ArgumentDefaultsHelpFormatter))
    sp.add_argument("--width", type=float, default=0.11, help="width (m)")
    sp.add_argument("--height", type=float, default=0.45, help="height incl. plates (m)")
    sp.add_argument("--plate-thickness", type=float, default=None,
                    help="thickness of each end plate layer (m); default 6*rmax")
    return p


def parse_args(argv=None):
    argv = list(sys.argv[1:] if argv is None else argv)
    a = build_parser().parse_args(argv)
    a.argv = ["generate"] + argv
    for k in ("size", "depth", "notch_width", "notch_depth_ratio", "width", "height", "diameter",
              "plate_thickness"):
        if not hasattr(a, k):
            setattr(a, k, None)
    return a


def run(argv=None):
    a = parse_args(argv)
    log = None if a.quiet else (lambda s: print(s, flush=True))
    g = generate(a, log)
    write_outputs(a, g, a.out, log)
    return g


def main(argv=None):
    try:
        run(argv)
    except InputError as e:
        return cli_error("generate", e)
    return 0


if __name__ == "__main__":
    sys.exit(main())
