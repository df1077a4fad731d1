"""Dense, isotropic, stress-free packing of polydisperse disks (2D) or spheres (3D)
inside an outline.

Algorithm (all vectorised, no per-particle Python loops):

1. Radii are drawn in [rmin, rmax] -- uniform in number, or with equal solid
   area (volume) per radius interval -- until their total area (volume) reaches
   phi * |outline| (phi = target packing fraction), or a given count of them.
2. Initial centres: stratified ("jittered grid") sampling -- one point
   anywhere in each cell of a square grid of cell area = mean area per
   particle, cells taken in random order -- inside the outline, inset by the
   radius.  The radii start shrunk by s0 < 1 and are inflated linearly back to
   their drawn values during the first `grow` iterations.
3. The overlap energy  E = 1/2 sum (overlap)^2  over particle pairs and
   particle-wall pairs is minimised with FIRE (Bitzek et al., PRL 97, 170201,
   2006).  Forces come from a Verlet pair list (scipy cKDTree, cut-off
   r_i + r_j + skin) rebuilt when a particle has moved more than skin/2;
   particles are re-sorted along a Morton curve at every rebuild so the
   gathers and bincount scatters stay cache-friendly; all per-pair work goes
   through preallocated buffers.
4. Jamming: every `check_every` iterations the largest overlap is compared
   with its value at the previous check; if it has not dropped below
   stall_ratio times that value, the packing is jammed (the target phi is
   above what the outline can hold without overlap -- small specimens, many
   walls) and the del_frac most overlapped particles are deleted (at most
   max_del_frac in all) before relaxing on.
5. When the largest overlap is below `ovl_tol` (relative to rmin) -- or after
   `max_iter` iterations -- the remaining overlaps are removed exactly by
   shrinking each particle by half of its largest pair overlap or all of its
   wall overlap (plus 1e-9 rmax); that changes radii by at most ovl_tol*rmin.
   Contacts of the final packing therefore carry no force at all: the
   specimen is stress-free as built, and bonds created afterwards take their
   reference length from it.

Everything is dimension-generic: x has shape (N, dim) with dim 2 or 3.
"""
import time

import numpy as np
from scipy.spatial import cKDTree


# ----------------------------------------------------------------- spatial order
def _part1by1(v):
    v = v.astype(np.uint64) & np.uint64(0x00000000FFFFFFFF)
    v = (v | (v << np.uint64(16))) & np.uint64(0x0000FFFF0000FFFF)
    v = (v | (v << np.uint64(8))) & np.uint64(0x00FF00FF00FF00FF)
    v = (v | (v << np.uint64(4))) & np.uint64(0x0F0F0F0F0F0F0F0F)
    v = (v | (v << np.uint64(2))) & np.uint64(0x3333333333333333)
    v = (v | (v << np.uint64(1))) & np.uint64(0x5555555555555555)
    return v


def _part1by2(v):
    v = v.astype(np.uint64) & np.uint64(0x1FFFFF)
    v = (v | (v << np.uint64(32))) & np.uint64(0x1F00000000FFFF)
    v = (v | (v << np.uint64(16))) & np.uint64(0x1F0000FF0000FF)
    v = (v | (v << np.uint64(8))) & np.uint64(0x100F00F00F00F00F)
    v = (v | (v << np.uint64(4))) & np.uint64(0x10C30C30C30C30C3)
    v = (v | (v << np.uint64(2))) & np.uint64(0x1249249249249249)
    return v


def morton_order(x, cell):
    """Permutation sorting points (N, dim) along a Morton (Z-order) curve of cells."""
    x = np.asarray(x)
    q = np.floor((x - x.min(axis=0)) / cell).astype(np.int64)
    if x.shape[1] == 2:
        key = _part1by1(q[:, 0]) | (_part1by1(q[:, 1]) << np.uint64(1))
    else:
        key = (_part1by2(q[:, 0]) | (_part1by2(q[:, 1]) << np.uint64(1))
               | (_part1by2(q[:, 2]) << np.uint64(2)))
    return np.argsort(key, kind="stable")


# ----------------------------------------------------------------------- radii
RADIUS_DISTRIBUTIONS = ("number", "volume")


