"""Multi-resolution beams (tools/generate --band, doc/tools/generator.md "Multi-resolution
specimens"): fine radii in the band around the notch, coarse radii outside, the transition
without gaps or overlaps beyond the generator's tolerances, bond types correct across it, far
fewer particles than the uniform fine beam; the nested fill (the default) keeps the uniform
fine packing in the band.

One small notched C10 beam (D = 50 mm, fine radii 0.5-1 mm, coarse 2-4 mm, band 48 mm, half
the default for it) and its uniform fine counterpart, about 5 s in all.
"""
import os
import sys
import tempfile
import shutil
import unittest

import numpy as np
from scipy.spatial import cKDTree

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.normpath(os.path.join(HERE, "..", ".."))
sys.path.insert(0, os.path.join(ROOT, "tools"))
from cdem.errors import InputError  # noqa: E402
from cdem.generate import GeneratorConfig, generate, write_outputs  # noqa: E402
from cdem.generate.files import read_data  # noqa: E402
from cdem.generate.multires import PAD, default_band_width  # noqa: E402

BEAM = dict(kind="beam", depth=0.05, material="C10", dmax=8e-3, rmin=0.5e-3, rmax=1e-3, seed=2)
TMP = G = U = None


def setUpModule():
    global TMP, G, U
    TMP = tempfile.mkdtemp(prefix="cdem_multires_")
    cfg = GeneratorConfig(band=0.048, **BEAM)
    G = generate(cfg)
    write_outputs(cfg, G, os.path.join(TMP, "mr"))
    U = generate(GeneratorConfig(**BEAM))


def tearDownModule():
    shutil.rmtree(TMP, ignore_errors=True)


def read_vars(path):
    v = {}
    with open(path) as f:
        for line in f:
            p = line.split()
            if len(p) >= 4 and p[0] == "variable":
                v[p[1]] = p[3] if p[2] == "string" else float(p[3])
    return v


class Geometry:
    """Arrays of the multi-resolution beam, read back from its data file."""

    @classmethod
    def setUpClass(cls):
        d = read_data(os.path.join(TMP, "mr.data"))
        a = d["atoms"]
        cls.x, cls.r = a[:, 5:7], 0.5 * a[:, 3]
        cls.typ, cls.mol = a[:, 2].astype(int), a[:, 1].astype(int)
        cls.bonds = d["bonds"][:, 2:4].astype(int) - 1
        cls.btype = d["bonds"][:, 1].astype(int)
        cls.band = G["band"]
        cls.s = cls.band.s(cls.x)
        cls.lo, cls.hi = cls.band.limits(cls.x)
        cls.zone = cls.band.zone(cls.x)


class TestRadii(Geometry, unittest.TestCase):
    def test_fine_in_band_coarse_outside(self):
        b = self.band
        self.assertAlmostEqual(b.w, 0.048)                    # auto: max(6 d_max, D/4, 40 rmax)
        self.assertEqual((b.rmin_c, b.rmax_c), (2e-3, 4e-3))  # default 4x
        self.assertAlmostEqual(b.T, 10 * (4e-3 - 1e-3))
        band, tr, co = (self.zone == k for k in (0, 1, 2))
        for m in (band, tr, co):
            self.assertGreater(m.sum(), 50)
        eps = 1e-9
        self.assertTrue(np.all(self.r[band] <= b.rmax_f * (1 + eps)))
        self.assertTrue(np.all(self.r[band] >= b.rmin_f * (1 - eps)))
        self.assertTrue(np.all(self.r[co] >= b.rmin_c * (1 - eps)))
        self.assertTrue(np.all(self.r <= b.rmax_c * (1 + eps)))
        # transition: the linear law within the relaxation's drift (the pad, PAD fine rmax)
        pad = PAD * b.rmax_f
        xo = self.x.copy()
        xo[:, 0] = b.xc + np.sign(self.x[:, 0] - b.xc) * (np.abs(self.x[:, 0] - b.xc) + pad)
        xi = self.x.copy()
        xi[:, 0] = b.xc + np.sign(self.x[:, 0] - b.xc) * np.maximum(
            np.abs(self.x[:, 0] - b.xc) - pad, 0.0)
        self.assertTrue(np.all(self.r[tr] <= b.limits(xo)[1][tr] * (1 + eps)))
        self.assertTrue(np.all(self.r[tr] >= b.limits(xi)[0][tr] * (1 - eps)))
        # graded: the mean radius grows across the transition, one bin after the other
        edges = np.linspace(0.0, b.T + 2 * pad, 7)
        means = [self.r[(self.s > e0) & (self.s <= e1)].mean() for e0, e1 in zip(edges[:-1], edges[1:])]
        self.assertTrue(np.all(np.diff(means) > 0), means)
        # the generator's own check
        self.assertEqual(G["stats"]["multires"]["violations"],
                         {"band_above_rmax_fine": 0, "coarse_below_rmin_coarse": 0})

    def test_far_fewer_particles(self):
        n, nu = self.r.size, U["r"].size
        self.assertLess(n, 0.5 * nu, (n, nu))
        # the band holds about the uniform beam's particle density
        ub = np.abs(U["x"][:, 0] - self.band.xc) <= 0.5 * self.band.w
        self.assertLess(abs((self.zone == 0).sum() / ub.sum() - 1.0), 0.05)

    def test_vars(self):
        v = read_vars(os.path.join(TMP, "mr.vars"))
        self.assertAlmostEqual(v["rmin"], 0.5e-3)
        self.assertAlmostEqual(v["rmax"], 4e-3)          # the deck's ghost cut-off needs the coarse
        self.assertAlmostEqual(v["band_w"], 0.048)
        self.assertAlmostEqual(v["band_x_left"], v["x_mid"] - 0.024)
        self.assertAlmostEqual(v["rmax_fine"], 1e-3)
        self.assertAlmostEqual(v["rmin_coarse"], 2e-3)
        self.assertEqual(int(v["natoms"]), self.r.size)


