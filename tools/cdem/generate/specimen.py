"""Specimen outlines (beam, prism, notched40, rect, cylinder, disc, tension), the notch
slot, the plate layers, the geometry variables, and the aggregate grading of a material."""
import numpy as np

from . import aggregates as ga
from ..errors import InputError
from .geometry import Ball, Box, Slot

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

    def __init__(self, kind, outline, geom, slot=None, plate_t=0.0, b=1.0):
        self.kind, self.outline, self.geom = kind, outline, geom
        self.slot, self.plate_t, self.b = slot, plate_t, b      # b: specimen thickness

    @property
    def net_volume(self):
        v = self.outline.volume
        if self.slot is not None:
            v -= self.slot.w * self.slot.a0 * (self.b if self.outline.dim == 3 else 1.0)
        return v


def _box(dim, w, h, t):
    return Box([0.0, 0.0] + ([0.0] if dim == 3 else []), [w, h] + ([t] if dim == 3 else []))


def make_specimen(cfg):
    s, dim = cfg.scale, cfg.dim
    kind = cfg.kind
    geom = {}
    slot = None
    plate_t = 0.0
    if kind == "disc":
        if dim == 3:
            raise InputError("disc: 3D (a cylinder outline) is not implemented")
        D = cfg.diameter * s
        out = Ball([0.5 * D, 0.5 * D], 0.5 * D)
        t = cfg.b if cfg.b else 1.0
        geom = dict(D=D, R=0.5 * D, x_centre=0.5 * D, y_centre=0.5 * D, x_left=0.0, x_right=D,
                    y_bottom=0.0, y_top=D, x_mid=0.5 * D, width=D, height=D)
        return Specimen(kind, out, geom, b=t)
    if kind in ("rect", "cylinder", "tension"):
        W, H = cfg.width * s, cfg.height * s
        t = cfg.b if cfg.b else (1.0 if dim == 2 else W)
        out = _box(dim, W, H, t)
        geom = dict(width=W, height=H, x_left=0.0, x_right=W, y_bottom=0.0, y_top=H,
                    x_mid=0.5 * W, y_mid=0.5 * H)
        if kind == "tension":
            plate_t = (cfg.plate_thickness if cfg.plate_thickness else 6.0 * cfg.rmax)
            if 2 * plate_t >= H:
                raise InputError("tension: plates thicker than half the prism")
            geom.update(plate_t=plate_t, y_plate_bottom=plate_t, y_plate_top=H - plate_t)
        return Specimen(kind, out, geom, plate_t=plate_t, b=t)
    # beams: beam (D1-D3 or any depth), prism (40 x 160 unnotched), notched40
    if kind == "beam":
        if cfg.depth:
            D = cfg.depth
            g = dict(D=D, L=4 * D, S=3 * D, a0=0.2 * D, b=0.1)
        else:
            g = dict(BEAMS[cfg.size])
        notched = True
    elif kind == "prism":
        g = dict(D=0.040, L=0.160, S=0.100, a0=0.0, b=0.040)
        notched = False
    elif kind == "notched40":
        g = dict(D=0.040, L=0.160, S=0.100, a0=0.008, b=0.040)
        notched = True
    else:
        raise InputError(f"unknown specimen kind {kind}")
    if cfg.notch_depth_ratio is not None and notched:
        g["a0"] = cfg.notch_depth_ratio * g["D"]
    D, L, S, a0 = g["D"] * s, g["L"] * s, g["S"] * s, g["a0"] * s
    b = cfg.b if cfg.b else g["b"]
    out = _box(dim, L, D, b)
    geom = dict(D=D, L=L, S=S, b=b, width=L, height=D, x_left=0.0, x_right=L, y_bottom=0.0,
                y_top=D, x_mid=0.5 * L, x_support_left=0.5 * L - 0.5 * S,
                x_support_right=0.5 * L + 0.5 * S)
    if notched:
        w = cfg.notch_width if cfg.notch_width else DEFAULT_NOTCH_WIDTH * s
        slot = Slot(0.5 * L, w, a0, 0.0)
        geom.update(a0=a0, notch_w=w, x_notch_left=0.5 * L - 0.5 * w, x_notch_right=0.5 * L + 0.5 * w,
                    y_notch_tip=a0)
    return Specimen(kind, out, geom, slot=slot, b=b)


def make_grading(cfg):
    """Grading (or None for mortar) from --material/--grading/--dmax/--agg-fraction."""
    mode = cfg.aggregates
    mat = GRADING_OF.get(cfg.material, cfg.material)
    if mode == "off":
        return None
    if cfg.grading:
        g = ga.read_grading(cfg.grading, cfg.grading_set)
    elif cfg.dmax:
        g = ga.scaled_grading(cfg.dmax, cfg.agg_fraction or ga.SCALED_TOTAL_FRACTION)
    elif mat in ga.DMAX_MM:
        g = ga.scaled_grading(ga.DMAX_MM[mat] * 1e-3, cfg.agg_fraction or ga.SCALED_TOTAL_FRACTION)
    elif mat == "concrete16":
        g = ga.reference_grading()
    elif mode == "on":
        raise InputError("--aggregates on needs --grading, --dmax or a concrete --material")
    else:
        if mat not in MORTARS:
            raise InputError(f"unknown material {mat!r}: use one of {sorted(MORTARS | CONCRETES)}, "
                             "or give --grading/--dmax, or --aggregates off")
        return None
    if cfg.agg_fraction and not cfg.dmax and mat not in ga.DMAX_MM:
        g = g.with_total(cfg.agg_fraction)
    if cfg.scale != 1.0 and not cfg.dmax:
        g = g.scaled(cfg.scale)
    return g



MIN_SIZE_OVER_RMAX = 6.0         # smallest specimen dimension >= 3 largest particle diameters


def check_specimen(cfg, spec):
    """Specimen vs particles and notch vs specimen."""
    lo, hi = spec.outline.bbox
    size = float(np.min(hi - lo))
    if size < MIN_SIZE_OVER_RMAX * cfg.rmax:
        raise InputError(f"specimen {spec.kind} is {size:g} m across, smaller than "
                         f"{MIN_SIZE_OVER_RMAX:g} rmax = {MIN_SIZE_OVER_RMAX * cfg.rmax:g} m "
                         f"(3 particle diameters): use smaller --rmax or a larger specimen")
    sl = spec.slot
    if sl is not None:
        L, D = hi[0] - lo[0], hi[1] - lo[1]
        if sl.w >= L:
            raise InputError(f"--notch-width {sl.w:g} m is not narrower than the beam ({L:g} m)")
        if sl.a0 >= D:
            raise InputError(f"notch depth {sl.a0:g} m is not smaller than the depth D = {D:g} m")