def sample_radii(rng, n, dim, rmin, rmax, dist="number"):
    """n radii in [rmin, rmax].

    dist "number": uniform in number (pdf constant).  dist "volume": equal solid
    area (2D) / volume (3D) per radius interval, i.e. number density ~ r**-dim, as a
    size distribution given by volume fractions produces; sampled by inverting
    its CDF  F(r) = (rmin**(1-dim) - r**(1-dim)) / (rmin**(1-dim) - rmax**(1-dim)).
    """
    if dist not in RADIUS_DISTRIBUTIONS:
        raise ValueError(f"radius distribution {dist!r}: use one of {RADIUS_DISTRIBUTIONS}")
    u = rng.random(n)
    if dist == "number" or rmin == rmax:
        return rmin + (rmax - rmin) * u
    a, b = rmin ** (1 - dim), rmax ** (1 - dim)
    return (a - u * (a - b)) ** (1.0 / (1 - dim))


def mean_particle_volume(dim, rmin, rmax, dist="number"):
    """Expected disk area (2D) or sphere volume (3D) of one particle of the distribution."""
    if rmin == rmax:
        return np.pi * rmin ** 2 if dim == 2 else 4.0 / 3.0 * np.pi * rmin ** 3
    if dist == "number":
        if dim == 2:
            return np.pi * (rmin ** 2 + rmin * rmax + rmax ** 2) / 3.0
        return np.pi * (rmin + rmax) * (rmin ** 2 + rmax ** 2) / 3.0      # 4/3 pi E[r^3]
    # volume-uniform: pdf c r^-dim, c = (dim-1) / (rmin^(1-dim) - rmax^(1-dim))
    c = (dim - 1) / (rmin ** (1 - dim) - rmax ** (1 - dim))
    pref = np.pi if dim == 2 else 4.0 / 3.0 * np.pi
    return pref * c * (rmax - rmin)


def draw_radii(rng, volume, dim, rmin, rmax, phi, dist="number", count=None):
    """Radii of the distribution `dist` in [rmin, rmax] until their total area/volume
    reaches phi*volume, or exactly `count` of them when count is given.

    The packer may later shrink a radius by up to ovl_tol*rmin; call with a
    raised lower bound (rmin*(1+ovl_tol)) to keep the final radii >= rmin.
    """
    if not (0 < rmin <= rmax):
        raise ValueError("need 0 < rmin <= rmax")
    if count is not None:
        return sample_radii(rng, int(count), dim, rmin, rmax, dist)
    vol = (lambda r: np.pi * r ** 2) if dim == 2 else (lambda r: 4.0 / 3.0 * np.pi * r ** 3)
    n_est = int(phi * volume / mean_particle_volume(dim, rmin, rmax, dist) * 1.05) + 16
    r = sample_radii(rng, n_est, dim, rmin, rmax, dist)
    cum = np.cumsum(vol(r))
    n = int(np.searchsorted(cum, phi * volume)) + 1
    while n > r.size:  # extremely unlikely; draw more
        r = np.concatenate([r, sample_radii(rng, 2 * n_est, dim, rmin, rmax, dist)])
        cum = np.cumsum(vol(r))
        n = int(np.searchsorted(cum, phi * volume)) + 1
    return r[:n].copy()


# ------------------------------------------------------------------- pair search
def grouped_pairs(x, r, extra, split, ratio=1.5):
    """Candidate pairs (i < j) containing every pair with |x_i - x_j| < r_i + r_j + extra, for
    strongly polydisperse radii (multi-resolution specimens): the particles are grouped by
    radius (r <= split, then geometric bins of `ratio`) and each pair of groups is searched
    with its own cut-off R_a + R_b + extra, so the fine particles do not pay for the cut-off
    of the coarse ones.  x (N, dim); returns (ii, jj)."""
    bounds = [float(split)]
    rmax = float(r.max())
    while bounds[-1] < rmax * (1.0 - 1e-12):
        bounds.append(bounds[-1] * ratio)
    g = np.searchsorted(np.array(bounds), r, side="left")
    idx = [np.flatnonzero(g == k) for k in range(len(bounds))]
    idx = [ix for ix in idx if ix.size]
    trees = [cKDTree(x[ix]) for ix in idx]
    R = [float(r[ix].max()) for ix in idx]
    out_i, out_j = [], []
    for a in range(len(idx)):
        for b in range(a, len(idx)):
            cut = R[a] + R[b] + extra
            if a == b:
                p = trees[a].query_pairs(cut, output_type="ndarray")
                if p.size:
                    out_i.append(idx[a][p[:, 0]])
                    out_j.append(idx[a][p[:, 1]])
            else:
                m = trees[a].sparse_distance_matrix(trees[b], cut, output_type="ndarray")
                if m.size:
                    out_i.append(idx[a][m["i"]])
                    out_j.append(idx[b][m["j"]])
    if not out_i:
        return np.zeros(0, dtype=np.int64), np.zeros(0, dtype=np.int64)
    i, j = np.concatenate(out_i), np.concatenate(out_j)
    return np.minimum(i, j).astype(np.int64), np.maximum(i, j).astype(np.int64)