class TestTransitionDense(Geometry, unittest.TestCase):
    def test_no_gaps_no_overlaps(self):
        tree = cKDTree(self.x)
        dd, ii = tree.query(self.x, k=16)
        gap = dd[:, 1:] - self.r[:, None] - self.r[ii[:, 1:]]
        tol = 0.1 * 0.5 * (self.lo[:, None] + self.lo[ii[:, 1:]])   # gap_tol x local rmin
        # no overlap beyond the generator's 1e-6 rmin anywhere
        self.assertGreater(gap.min(), -1e-6 * self.band.rmin_f)
        # every particle's nearest neighbour is within the bond gap tolerance
        self.assertTrue(np.all((gap - tol).min(axis=1) <= 0), (gap - tol).min(axis=1).max())
        # no hole: the largest empty circle between the particles, on a grid of probe points
        # over the interior (2 coarse radii off the faces, 4 fine rmax off the notch), in units
        # of the local rmax: the transition no worse than the uniform fine beam's interior
        # (0.57 for this beam and seed); the band and the coarse zone below one local rmax (the
        # relaxation of this small beam deletes 9 particles to unjam, pack.deleted, which leaves
        # pores of up to 0.8 fine rmax near the band edge; the uniform beam's band: 0.44)
        b = self.band
        L, D = 4 * 0.05, 0.05
        gx, gy = np.meshgrid(np.linspace(2 * b.rmax_c, L - 2 * b.rmax_c, 800),
                             np.linspace(2 * b.rmax_c, D - 2 * b.rmax_c, 200))
        p = np.column_stack([gx.ravel(), gy.ravel()])
        notch = (np.abs(p[:, 0] - b.xc) < 1e-3 + 4 * b.rmax_f) & (p[:, 1] < 0.01 + 4 * b.rmax_f)
        p = p[~notch]
        dp, ip = tree.query(p, k=16)
        hole = np.maximum((dp - self.r[ip]).min(axis=1), 0.0) / b.limits(p)[1]
        # (measured over seeds 1-4, both fills, in local rmax: band 0.42-0.81, transition
        # 0.43-0.92 (0.46 here), coarse 0.48-1.05 (1.05 here: a deleted coarse particle))
        zp = b.zone(p)
        for k, lim in ((0, 1.0), (1, 0.6), (2, 1.25)):
            self.assertLess(hole[zp == k].max(), lim, k)

    def test_coordination_and_density_per_zone(self):
        z = G["stats"]["multires"]["zones"]
        # bonds per particle: band and transition as the uniform packing (4.2-4.4); the coarse
        # zone of this small beam is mostly wall layers (about 100 particles), hence lower
        for k, lim in (("band", 4.0), ("transition", 4.0), ("coarse", 3.3)):
            self.assertGreater(z[k]["coordination_mean"], lim, k)
        st = G["stats"]
        self.assertEqual(st["coordination"]["n_zero"], 0)
        self.assertLess(st["max_overlap_over_rmin"], 1e-6)
        self.assertGreater(st["packing_fraction"], 0.79)


