"""Aggregate gradings, random placement of aggregates and phase assignment.

Aggregates are circles (2D) or spheres (3D).  They are placed one by one from
the largest to the smallest class by random sequential addition: uniform
random candidate centres inside the specimen (the whole aggregate plus a
clearance inside the outline, clear of the notch slot and of excluded zones
such as loading plates), rejected if closer than the clearance to an aggregate
already placed.  Neighbour checks use a uniform grid hash of cell size
d_max + clearance (3^dim cells per candidate), so the cost per aggregate does
not depend on how many are placed.

Within a class the diameters are uniform in [d_lo, d_hi]; the list of a class
is drawn so that its total area (volume) equals the class target exactly
(the last diameter is set to fill the remainder, or the remainder is spread
over the class's smaller members), so the achieved grading equals the
target up to aggregates that could not be placed.
"""
import csv

import numpy as np

from ..errors import InputError

# Reference grading of the study's max-16 mm concrete (doc/theory/specimens_measurement.md#aggregate-grading,
# data/aggregate_grading.csv): class bounds in mm and measured volume
# fraction of the concrete per class (37 % in all).
REFERENCE_GRADING = [  # (d_lo_mm, d_hi_mm, fraction)
    (5.0, 6.3, 0.030),
    (6.3, 8.0, 0.070),
    (8.0, 10.0, 0.110),
    (10.0, 12.5, 0.140),
    (12.5, 16.0, 0.020),
]
REFERENCE_DMAX_MM = 16.0

# size-effect concretes: maximum aggregate size (doc/theory/specimens_measurement.md#aggregate-grading)
DMAX_MM = {"C05": 5.25, "C10": 10.5, "C20": 21.0}
SCALED_DMIN_OVER_DMAX = 0.381   # gravel fractions 2-5.25, 4-10.5, 8-21 mm
SCALED_TOTAL_FRACTION = 0.35    # gravel volume fraction, doc/theory/specimens_measurement.md#aggregate-grading (derived, assumed 2.65 t/m^3)


class Grading:
    """Size classes (diameters in metres) with target volume fractions of the concrete."""

    def __init__(self, classes, source=""):
        cl = sorted(((float(a), float(b), float(f)) for a, b, f in classes), key=lambda c: -c[1])
        for a, b, f in cl:
            if not (0 < a < b) or f < 0:
                raise ValueError(f"bad grading class {a}-{b} fraction {f}")
        self.classes = cl            # largest first
        self.source = source

    @property
    def total(self):
        return sum(c[2] for c in self.classes)

    @property
    def dmax(self):
        return max(c[1] for c in self.classes)

    def scaled(self, s):
        return Grading([(a * s, b * s, f) for a, b, f in self.classes], self.source + f" x{s:g}")

    def with_total(self, total):
        t = self.total
        return Grading([(a, b, f * total / t) for a, b, f in self.classes],
                       self.source + f", fractions rescaled to total {total:g}")

    def as_list(self):
        return [{"d_lo": a, "d_hi": b, "target_fraction": f} for a, b, f in self.classes]


def reference_grading():
    return Grading([(a * 1e-3, b * 1e-3, f) for a, b, f in REFERENCE_GRADING],
                   "reference grading of the max-16 mm concrete (doc/theory/specimens_measurement.md#aggregate-grading)")


def scaled_grading(dmax, total=SCALED_TOTAL_FRACTION, dmin_over_dmax=SCALED_DMIN_OVER_DMAX):
    """Reference grading mapped onto d/d_max in [dmin_over_dmax, 1] (project assumption, doc/theory/specimens_measurement.md#aggregate-grading).

    The map is geometric: log(d/d_max) is scaled by log(0.381)/log(5/16), so the
    sieve series keeps its constant ratio between class bounds; class fractions
    keep their proportions and are rescaled to `total`.
    """
    s_ref = np.log(REFERENCE_GRADING[0][0] / REFERENCE_DMAX_MM)
    k = np.log(dmin_over_dmax) / s_ref
    cl = []
    for a, b, f in REFERENCE_GRADING:
        lo = dmax * (a / REFERENCE_DMAX_MM) ** k
        hi = dmax * (b / REFERENCE_DMAX_MM) ** k
        cl.append((lo, hi, f))
    g = Grading(cl, f"reference grading mapped geometrically to d/d_max in [{dmin_over_dmax}, 1], "
                    f"d_max = {dmax * 1e3:g} mm")
    return g.with_total(total)


