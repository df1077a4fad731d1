"""Multi-resolution beams: fine particles in a vertical band around the ligament, coarser
particles outside, radii graded linearly across a transition zone (doc/tools/generator.md,
"Multi-resolution specimens").

The radius range is a function of the distance s = |x - x_band| - W/2 from the band (s <= 0
inside it):  t(s) = clip((s - m) / T, 0, 1),  rmin(s) = rmin_f + t (rmin_c - rmin_f),
rmax(s) = rmax_f + t (rmax_c - rmax_f), with a pad m = PAD x rmax_f of fine radii outside
the band: the relaxation moves particles by up to about 4 rmax_f (measured), so the pad keeps
every particle whose final centre is in the band fine, and every particle farther than
2 m + T from it coarse.  The initial positions are drawn strip by strip (one
strip for the band, strips one local particle diameter wide across the transition, one strip
for each coarse zone) with a jittered grid of the strip's own mean particle size, each
particle's radius drawn from the range at its initial position; the FIRE relaxation of
pack.pack then packs the whole specimen at once, so the transition is as dense as the
rest and stress-free.  Everything is vectorised per strip (a few dozen strips).
"""
import numpy as np

from ..errors import InputError

#: default coarse radii = COARSE_FACTOR x the fine ones
COARSE_FACTOR = 4.0
#: default transition width: T = TRANSITION_PER_DR x (rmax_c - rmax_f), i.e. the radius
#: grows by 1/10 of the distance (about 20 % per particle diameter)
TRANSITION_PER_DR = 10.0
#: default band width W = max(BAND_DMAX x d_max, BAND_DEPTH x D, BAND_RMAX x rmax_f), from
#: measurement (bench/accuracy, D1 C10 fine 0.5-1 mm, coarse 1-2 mm, nested fill):
#: 6 d_max = 63 mm put the peak 6-8 % below the uniform fine beam (seeds 2, 3); 120 mm
#: gave +0.0 / +1.3 / +3.8 % (seeds 2-4, mean +1.7 %), CMOD at peak within 0.8 %
BAND_DMAX, BAND_DEPTH, BAND_RMAX = 12.0, 0.5, 80.0
KINDS = ("beam", "notched40", "prism")
#: pad of fine radii outside the band, in fine rmax (> the measured relaxation drift, 4.2 rmax_f)
PAD = 6.0


def default_band_width(D, dmax, rmax_f):
    """12 d_max, at least D/2 and 80 rmax (40 fine diameters): twice the first choice
    (6 d_max: a crack band of about 3 d_max plus a lateral wander of +-1.5 d_max), which the
    measurement showed too narrow: the crack stayed in it, but the coarse zone so near the
    ligament lowered the peak by 6-8 %."""
    return max(BAND_DMAX * (dmax or 0.0), BAND_DEPTH * D, BAND_RMAX * rmax_f)


class Band:
    """Radius field of a multi-resolution specimen (x-band centred at xc)."""

    def __init__(self, xc, width, transition, rmin_f, rmax_f, rmin_c, rmax_c):
        self.xc, self.w, self.T = float(xc), float(width), float(transition)
        self.rmin_f, self.rmax_f, self.rmin_c, self.rmax_c = rmin_f, rmax_f, rmin_c, rmax_c
        self.m = PAD * rmax_f

    def s(self, x):
        x = np.atleast_2d(x)
        return np.abs(x[:, 0] - self.xc) - 0.5 * self.w

    def t(self, x):
        s = self.s(x) - self.m
        if self.T <= 0:
            return (s > 0).astype(float)
        return np.clip(s / self.T, 0.0, 1.0)

    def limits(self, x):
        """(rmin, rmax) of the radius range at the points x."""
        t = self.t(x)
        return (self.rmin_f + t * (self.rmin_c - self.rmin_f),
                self.rmax_f + t * (self.rmax_c - self.rmax_f))

    def zone(self, x):
        """0 = band, 1 = transition (pad, graded zone, pad), 2 = coarse (by centre position)."""
        s = self.s(x)
        return np.where(s <= 0, 0, np.where(s < self.T + 2.0 * self.m, 1, 2))

    def describe(self):
        return {"x_centre": self.xc, "width": self.w, "x_left": self.xc - 0.5 * self.w,
                "x_right": self.xc + 0.5 * self.w, "transition": self.T, "pad": self.m,
                "coarse_from": 0.5 * self.w + 2.0 * self.m + self.T,
                "rmin_fine": self.rmin_f, "rmax_fine": self.rmax_f,
                "rmin_coarse": self.rmin_c, "rmax_coarse": self.rmax_c}


