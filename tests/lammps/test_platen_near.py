"""The compression decks' platen groups (examples/common/platen_near.lmp): the two platen
wall fixes act only on the particles whose centres lie within -var wmargin of the
platen faces, and the band grows when a particle comes within rmax + rmin of a face.

Stated behaviour: the same forces as platen fixes acting on every particle, bit for bit
(a particle joins the band before it can touch a platen, and a particle that never
touched a wall fix carries no contact history).  Checked on a 20 mm M02 cube (radii
0.5-1 mm, 175 disks):
- at the default band, the quasi-static run to its peak against -var wmargin -1:
  every curve.txt row and events.txt identical;
- at the smallest band allowed (2 rmax + rmin), the cube crushed at 1 m/s well past its
  peak, where particles far from the ends are pushed towards a platen: the band grows
  during the run (its message is printed) and the outputs are again those of -var wmargin -1;
- the Brazilian disc between flat platens (40 mm, C10, radii 1-2 mm), 20 000 steps, at
  the default against -1;
- refused with an ERROR naming the value and the minimum: a band below 2 rmax + rmin.
The beam deck's support and platen groups (wmargin of tpb.lmp) grow the same way: the
50 mm test beam at 1 m/s to 2.5 mm of platen travel at the smallest margin (2 rmax)
against -1, and a margin below 2 rmax refused.
About 70 s on one core.
"""
import os

import cdemtest as ct
from test_deck_guards import run_deck as run_checked
from test_examples import Specimens, generate, run_deck, small_cube


class PlatenBand(ct.LammpsTestCase):
    @classmethod
    def setUpClass(cls):
        cls.cube = small_cube("cube_band")
        cls.disc = generate(os.path.join(Specimens.make(), "disc_band"), "disc", "--diameter",
                            "0.04", "--material", "C10", "--rmin", "1e-3", "--rmax", "2e-3")

    def run_pair(self, name, band, **v):
        outs = []
        for b in (band, -1):
            out = os.path.join(self.work, "%s_wmargin%s" % (name, b))
            kw = dict(v, wmargin=b) if b is not None else dict(v)
            log = run_deck("calibration/in.compression", self.work, data=self.cube,
                           material="M02", dumps=0, outdir=out, **kw)
            outs.append((out, log))
        return outs

    @staticmethod
    def read(path):
        with open(path) as f:
            return f.read()

    def assertSameOutputs(self, a, b):
        for name in ("curve.txt", "events.txt"):
            ta, tb = self.read(os.path.join(a, name)), self.read(os.path.join(b, name))
            self.assertGreater(len(ta.splitlines()), 10, name)
            self.assertEqual(ta, tb, name)

    def test_default_band_is_exact(self):
        (a, log), (b, _) = self.run_pair("default", None, maxsteps=70000)
        self.assertIn("particles within wmargin 0.0041 m", log)
        n_band = [l for l in log.splitlines() if l.startswith("concrete-dem: the platens act")]
        self.assertEqual(len(n_band), 1, log[-3000:])
        self.assertSameOutputs(a, b)
        # past the peak: the comparison covers failures
        self.assertGreater(len(self.read(os.path.join(a, "events.txt")).splitlines()), 20)

    def test_growing_band_is_exact(self):
        (a, log), (b, _) = self.run_pair("crushed", 2.5e-3, vplaten=1, dmax=0.008,
                                         stop_frac=0)
        grown = [l for l in log.splitlines() if "came within rmax + rmin of a platen" in l
                 and not l.startswith("print")]
        self.assertGreater(len(grown), 0, log[-3000:])
        self.assertSameOutputs(a, b)

    def test_brazilian_flat_is_exact(self):
        # the 40 mm C10 disc (radii 1-2 mm) between flat platens, 20 000 steps (elastic
        # branch and first failures), against every particle
        outs = []
        for b in (None, -1):
            out = os.path.join(self.work, "disc_wmargin%s" % b)
            kw = {} if b is None else dict(wmargin=b)
            log = run_deck("calibration/in.brazilian", self.work, data=self.disc,
                           material="C10", dumps=0, outdir=out, maxsteps=20000, **kw)
            outs.append((out, log))
        self.assertIn("concrete-dem: the platens act on the", outs[0][1])
        self.assertNotIn("concrete-dem: the platens act on the", outs[1][1])
        self.assertSameOutputs(outs[0][0], outs[1][0])

    def test_beam_groups_grow_exactly(self):
        # the beam deck's support and platen groups (tpb.lmp, tpb_wall_near.lmp): the 50 mm
        # test beam (radii 1-2 mm) driven at 1 m/s to 2.5 mm of platen travel, far past its
        # peak, at the smallest margin (2 rmax): atoms come near a support and join; the
        # outputs are those of -var wmargin -1
        from test_examples import small_notched_beam
        data = small_notched_beam("beam_near")
        outs = []
        for w in (4e-3, -1):
            out = os.path.join(self.work, "beam_wmargin%s" % w)
            log = run_deck("beam/in.beam", self.work, data=data, outdir=out, vplaten=1,
                           stop_frac=0, dmax=0.0025, dumps=0, wmargin=w)
            outs.append((out, log))
        grown = [l for l in outs[0][1].splitlines()
                 if l.startswith("concrete-dem tpb: step") and "came within wmargin" in l]
        self.assertGreater(len(grown), 0, outs[0][1][-3000:])
        self.assertSameOutputs(outs[0][0], outs[1][0])
        # refused: a margin that would leave out atoms touching a support
        code, out = run_checked("beam/in.beam", self.work, data=data, wmargin="1e-3",
                                outdir=os.path.join(self.work, "beam_narrow"))
        self.assertNotEqual(code, 0)
        self.assertIn("ERROR: wmargin 1e-3: use at least 2 rmax = 0.004 m", out)

    def test_narrow_band_refused(self):
        code, out = run_checked("calibration/in.compression", self.work, data=self.cube,
                                material="M02", dumps=0, wmargin="1.2e-3",
                                outdir=os.path.join(self.work, "narrow"))
        self.assertNotEqual(code, 0)
        err = [l for l in out.splitlines() if l.startswith("ERROR")]
        self.assertTrue(any("wmargin 1.2e-3" in l and "2 rmax + rmin = 0.0025 m" in l
                            for l in err), out[-2000:])


if __name__ == "__main__":
    import unittest
    unittest.main()