def read_grading(path, concrete=None):
    """CSV with columns d_lo_mm, d_hi_mm, volume_fraction_of_concrete [, concrete]."""
    rows = []
    with open(path, newline="") as fh:
        for row in csv.DictReader(fh):
            if concrete is not None and "concrete" in row and row["concrete"] != concrete:
                continue
            rows.append((float(row["d_lo_mm"]) * 1e-3, float(row["d_hi_mm"]) * 1e-3,
                         float(row["volume_fraction_of_concrete"])))
    if not rows:
        raise ValueError(f"no grading rows in {path}" + (f" for {concrete}" if concrete else ""))
    return Grading(rows, f"file {path}" + (f" ({concrete})" if concrete else ""))


def _vol(d, dim):
    return np.pi * d ** 2 / 4.0 if dim == 2 else np.pi * d ** 3 / 6.0


def _dia(v, dim):
    return np.sqrt(4.0 * v / np.pi) if dim == 2 else np.cbrt(6.0 * v / np.pi)


def class_diameters(rng, d_lo, d_hi, target_vol, dim):
    """Diameters uniform in [d_lo, d_hi] whose total area/volume equals target_vol."""
    v_lo, v_hi = _vol(d_lo, dim), _vol(d_hi, dim)
    if target_vol <= 0:
        return np.zeros(0)
    if target_vol < v_lo:
        return np.array([d_lo]) if target_vol >= 0.5 * v_lo else np.zeros(0)
    n_est = int(target_vol / _vol(0.5 * (d_lo + d_hi), dim)) + 8
    d = rng.uniform(d_lo, d_hi, 2 * n_est)
    cum = np.cumsum(_vol(d, dim))
    n = int(np.searchsorted(cum, target_vol, side="right"))
    d = d[:n]
    v = _vol(d, dim)
    rem = target_vol - v.sum()
    if rem >= v_lo:
        d = np.append(d, _dia(rem, dim))
    elif rem > 0:
        order = np.argsort(d)
        for k in order:           # enlarge the smallest members, within the class
            take = min(v_hi - v[k], rem)
            v[k] += take
            rem -= take
            if rem <= 0:
                break
        d = _dia(v, dim)
    return np.sort(d)[::-1]


class _GridHash:
    """Uniform grid of placed aggregate ids (fixed capacity per cell, grows if needed)."""

    def __init__(self, lo, hi, h, dim, cap=8):
        self.lo, self.h, self.dim = np.asarray(lo, float), float(h), dim
        self.shape = np.maximum(np.ceil((np.asarray(hi) - self.lo) / h).astype(int), 1) + 2
        self.cells = -np.ones(tuple(self.shape) + (cap,), dtype=np.int64)
        self.count = np.zeros(tuple(self.shape), dtype=np.int64)
        offs = np.stack(np.meshgrid(*[np.arange(-1, 2)] * dim, indexing="ij"), -1).reshape(-1, dim)
        self.offs = offs

    def cell(self, x):
        return np.floor((x - self.lo) / self.h).astype(np.int64) + 1

    def add(self, x, idx):
        c = tuple(self.cell(x[None, :])[0])
        k = self.count[c]
        if k >= self.cells.shape[-1]:
            pad = [(0, 0)] * self.dim + [(0, self.cells.shape[-1])]
            self.cells = np.pad(self.cells, pad, constant_values=-1)
        self.cells[c + (k,)] = idx
        self.count[c] += 1

    def neighbours(self, xs):
        """Candidate aggregate ids near each point: (K, 3^dim * cap), -1 = none."""
        c = self.cell(xs)[:, None, :] + self.offs[None, :, :]
        c = np.clip(c, 0, self.shape - 1)
        ids = self.cells[tuple(c[..., k] for k in range(self.dim))]
        return ids.reshape(xs.shape[0], -1)


