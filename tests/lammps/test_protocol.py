"""Loading protocol preset (-var protocol study, examples/common/protocol.lmp) and the flat
rigid-wall supports of three-point bending (-var supports wall, examples/common/tpb_walls.lmp).

Stated behaviour: protocol study sets the platen velocity to 0.002 m/s for bending
(prism, notched beams) with flat-wall supports, and to 0.01 m/s for compression, tension and
the Brazilian disc; a -var on the command line wins; an unknown protocol or supports value
stops with an error naming it.  Wall supports carry the beam: at the peak the two support
reactions balance the platen force within 5 % at 50 % and 80 % of the peak on the rising
branch (quasi-static, no gravity), about half each, and the flat walls
touch the specimen at the start (no gap: the first contact force appears within the ramp).

Specimens at coarse radii (1-2 mm), a few hundred particles; about 30 s on 2 cores.
"""
import os

import numpy as np

import cdemtest as ct
from cdem.post import lammps_io
from test_examples import Specimens, generate, results, run_deck


class Protocol(ct.LammpsTestCase):
    @classmethod
    def setUpClass(cls):
        b = Specimens.make()
        cls.prism = generate(os.path.join(b, "prism_p"), "prism", "--scale", "0.5",
                             "--material", "M02", "--rmin", "1e-3", "--rmax", "2e-3")
        cls.cube = generate(os.path.join(b, "cube_p"), "rect", "--width", "0.02", "--height",
                            "0.02", "--material", "M02", "--rmin", "1e-3", "--rmax", "2e-3")

    def meta(self, out):
        return lammps_io.read_keyvalue(os.path.join(out, "meta.txt"))

    def test_study_bending_velocity_and_walls(self):
        out = os.path.join(self.work, "prism_study")
        log = run_deck("calibration/in.prism_bending", self.work, data=self.prism, outdir=out,
                       protocol="study", maxsteps=300, ncheck=100, dumps=0)
        m = self.meta(out)
        self.assertAlmostEqual(float(m["vplaten"]), 0.002, places=12)
        self.assertEqual(m["supports"], "wall")
        self.assertIn("protocol study (prism)", log)

    def test_study_compression_velocity(self):
        out = os.path.join(self.work, "cube_study")
        run_deck("calibration/in.compression", self.work, data=self.cube, outdir=out,
                 specimen="cube20", protocol="study", maxsteps=300, ncheck=100, dumps=0)
        self.assertAlmostEqual(float(results(out)["vplaten"]), 0.01, places=12)

    def test_command_line_wins(self):
        out = os.path.join(self.work, "prism_v")
        run_deck("calibration/in.prism_bending", self.work, data=self.prism, outdir=out,
                 protocol="study", vplaten=0.03, supports="roller", maxsteps=200, ncheck=100,
                 dumps=0)
        m = self.meta(out)
        self.assertAlmostEqual(float(m["vplaten"]), 0.03, places=12)
        self.assertEqual(m["supports"], "roller")

    def test_bad_values_refused(self):
        for var, val, needle in (("protocol", "studdy", "studdy"), ("supports", "pins", "pins"),
                                 # contact friction off takes the platen's with it: the
                                 # beam would rest on frictionless supports only
                                 ("friction", "0", "mu_sup 0.0 and mu_plat 0")):
            txt = ct.run("include %s\n" % os.path.join(ct.ROOT, "examples", "calibration",
                                                       "in.prism_bending"),
                         os.path.join(self.work, "bad_" + var), expect_error=True,
                         variables={"root": ct.ROOT, "data": self.prism, var: val,
                                    "outdir": os.path.join(self.work, "bad_" + var)})
            self.assertIn(needle, txt)

    def test_frictionless_contacts_with_platen_friction(self):
        # friction 0 with the platen's friction given explicitly passes the guard and runs
        out = os.path.join(self.work, "prism_mu0")
        run_deck("calibration/in.prism_bending", self.work, data=self.prism, outdir=out,
                 friction=0, mu_plat=0.5, maxsteps=200, ncheck=100, dumps=0)
        self.assertEqual(int(results(out)["steps"]), 200)

    def test_wall_supports_balance(self):
        out = os.path.join(self.work, "prism_walls")
        run_deck("calibration/in.prism_bending", self.work, data=self.prism, outdir=out,
                 supports="wall", vplaten=0.05, dumps=0)
        r = results(out)
        c = lammps_io.read_columns(os.path.join(out, "curve.txt"))
        k = int(np.argmax(c["force"]))
        P = c["force"][k]
        self.assertGreater(P, 0.0)
        self.assertAlmostEqual(r["peak_force"], P, delta=1e-6 * P)
        for frac in (0.5, 0.8):   # on the rising branch (the peak itself is dynamic)
            i = int(np.argmax(c["force"] > frac * P))
            self.assertLess(abs(c["force"][i] - c["R_left"][i] - c["R_right"][i]) / P, 0.05)
            # the supports carry about half each (symmetric specimen, +-20 %: layout)
            self.assertLess(abs(c["R_left"][i] - c["R_right"][i]) / c["force"][i], 0.2)
        # the walls touch at the start: load within the velocity ramp (first 10 % of the
        # platen travel to the peak)
        first = int(np.argmax(c["force"] > 1e-3 * P))
        self.assertLess(c["disp"][first], 0.1 * c["disp"][k])