# ---------------------------------------------------------------------- packer
class PackResult:
    def __init__(self, x, r, info):
        self.x, self.r, self.info = x, r, info


def initial_positions(outline, r, rng, mode="jitter"):
    """Initial centres for radii r inside outline (lengths already scaled).

    mode "random": independent uniform points (Poisson).  mode "jitter":
    one point per cell of a square/cubic grid whose cell volume is the mean
    volume per particle, uniformly anywhere in its cell (stratified sampling:
    far fewer initial overlaps, no lattice left since a point may sit anywhere
    in its cell); particles are assigned to cells in random order.  Points whose
    inset ball does not fit are redrawn uniformly.
    """
    n, dim = r.size, outline.dim
    if mode == "random":
        return outline.sample(rng, r)
    lo, hi = outline.bbox
    h = (outline.volume / n) ** (1.0 / dim)
    shape = np.maximum(np.ceil((hi - lo) / h).astype(int), 1)
    grids = np.meshgrid(*[np.arange(s) for s in shape], indexing="ij")
    cells = np.stack([g.ravel() for g in grids], axis=1).astype(float)
    pts = lo + (cells + rng.random(cells.shape)) * h
    inside = outline.depth(pts) >= 0
    pts = pts[inside]
    pts = pts[rng.permutation(pts.shape[0])]
    if pts.shape[0] >= n:
        pts = pts[:n]
    else:
        pts = np.concatenate([pts, outline.sample(rng, r[pts.shape[0]:])])
    bad = np.nonzero(outline.depth(pts) < r)[0]
    if bad.size:
        pts[bad] = outline.sample(rng, r[bad])
    return pts