def make_band(cfg, spec, grading):
    if cfg.kind not in KINDS:
        raise InputError(f"--band: multi-resolution is implemented for {', '.join(KINDS)}, "
                         f"not {cfg.kind}")
    rmin_c = cfg.coarse_rmin if cfg.coarse_rmin is not None else COARSE_FACTOR * cfg.rmin
    rmax_c = cfg.coarse_rmax if cfg.coarse_rmax is not None else COARSE_FACTOR * cfg.rmax
    if not (cfg.rmin <= rmin_c <= rmax_c and cfg.rmax <= rmax_c):
        raise InputError(f"--coarse-rmin {rmin_c:g} / --coarse-rmax {rmax_c:g}: need rmin <= "
                         f"coarse-rmin <= coarse-rmax and rmax <= coarse-rmax")
    g = spec.geom
    if cfg.band == "auto":
        W = default_band_width(g["D"], grading.dmax if grading is not None else 0.0, cfg.rmax)
    else:
        W = float(cfg.band)
    T = (cfg.band_transition if cfg.band_transition is not None
         else TRANSITION_PER_DR * (rmax_c - cfg.rmax))
    if not W > 4.0 * cfg.rmax:
        raise InputError(f"--band {W:g}: must be wider than 2 fine particle diameters")
    if T < 0:
        raise InputError(f"--band-transition {T:g}: must be >= 0")
    return Band(g["x_mid"], W, T, cfg.rmin, cfg.rmax, rmin_c, rmax_c)


def mean_volume(dim, lo, hi, dist):
    """Vectorised pack.mean_particle_volume for arrays of bounds."""
    lo, hi = np.asarray(lo, float), np.asarray(hi, float)
    pref = np.pi if dim == 2 else 4.0 / 3.0 * np.pi
    eq = hi - lo <= 1e-12 * hi
    if dist == "number":
        if dim == 2:
            m = np.pi * (lo ** 2 + lo * hi + hi ** 2) / 3.0
        else:
            m = np.pi * (lo + hi) * (lo ** 2 + hi ** 2) / 3.0
    else:
        with np.errstate(divide="ignore", invalid="ignore"):
            c = (dim - 1) / (lo ** (1 - dim) - hi ** (1 - dim))
            m = pref * c * (hi - lo)
    return np.where(eq, pref * lo ** dim, m)


def sample(rng, lo, hi, dim, dist):
    """One radius per entry of the bound arrays lo, hi."""
    u = rng.random(lo.size)
    if dist == "number":
        return lo + (hi - lo) * u
    a, b = lo ** (1 - dim), hi ** (1 - dim)
    r = (a - u * (a - b)) ** (1.0 / (1 - dim))
    return np.where(hi - lo <= 1e-12 * hi, lo, r)


def strips(band, x_lo, x_hi):
    """x-intervals: coarse | transition strips (one local diameter wide) | band | ... ."""
    h = 0.5 * band.w + band.m          # the fine radii reach to here
    edges = [band.xc - h, band.xc + h]
    for sgn in (-1.0, 1.0):
        s = 0.0
        while s < band.T:
            xpt = np.array([[band.xc + sgn * (h + s), 0.0]])
            ds = min(2.0 * float(band.limits(xpt)[1][0]), band.T - s)
            s += ds
            edges.append(band.xc + sgn * (h + min(s, band.T)))
    e = np.unique(np.clip(np.array(edges + [x_lo, x_hi]), x_lo, x_hi))
    return e[:-1], e[1:]