class TestBondsAcross(Geometry, unittest.TestCase):
    def test_types_and_completeness(self):
        i, j = self.bonds[:, 0], self.bonds[:, 1]
        owner = np.where(self.typ == 2, self.mol, 0)
        want = np.where((owner[i] == 0) & (owner[j] == 0), 1,
                        np.where((owner[i] > 0) & (owner[i] == owner[j]), 3, 2))
        self.assertTrue(np.array_equal(self.btype, want))
        # every pair within the local tolerance is bonded, and only those
        tree = cKDTree(self.x)
        pairs = tree.query_pairs(2 * self.r.max() + 0.1 * self.band.rmin_c, output_type="ndarray")
        a, c = pairs[:, 0], pairs[:, 1]
        gap = np.linalg.norm(self.x[a] - self.x[c], axis=1) - self.r[a] - self.r[c]
        tol = 0.1 * 0.5 * (self.lo[a] + self.lo[c])
        near = {(int(p), int(q)) for p, q in np.sort(pairs[gap <= tol], axis=1)}
        got = {(int(p), int(q)) for p, q in np.sort(self.bonds, axis=1)}
        self.assertEqual(near, got)
        # the types across the transition: bonds between zones and bonds with a transition or
        # coarse particle include all three types
        zi, zj = self.zone[i], self.zone[j]
        self.assertGreater(((zi == 0) & (zj == 1) | (zi == 1) & (zj == 0)).sum(), 20)
        self.assertGreater(((zi == 2) & (zj == 1) | (zi == 1) & (zj == 2)).sum(), 10)
        outside = (zi > 0) | (zj > 0)
        self.assertEqual(set(np.unique(self.btype[outside])), {1, 2, 3})
        # the aggregates are kept everywhere: particle-phase fraction per zone near 0.35
        for k, v in G["stats"]["multires"]["zones"].items():
            self.assertLess(abs(v["aggregate_phase_fraction"] - 0.35), 0.08, k)


class TestNested(unittest.TestCase):
    """band_fill nested (the default): the fine strip is the uniform fine packing of the same
    seed, so a band and the uniform beam (or two band widths) differ only outside it."""

    @staticmethod
    def strip(g, lo, hi):
        x, r = g["x"], g["r"]
        m = (x[:, 0] > lo) & (x[:, 0] < hi)
        return {(round(a, 12), round(c, 12), round(q, 12)) for (a, c), q in zip(x[m], r[m])}

    def test_band_is_the_uniform_packing(self):
        b = G["band"]
        lo, hi = b.xc - 0.5 * b.w, b.xc + 0.5 * b.w
        mine, uni = self.strip(G, lo, hi), self.strip(U, lo, hi)
        self.assertGreater(len(uni), 500)
        self.assertEqual(mine, uni)          # same centres and radii, to 1e-12 m
        # the same aggregates
        self.assertTrue(np.array_equal(G["agg_c"], U["agg_c"]))
        self.assertTrue(np.array_equal(G["agg_r"], U["agg_r"]))
        # ... and not so with the first generator (one packing of the graded radii)
        I = generate(GeneratorConfig(band=0.048, band_fill="independent", **BEAM))
        self.assertLess(len(self.strip(I, lo, hi) & uni), 0.05 * len(uni))

    def test_two_widths_share_the_narrow_band(self):
        b = G["band"]
        W2 = generate(GeneratorConfig(band=2 * b.w, **BEAM))
        lo, hi = b.xc - 0.5 * b.w, b.xc + 0.5 * b.w
        self.assertEqual(self.strip(W2, lo, hi), self.strip(G, lo, hi))
        self.assertGreater(W2["r"].size, G["r"].size)

    def test_refused(self):
        with self.assertRaises(InputError):
            generate(GeneratorConfig(band=0.048, band_fill="mixed", **BEAM))

    def test_default_width(self):
        # 12 d_max, at least D/2 and 80 rmax: D1 and D3 C10 (d_max 10.5 mm), a fine mortar
        self.assertAlmostEqual(default_band_width(0.1, 10.5e-3, 0.5e-3), 0.126)
        self.assertAlmostEqual(default_band_width(0.4, 10.5e-3, 0.5e-3), 0.2)
        self.assertAlmostEqual(default_band_width(0.04, 0.0, 0.5e-3), 0.04)


class TestRefusals(unittest.TestCase):
    def test_refused(self):
        for kw in (dict(kind="rect", band="auto"), dict(kind="beam", band=0.05, count=100),
                   dict(kind="beam", coarse_rmin=1e-3), dict(kind="beam", band="wide"),
                   dict(kind="beam", band=0.05, rmin=1e-3, rmax=2e-3, coarse_rmax=1e-3),
                   dict(kind="beam", band=1e-4)):
            with self.assertRaises(InputError, msg=kw):
                generate(GeneratorConfig(**kw))


if __name__ == "__main__":
    unittest.main()