def pack(outline, radii, rng, *, grow=50, s0=0.95, skin=0.8, ovl_tol=1e-2,
         max_iter=20000, dt0=0.1, dtmax=0.5, init="jitter", check_every=200, stall_ratio=0.85,
         del_frac=0.002, max_del_frac=0.05, log=None, log_every=500, x0=None, length_unit=None,
         fixed=None):
    """Pack particles of the given radii inside `outline`.

    x0: initial centres (N, dim) in metres instead of the jittered start (multi-resolution
    specimens); length_unit: the length unit of the relaxation (default the largest radius;
    a multi-resolution specimen uses its fine rmax, so that the Verlet skin is fine-scaled
    and the pair search is grouped by radius, grouped_pairs); fixed: a boolean mask (N,) of
    particles that neither move, grow nor shrink nor are deleted (with x0: the fine band of a
    nested multi-resolution specimen, taken from a finished packing); their overlaps with
    free particles are removed by the free ones alone.
    Lengths are made dimensionless with rmax inside; returns PackResult with
    x (N, dim) and the final radii r (N,), plus an info dict (iterations,
    rebuilds, overlaps before/after the final shrink, timing).
    """
    t0 = time.time()
    dim = outline.dim
    L = float(length_unit if length_unit else radii.max())
    rmin = float(radii.min())
    r_full = radii / L
    N = r_full.size
    scaled = outline.scaled(1.0 / L)
    poly = bool(r_full.max() > 1.0 + 1e-12)       # radii beyond the length unit: grouped search

    def candidates(xt, rr):
        if poly:
            return grouped_pairs(xt, rr, skin, 1.0)
        p = cKDTree(xt, balanced_tree=False, compact_nodes=False).query_pairs(
            2.0 + skin, output_type="ndarray")
        return p[:, 0], p[:, 1]

    if x0 is not None:
        x = np.ascontiguousarray(np.asarray(x0, dtype=float).T / L)
    else:
        x = np.ascontiguousarray(initial_positions(scaled, r_full * s0, rng, init).T)  # (dim, N)
    v = np.zeros_like(x)
    fx = (np.zeros(N, dtype=bool) if fixed is None
          else np.ascontiguousarray(np.asarray(fixed, dtype=bool)).copy())
    if fx.shape != (N,):
        raise ValueError("pack: fixed must be a mask of the particles")
    anyfx = bool(fx.any())
    r = r_full * (s0 if grow > 0 else 1.0)
    if anyfx:
        r[fx] = r_full[fx]

    # FIRE constants
    n_min, f_inc, f_dec, a0, f_a = 5, 1.1, 0.5, 0.1, 0.99
    dt, alpha, npos = dt0, a0, 0
    tol = ovl_tol * rmin / L

    info = {"N": int(N), "iterations": 0, "rebuilds": 0, "converged": False, "deleted": 0,
            "unjam_steps": 0}
    N0 = N
    last_ov = None
    x_ref = None
    ii = jj = rsum = None
    wall_idx = None
    t_build = 0.0
    maxov = np.inf
    it = it_built = 0
    # work buffers: numpy temporaries of this size would be fresh pages every
    # iteration (mmap), which costs more than the arithmetic
    tN = np.empty_like(x)
    F = np.empty_like(x)
    pbuf = None
    for it in range(max_iter + grow):
        growing = it < grow
        if growing:
            r = r_full * (s0 + (1.0 - s0) * (it + 1) / grow)
            if anyfx:
                r[fx] = r_full[fx]
        # ---- rebuild the pair list when a particle may have crossed the skin
        if x_ref is None:
            need = True
        else:
            np.subtract(x, x_ref, out=tN)
            tN *= tN
            need = float(tN.sum(axis=0).max()) > (0.5 * skin) ** 2
            if growing and not need:
                need = (r_full * (1.0 - s0) * (it + 1 - it_built) / grow).max() > 0.25 * skin
        if need:
            tb = time.time()
            perm = morton_order(x.T, 2.0)
            x = x[:, perm]
            v = v[:, perm]
            r_full = r_full[perm]
            r = r[perm]
            fx = fx[perm]
            pi_, pj_ = candidates(x.T, r_full)
            ii = np.ascontiguousarray(pi_)
            jj = np.ascontiguousarray(pj_)
            del pi_, pj_
            d2 = np.zeros(ii.size)
            for k in range(dim):
                dk = np.take(x[k], jj)
                dk -= np.take(x[k], ii)
                dk *= dk
                d2 += dk
            cut = np.take(r_full, ii)
            cut += np.take(r_full, jj)
            cut += skin
            cut *= cut
            keep = d2 < cut
            del d2, cut, dk
            ii, jj = ii[keep], jj[keep]
            o = np.argsort(ii, kind="stable")
            ii, jj = ii[o], jj[o]
            P = ii.size
            if pbuf is None or pbuf[0].shape[1] < P:
                cap = int(1.2 * P) + 16
                pbuf = (np.empty((dim, cap)), np.empty(cap), np.empty(cap), np.empty(cap))
            dxb = pbuf[0][:, :P]
            db, tb_, rsum = pbuf[1][:P], pbuf[2][:P], pbuf[3][:P]
            dep = scaled.depth(x.T)
            wall_idx = np.nonzero(dep < r_full + skin)[0]
            x_ref = x.copy()
            it_built = it
            info["rebuilds"] += 1
            rsum_valid = False
            t_build += time.time() - tb
        if growing or not rsum_valid:
            np.take(r, ii, out=rsum)
            rsum += np.take(r, jj)
            rsum_valid = True
        # ---- forces: harmonic overlap, unit stiffness
        for k in range(dim):
            np.take(x[k], jj, out=dxb[k])
            np.take(x[k], ii, out=tb_)
            dxb[k] -= tb_
        np.multiply(dxb[0], dxb[0], out=db)
        for k in range(1, dim):
            np.multiply(dxb[k], dxb[k], out=tb_)
            db += tb_
        np.sqrt(db, out=db)
        np.maximum(db, 1e-12, out=db)
        np.subtract(rsum, db, out=tb_)          # overlap
        maxov = float(tb_.max()) if P else 0.0
        np.maximum(tb_, 0.0, out=tb_)
        tb_ /= db                               # |f| / d
        for k in range(dim):
            dxb[k] *= tb_
            F[k] = np.bincount(jj, dxb[k], N)
            F[k] -= np.bincount(ii, dxb[k], N)
        wp, wd, wn = scaled.wall_overlaps(x.T, r, wall_idx)
        if wd.size:
            for k in range(dim):
                F[k] += np.bincount(wp, wd * wn[:, k], N)
            maxov = max(maxov, float(wd.max()))
        if anyfx:
            F[:, fx] = 0.0
        if log is not None and it % log_every == 0:
            log(f"  pack it {it:6d}  max overlap/rmin {maxov * L / rmin:9.3e}  dt {dt:.3f}  "
                f"pairs {P}  rebuilds {info['rebuilds']}  {time.time() - t0:7.1f} s")
        if not growing and maxov < tol:
            info["converged"] = True
            break
        # ---- jammed?  (the largest overlap no longer shrinks): unjam by deleting
        # the most overlapped particles (del_frac of them), then relax on
        if not growing and (it - grow) % check_every == 0 and it > grow:
            if (last_ov is not None and maxov > stall_ratio * last_ov
                    and info["deleted"] < max_del_frac * N0):
                ovp = tb_ * db                                   # positive pair overlaps
                ov_i = np.bincount(ii, ovp, N) + np.bincount(jj, ovp, N)
                if wd.size:
                    ov_i += np.bincount(wp, wd, N)
                k = max(1, int(del_frac * N))
                if anyfx:
                    ov_i[fx] = -np.inf          # never delete a fixed particle
                    k = min(k, int((~fx).sum()))
                keep = np.ones(N, dtype=bool)
                keep[np.argsort(-ov_i, kind="stable")[:k]] = False
                x = np.ascontiguousarray(x[:, keep])
                r_full, r = r_full[keep], r[keep]
                fx = fx[keep]
                N = r_full.size
                v = np.zeros_like(x)
                tN = np.empty_like(x)
                F = np.empty_like(x)
                x_ref = None
                dt, alpha, npos = dt0, a0, 0
                info["deleted"] += k
                info["unjam_steps"] += 1
                last_ov = None
                continue
            last_ov = maxov
        # ---- FIRE step (semi-implicit Euler, unit masses)
        Pw = float(np.vdot(F, v))
        if Pw > 0.0:
            vn = np.sqrt(float(np.vdot(v, v)))
            fn = np.sqrt(float(np.vdot(F, F)))
            if fn > 0:
                v *= (1.0 - alpha)
                np.multiply(F, alpha * vn / fn, out=tN)
                v += tN
            if npos > n_min:
                dt = min(dt * f_inc, dtmax)
                alpha *= f_a
            npos += 1
        else:
            np.multiply(v, 0.5 * dt, out=tN)
            x -= tN
            v[:] = 0.0
            dt *= f_dec
            alpha = a0
            npos = 0
        np.multiply(F, dt, out=tN)
        v += tN
        np.multiply(v, dt, out=tN)
        x += tN
    info["iterations"] = int(it + 1)
    info["N_final"] = int(N)
    info["max_overlap_before_shrink_over_rmin"] = float(maxov * L / rmin)

    # ---- exact removal of what is left: shrink every particle by half its
    # largest overlap (pairs and walls), with a small relative margin
    r = r_full.copy()
    xt = x.T.copy()
    if poly:
        i2, j2 = grouped_pairs(xt, r, skin, 1.0)
    else:
        pairs = cKDTree(xt).query_pairs(2.0 + skin, output_type="ndarray")
        i2, j2 = pairs[:, 0], pairs[:, 1]
    d2 = np.linalg.norm(xt[j2] - xt[i2], axis=1)
    ovp = r[i2] + r[j2] - d2
    pos = ovp > 0
    m = np.zeros(N)
    if anyfx:
        # a pair with one fixed particle: the free one takes the whole overlap (stored as
        # 2 x, halved below); fixed particles keep their radii
        w = np.where(fx[i2] | fx[j2], 2.0, 1.0)
        np.maximum.at(m, i2[pos], (w * ovp)[pos])
        np.maximum.at(m, j2[pos], (w * ovp)[pos])
    else:
        np.maximum.at(m, i2[pos], ovp[pos])
        np.maximum.at(m, j2[pos], ovp[pos])
    wp, wd, _ = scaled.wall_overlaps(xt, r, np.arange(N))
    mw = np.zeros(N)
    np.maximum.at(mw, wp, wd)
    margin = 1e-9
    shrink = np.where(m > 0, 0.5 * m + margin, 0.0)
    shrink = np.maximum(shrink, np.where(mw > 0, mw + margin, 0.0))
    if anyfx:
        shrink[fx] = 0.0
    r = r - shrink
    info["max_shrink_over_rmin"] = float(shrink.max() * L / rmin)
    info["n_shrunk"] = int((shrink > 0).sum())
    ovp = r[i2] + r[j2] - d2
    wp, wd, _ = scaled.wall_overlaps(xt, r, np.arange(N))
    info["max_overlap_over_rmin"] = float(max(ovp.max() if ovp.size else 0.0,
                                              wd.max() if wd.size else 0.0, 0.0) * L / rmin)
    info["time_build_s"] = t_build
    info["time_s"] = time.time() - t0
    info["n_fixed"] = int(fx.sum())
    return PackResult(xt * L, r * L, info)