def initial_state(rng, outline, band, phi, ovl_tol, dist, skip_fine=False):
    """Radii and initial centres (metres) of a multi-resolution packing in a Box outline;
    skip_fine: leave the fine strip |x - xc| <= W/2 + pad empty (nested specimens fill it
    with the particles of the uniform fine packing, fine_region)."""
    lo, hi = outline.bbox
    dim = outline.dim
    a_edges, b_edges = strips(band, lo[0], hi[0])
    hf = 0.5 * band.w + band.m
    xs, rs = [], []
    for a, b in zip(a_edges, b_edges):
        if b - a <= 0:
            continue
        if skip_fine and a >= band.xc - hf * (1 + 1e-12) and b <= band.xc + hf * (1 + 1e-12):
            continue
        slo, shi = lo.copy(), hi.copy()
        slo[0], shi[0] = a, b
        vol = float(np.prod(shi - slo))
        # mean particle volume over the strip (16 samples across it)
        xq = np.zeros((16, dim))
        xq[:, 0] = a + (np.arange(16) + 0.5) / 16 * (b - a)
        rl, rh = band.limits(xq)
        rl = np.minimum(rl * (1.0 + ovl_tol), rh)
        n = int(round(phi * vol / float(mean_volume(dim, rl, rh, dist).mean())))
        if n < 1:
            continue
        # jittered grid of the strip's own cell size, cells in random order
        h = (vol / n) ** (1.0 / dim)
        shape = np.maximum(np.ceil((shi - slo) / h).astype(int), 1)
        grids = np.meshgrid(*[np.arange(k) for k in shape], indexing="ij")
        cells = np.stack([gg.ravel() for gg in grids], axis=1).astype(float)
        pts = slo + (cells + rng.random(cells.shape)) * h
        pts = pts[np.all(pts < shi, axis=1)]
        pts = pts[rng.permutation(pts.shape[0])][:n]
        if pts.shape[0] < n:
            pts = np.concatenate([pts, slo + rng.random((n - pts.shape[0], dim)) * (shi - slo)])
        rl, rh = band.limits(pts)
        rl = np.minimum(rl * (1.0 + ovl_tol), rh)    # the final shrink stays above the range
        r = sample(rng, rl, rh, dim, dist)
        xs.append(pts)
        rs.append(r)
    x = np.concatenate(xs)
    r = np.concatenate(rs)
    # keep every ball inside the outline (the packer's walls would push it in anyway)
    x = np.clip(x, lo + r[:, None], hi - r[:, None])
    return x, r


def violations(band, x, r):
    """Particles whose final centre is in the band with a radius above rmax_f, and particles in
    the coarse zone with a radius below rmin_c (0 and 0 unless the relaxation drifted more than
    the pad)."""
    z = band.zone(x)
    return {"band_above_rmax_fine": int(((z == 0) & (r > band.rmax_f * (1 + 1e-9))).sum()),
            "coarse_below_rmin_coarse": int(((z == 2) & (r < band.rmin_c * (1 - 1e-9))).sum())}


def zone_stats(band, x, r, owner, bonds, dim):
    """Per zone (band, transition, coarse): particles, radii, packing fraction over the zone's
    strip area, mean coordination, aggregate phase fraction."""
    z = band.zone(x)
    deg = np.bincount(bonds.ravel(), minlength=r.size) if bonds.size else np.zeros(r.size, int)
    vp = np.pi * r ** 2 if dim == 2 else 4.0 / 3.0 * np.pi * r ** 3
    out = {}
    for k, name in enumerate(("band", "transition", "coarse")):
        m = z == k
        if not m.any():
            out[name] = {"natoms": 0}
            continue
        out[name] = {"natoms": int(m.sum()), "rmin": float(r[m].min()), "rmax": float(r[m].max()),
                     "rmean": float(r[m].mean()), "coordination_mean": float(deg[m].mean()),
                     "aggregate_phase_fraction": float(vp[m & (owner >= 0)].sum() / vp[m].sum())}
    return out


def fine_region(band, x):
    """Mask of the centres x in the fine strip |x - xc| <= W/2 + pad (the band and its pad):
    the part a nested specimen keeps from the uniform fine packing."""
    return np.abs(np.atleast_2d(x)[:, 0] - band.xc) <= 0.5 * band.w + band.m