def place_aggregates(rng, outline, grading, dim, *, net_volume, clearance=0.0, wall_clearance=None,
                     slot=None, exclude=None, batch=64, max_batches=400, max_fail_streak=5,
                     log=None):
    """Random sequential placement, largest class first.

    outline: container (depth()); slot: notch to keep clear of; exclude: callable
    (centres, radii) -> bool mask of forbidden candidates (e.g. loading plates).
    Returns (centres (M, dim), radii (M,), class index (M,), report dict).
    """
    if wall_clearance is None:
        wall_clearance = clearance
    lo, hi = outline.bbox
    h = grading.dmax + clearance
    grid = _GridHash(lo, hi, h, dim)
    cls_list = []
    all_c = np.zeros((1024, dim))
    all_r = np.zeros(1024)
    n = 0
    report = []
    for ci, (d_lo, d_hi, frac) in enumerate(grading.classes):
        target = frac * net_volume
        dias = class_diameters(rng, d_lo, d_hi, target, dim)
        placed_vol, failed, streak = 0.0, 0, 0
        for kd, d in enumerate(dias):
            if streak >= max_fail_streak:          # the class does not fit: give up the rest
                failed += dias.size - kd
                break
            R = 0.5 * d
            ok_pos = None
            for _ in range(max_batches):
                cand = outline.sample(rng, np.full(batch, R + wall_clearance))
                good = np.ones(batch, dtype=bool)
                if slot is not None:
                    good &= ~slot.intersects(cand, R, clearance)
                if exclude is not None:
                    good &= ~exclude(cand, np.full(batch, R + clearance))
                if n:
                    nb = grid.neighbours(cand)
                    valid = nb >= 0
                    nbc = np.where(valid, nb, 0)
                    dd = np.linalg.norm(cand[:, None, :] - all_c[nbc], axis=2)
                    clash = valid & (dd < all_r[nbc] + R + clearance)
                    good &= ~clash.any(axis=1)
                k = np.flatnonzero(good)
                if k.size:
                    ok_pos = cand[k[0]]
                    break
            if ok_pos is None:
                failed += 1
                streak += 1
                continue
            streak = 0
            if n >= all_r.size:
                all_c = np.concatenate([all_c, np.zeros_like(all_c)])
                all_r = np.concatenate([all_r, np.zeros_like(all_r)])
            all_c[n] = ok_pos
            all_r[n] = R
            grid.add(ok_pos, n)
            cls_list.append(ci)
            n += 1
            placed_vol += _vol(d, dim)
        report.append({"class": ci, "d_lo": d_lo, "d_hi": d_hi, "target_fraction": frac,
                       "achieved_fraction": placed_vol / net_volume, "count": int(dias.size - failed),
                       "failed": int(failed)})
        if log:
            log(f"  aggregates {d_lo * 1e3:6.2f}-{d_hi * 1e3:6.2f} mm: {dias.size - failed:6d} placed, "
                f"{failed} failed, fraction {placed_vol / net_volume:.4f} (target {frac:.4f})")
    return all_c[:n].copy(), all_r[:n].copy(), np.asarray(cls_list, dtype=np.int64), report


def assign_particles(tree, x, agg_c, agg_r):
    """Aggregate index (0-based) of the aggregate containing each particle centre, -1 = matrix."""
    owner = -np.ones(x.shape[0], dtype=np.int64)
    if agg_r.size == 0:
        return owner
    lists = tree.query_ball_point(agg_c, agg_r, return_sorted=False)
    lens = np.fromiter((len(l) for l in lists), dtype=np.int64, count=len(lists))
    if lens.sum() == 0:
        return owner
    idx = np.fromiter((i for l in lists for i in l), dtype=np.int64, count=int(lens.sum()))
    agg = np.repeat(np.arange(agg_r.size), lens)
    inside = np.linalg.norm(x[idx] - agg_c[agg], axis=1) < agg_r[agg]
    owner[idx[inside]] = agg[inside]
    return owner


def read_layout(path, dim):
    """Aggregate circles (spheres) of an earlier specimen: centres (M, dim), radii (M,),
    class (M,).  path: a generator OUT.json (its "aggregates" rows) or a CSV with a header
    naming x, y[, z], R[, class] (metres)."""
    if path.endswith(".json"):
        import json
        with open(path) as fh:
            js = json.load(fh)
        if "aggregates" not in js:
            raise InputError(f"--layout {path}: no aggregates in this file (a mortar specimen?)")
        cols = js["aggregates"]["columns"]
        rows = np.asarray(js["aggregates"]["rows"], dtype=float).reshape(-1, len(cols))
    else:
        with open(path) as fh:
            cols = [c.strip() for c in fh.readline().strip().split(",")]
        rows = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
    need = ["x", "y"] + (["z"] if dim == 3 else []) + ["R"]
    miss = [c for c in need if c not in cols]
    if miss:
        raise InputError(f"--layout {path}: columns {miss} missing (has {cols})")
    c = np.column_stack([rows[:, cols.index(k)] for k in need[:-1]]) if rows.size else np.zeros((0, dim))
    R = rows[:, cols.index("R")] if rows.size else np.zeros(0)
    cls = (rows[:, cols.index("class")].astype(np.int64) if "class" in cols and rows.size
           else np.zeros(R.size, dtype=np.int64))
    if np.any(R <= 0):
        raise InputError(f"--layout {path}: aggregate radii must be > 0")
    return c, R, cls


def layout_report(agg_r, agg_cls, grading, dim, net_volume):
    """Per-class report of a read layout, in the form place_aggregates returns."""
    rep = []
    for ci, (d_lo, d_hi, frac) in enumerate(grading.classes):
        k = agg_cls == ci
        rep.append({"class": ci, "d_lo": d_lo, "d_hi": d_hi, "target_fraction": frac,
                    "achieved_fraction": float(_vol(2 * agg_r[k], dim).sum() / net_volume),
                    "count": int(k.sum()), "failed": 0})
    return rep
