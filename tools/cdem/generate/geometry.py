"""Specimen outlines and the notch slot, dimension-generic (2D disks, 3D spheres).

An outline is a convex container made of walls.  It can
  * sample points uniformly inside itself, inset by a per-point radius,
  * report, for particle centres x and radii r, the wall overlaps and the
    inward wall normals (used by the packer as repulsive walls),
  * give the depth of a point below its surface (distance to the boundary,
    positive inside), used to keep aggregates inside the specimen.

Coordinates are plain numpy arrays of shape (N, dim).  Nothing here loops
over particles.
"""
import numpy as np


class Box:
    """Axis-aligned rectangle (2D) or box (3D) [lo, hi]."""

    kind = "box"

    def __init__(self, lo, hi):
        self.lo = np.asarray(lo, dtype=float)
        self.hi = np.asarray(hi, dtype=float)
        if self.lo.shape != self.hi.shape or np.any(self.hi <= self.lo):
            raise ValueError("Box: need lo < hi in every dimension")
        self.dim = self.lo.size

    @property
    def volume(self):
        return float(np.prod(self.hi - self.lo))

    @property
    def bbox(self):
        return self.lo.copy(), self.hi.copy()

    def scaled(self, s):
        return Box(self.lo * s, self.hi * s)

    def sample(self, rng, inset):
        """One uniform point per entry of `inset`, with a ball of that radius inside."""
        inset = np.asarray(inset, dtype=float)[:, None]
        span = (self.hi - self.lo)[None, :] - 2.0 * inset
        if np.any(span <= 0):
            raise ValueError("Box.sample: inset larger than half the box")
        return self.lo[None, :] + inset + rng.random((inset.shape[0], self.dim)) * span

    def depth(self, x):
        x = np.atleast_2d(x)
        return np.minimum((x - self.lo).min(axis=1), (self.hi - x).min(axis=1))

    def wall_overlaps(self, x, r, idx):
        """Overlaps of particles idx with the walls.

        Returns (p, delta, n): particle indices, overlaps > 0 and inward unit
        normals (shape (M, dim)); a corner particle appears once per wall.
        """
        out_p, out_d, out_n = [], [], []
        xs, rs = x[idx], r[idx]
        for k in range(self.dim):
            for side, (plane, sgn) in enumerate(((self.lo[k], 1.0), (self.hi[k], -1.0))):
                d = rs - sgn * (xs[:, k] - plane)
                m = d > 0
                if np.any(m):
                    nrm = np.zeros((int(m.sum()), self.dim))
                    nrm[:, k] = sgn
                    out_p.append(idx[m])
                    out_d.append(d[m])
                    out_n.append(nrm)
        if not out_p:
            return (np.zeros(0, dtype=np.int64), np.zeros(0), np.zeros((0, self.dim)))
        return np.concatenate(out_p), np.concatenate(out_d), np.concatenate(out_n)

    def describe(self):
        return {"outline": "box", "lo": self.lo.tolist(), "hi": self.hi.tolist()}


class Ball:
    """Circle (2D) or sphere (3D) of radius R centred at c."""

    kind = "ball"

    def __init__(self, centre, R):
        self.c = np.asarray(centre, dtype=float)
        self.R = float(R)
        if self.R <= 0:
            raise ValueError("Ball: radius must be positive")
        self.dim = self.c.size

    @property
    def volume(self):
        return float(np.pi * self.R ** 2 if self.dim == 2 else 4.0 / 3.0 * np.pi * self.R ** 3)

    @property
    def bbox(self):
        return self.c - self.R, self.c + self.R

    def scaled(self, s):
        return Ball(self.c * s, self.R * s)

    def sample(self, rng, inset):
        inset = np.asarray(inset, dtype=float)
        n = inset.size
        Rin = self.R - inset
        if np.any(Rin <= 0):
            raise ValueError("Ball.sample: inset larger than the radius")
        g = rng.standard_normal((n, self.dim))
        g /= np.linalg.norm(g, axis=1)[:, None]
        rad = Rin * rng.random(n) ** (1.0 / self.dim)
        return self.c[None, :] + g * rad[:, None]

    def depth(self, x):
        x = np.atleast_2d(x)
        return self.R - np.linalg.norm(x - self.c, axis=1)

    def wall_overlaps(self, x, r, idx):
        xs = x[idx] - self.c
        rho = np.linalg.norm(xs, axis=1)
        d = r[idx] + rho - self.R
        m = d > 0
        rho_m = np.maximum(rho[m], 1e-300)
        return idx[m], d[m], -xs[m] / rho_m[:, None]

    def describe(self):
        return {"outline": "ball", "centre": self.c.tolist(), "R": self.R}


class Slot:
    """Notch slot cut from the face y = y0 upwards: |x - xc| < w/2, y < y0 + a0.

    The slot is open below y0 (it starts at the face) and runs through the
    whole thickness in 3D.  Its tip is flat (a rectangle).
    """

    def __init__(self, xc, width, depth, y0):
        self.xc, self.w, self.a0, self.y0 = float(xc), float(width), float(depth), float(y0)

    def distance(self, x):
        """Euclidean distance from points to the slot (0 inside)."""
        x = np.atleast_2d(x)
        dx = np.maximum(np.abs(x[:, 0] - self.xc) - 0.5 * self.w, 0.0)
        dy = np.maximum(x[:, 1] - (self.y0 + self.a0), 0.0)
        return np.hypot(dx, dy)

    def intersects(self, x, r, clearance=0.0):
        """True where a ball (centre x, radius r) reaches into the slot."""
        return self.distance(x) < np.asarray(r) + clearance

    def describe(self):
        return {"xc": self.xc, "width": self.w, "depth": self.a0, "y0": self.y0}
