"""Linear contact with deformability-method stiffness (pair granular,
normal hooke/deform + tangential linear_history/ratio), doc/theory/README.md 1.2.

Analytic checks:
- static force k_n * overlap with k_n = E* A_c / (R_i + R_j), 2D and 3D;
- undamped head-on collision of two disks: contact duration
  pi sqrt(m_eff / k_n) and restitution 1;
- Coulomb threshold: a tangential load ramped slowly on a disk pressed
  with F_n starts sliding at mu F_n.
- hooke/series (two particle springs in series): static forces 2D/3D, the
  tangential stiffness that follows it; in the decks (-var contact series) the
  same run as hooke/deform on equal disks, a stiffer one on unequal disks, an
  unknown value refused before anything runs, a resume with another contact refused.
"""
import math
import os
import unittest

import numpy as np

import cdemtest as ct

HEAD = """
units si
dimension {dim}
boundary f f {zb}
atom_style sphere
atom_modify map array
comm_modify vel yes
region box block -5 5 -5 5 {zlo} {zhi}
create_box 1 box
create_atoms 1 single 0 0 0
create_atoms 1 single {x2} 0 0
set atom 1 diameter {d1}
set atom 2 diameter {d2}
set group all {dens} 1000
pair_style granular
pair_coeff * * hooke/{form} {E} {t} 0 tangential linear_history/ratio {kappa} {mu} damping velocity
neighbor 0.1 bin
"""


def deck_head(dim=2, x2=1.49, d1=1.0, d2=2.0, E=1000.0, t=1.0, kappa=1.5, mu=0.5, form="deform"):
    return HEAD.format(form=form, dim=dim, zb="p" if dim == 2 else "f", zlo=-0.5 if dim == 2 else -5,
                       zhi=0.5 if dim == 2 else 5, x2=x2, d1=d1, d2=d2,
                       dens="density/disc" if dim == 2 else "density", E=E, t=t,
                       kappa=kappa, mu=mu)


class ContactStiffness(ct.LammpsTestCase):
    def static_force(self, dim, form="deform"):
        deck = deck_head(dim=dim, form=form) + """
compute f all property/atom fx
variable f1 equal fx[1]
thermo_style custom step v_f1
thermo_modify format float %.10g
run 0
print "FORCE ${f1}"
"""
        log = ct.run(deck, self.work)
        return float(log.split("FORCE ")[-1].split()[0])

    def test_2d(self):
        # R 0.5 and 1, overlap 0.01, E* 1000, t 1: k = 1000*2*0.5*1/1.5
        self.assertAlmostEqual(-self.static_force(2), 1000 * 2 * 0.5 / 1.5 * 0.01, places=9)

    def test_3d(self):
        self.assertAlmostEqual(-self.static_force(3), 1000 * math.pi * 0.25 / 1.5 * 0.01, places=9)

    def test_series_2d(self):
        # hooke/series: springs 2 E* t of each disk in series, k = E* t = 1000 for any radii
        self.assertAlmostEqual(-self.static_force(2, "series"), 1000 * 1.0 * 0.01, places=9)

    def test_series_3d(self):
        # pi E* R1 R2 / (R1 + R2)
        self.assertAlmostEqual(-self.static_force(3, "series"), 1000 * math.pi * 0.5 / 1.5 * 0.01,
                               places=9)

    def test_series_tangential_follows_its_normal(self):
        # linear_history/ratio takes k_s = k_n / kappa from the normal model.  No time
        # integration: disk 2 keeps its place and its velocity v, so after N steps the
        # stored tangential displacement is N v dt and F_t = k_n N v dt / kappa
        v, dt, n, kappa = 0.1, 1e-3, 10, 1.5
        for form, kn in (("deform", 1000 * 2 * 0.5 / 1.5), ("series", 1000.0)):
            deck = deck_head(form=form, kappa=kappa, mu=10.0) + f"""
group two id 2
velocity two set 0 {v} 0
timestep {dt}
variable fy equal fy[1]
thermo_modify format float %.12g
run {n}
print "FT ${{fy}}"
"""
            log = ct.run(deck, self.work)
            ft = float(log.split("FT ")[-1].split()[0])
            self.assertAlmostEqual(ft, kn / kappa * n * v * dt, delta=1e-6 * kn / kappa * n * v * dt,
                                   msg=form)

    def test_bad_coefficients(self):
        for E, t, kappa, mu, bad in [(-1, 1, 1.5, 0.5, "E* = -1"), (1000, 0, 1.5, 0.5, "t = 0"),
                                     (1000, 1, 0, 0.5, "kappa* = 0"), (1000, 1, 1.5, -0.1, "mu = -0.1")]:
            for form in ("deform", "series"):
                msg = ct.run(deck_head(E=E, t=t, kappa=kappa, mu=mu, form=form) + "run 0\n",
                             self.work, expect_error=True)
                self.assertIn(bad, msg)


class Collision(ct.LammpsTestCase):
    def test_duration_and_restitution(self):
        R1, R2, E, t, rho, v = 0.5, 1.0, 1000.0, 1.0, 1000.0, 0.01
        m1, m2 = math.pi * R1**2 * rho, math.pi * R2**2 * rho
        meff = m1 * m2 / (m1 + m2)
        kn = E * 2 * R1 * t / (R1 + R2)
        T = math.pi * math.sqrt(meff / kn)
        dt = T / 4000
        deck = deck_head(x2=R1 + R2 + 0.002) + f"""
velocity all set 0 0 0
set atom 1 vx {v / 2}
set atom 2 vx {-v / 2}
fix 1 all nve/sphere disc
fix 2 all enforce2d
timestep {dt}
variable gap equal x[2]-x[1]-{R1 + R2}
variable vrel equal vx[2]-vx[1]
fix p all print 1 "$(step) ${{gap}} ${{vrel}}" file out.txt screen no title "# step gap vrel"
run {int(1.2 * T / dt + 0.002 / v / dt)}
"""
        ct.run(deck, self.work)
        d = ct.read_table(os.path.join(self.work, "out.txt"))
        inside = np.where(d["gap"] < 0)[0]
        self.assertGreater(len(inside), 100)
        duration = (inside[-1] - inside[0] + 1) * dt
        # the duration is resolved to one step out of 4000
        self.assertAlmostEqual(duration / T, 1.0, delta=2.0 / 4000)
        e = -d["vrel"][-1] / (-v)
        self.assertAlmostEqual(e, 1.0, delta=1e-6)  # restitution 1, no damping


class CoulombSliding(ct.LammpsTestCase):
    def test_slip_at_mu_fn(self):
        # disk 2 pressed on disk 1 (held) with Fn, tangential load ramped to 1.1 mu Fn;
        # disk 2 has no rotational integration so the contact must slide, not roll.
        R1 = R2 = 0.5
        E, t, kappa, mu, rho = 1000.0, 1.0, 1.5, 0.5, 1000.0
        kn = E * 2 * R1 * t / (R1 + R2)
        Fn = 1.0
        overlap = Fn / kn
        m = math.pi * R2**2 * rho
        T = 2 * math.pi * math.sqrt(m / (kn / kappa))
        dt = T / 200
        nsteps = 40000
        deck = deck_head(x2=R1 + R2 - overlap, d1=2 * R1, d2=2 * R2, E=E, t=t, kappa=kappa, mu=mu) + f"""
group mover id 2
fix 1 mover nve
fix 2 all enforce2d
variable ft equal {1.1 * mu * Fn}*step/{nsteps}
fix push mover addforce {-Fn} v_ft 0
timestep {dt}
variable ft_now equal v_ft
variable y2 equal y[2]
fix p all print 20 "$(step) ${{ft_now}} ${{y2}}" file out.txt screen no title "# step ft y"
run {nsteps}
"""
        ct.run(deck, self.work)
        d = ct.read_table(os.path.join(self.work, "out.txt"))
        ks = kn / kappa
        # while stuck the disk follows the spring, y = ft / ks (quasi-static ramp)
        stuck = d["y"] - d["ft"] / ks
        slip = np.where(np.abs(stuck) > 0.05 * mu * Fn / ks)[0]
        self.assertGreater(len(slip), 0, "never slid")
        f_slip = d["ft"][slip[0]]
        # slip onset within 5 % of mu Fn (the ramp is quasi-static: 200 steps per period)
        self.assertAlmostEqual(f_slip / (mu * Fn), 1.0, delta=0.05)
        self.assertTrue(np.all(np.abs(stuck[: max(slip[0] - 5, 1)]) < 0.05 * mu * Fn / ks))


class ContactDeckOption(ct.LammpsTestCase):
    """-var contact deform|series in the calibration decks (examples/common/setup.lmp)."""

    @classmethod
    def setUpClass(cls):
        from test_examples import Specimens, generate
        b = Specimens.make()
        # equal disks and disks of radius ratio 2, 20 mm square, M02
        cls.mono = generate(os.path.join(b, "cube_mono"), "rect", "--width", "0.02",
                            "--height", "0.02", "--material", "M02", "--rmin", "0.8e-3",
                            "--rmax", "0.8e-3")
        cls.poly = generate(os.path.join(b, "cube_poly"), "rect", "--width", "0.02",
                            "--height", "0.02", "--material", "M02", "--rmin", "0.5e-3",
                            "--rmax", "1e-3")

    def curve(self, data, contact, name, steps=3000):
        from test_examples import run_deck
        out = os.path.join(self.work, name)
        run_deck("calibration/in.compression", self.work, data=data, specimen="cube20",
                 outdir=out, vplaten=0.1, maxsteps=steps, dumps=0, contact=contact)
        return ct.read_table(os.path.join(out, "curve.txt")), out

    def elastic_ratio(self, data, name):
        """Platen force with contact series over the one with deform at the last sample
        (the same platen travel, 1000 steps: before any failure)."""
        a, out_a = self.curve(data, "deform", name + "_deform", steps=1000)
        b, out = self.curve(data, "series", name + "_series", steps=1000)
        with open(os.path.join(out, "meta.txt")) as fh:
            self.assertIn("contact series", fh.read())
        for o in (out_a, out):
            with open(os.path.join(o, "events.txt")) as fh:
                ev = fh.read().split("ITEM: NUMBER OF ENTRIES\n")[1:]
            self.assertTrue(ev)
            self.assertTrue(all(e.split()[0] == "0" for e in ev), "a bond failed: " + o)
        k = len(a["force"]) - 1
        self.assertEqual(a["disp"][k], b["disp"][k])
        self.assertGreater(a["force"][k], 0.0)
        return b["force"][k] / a["force"][k]

    def test_stiffer_by_at_most_the_radius_bound(self):
        # every contact spring gets (R_i + R_j) / (2 min(R_i, R_j)) x stiffer, between 1 and
        # (rmin + rmax) / (2 rmin); the bonds are unchanged.  An elastic network whose
        # springs all stiffen by factors in [1, c] stiffens by a factor in [1, c]:
        # equal disks -> 1: the two forms are the same spring to round-off, which the
        # dynamics amplify where a nearly touching pair starts its contact a step earlier
        # or later (5e-5 measured after 1000 steps); ratio 2 -> at most 1.5, and measurably
        # more than 1 (half the pair stiffness is the contact's; 1.0085 measured after
        # 1000 steps, while the start ramp's dynamics still count)
        near = self.elastic_ratio(self.mono, "mono")
        self.assertAlmostEqual(near, 1.0, delta=1e-3)
        poly = self.elastic_ratio(self.poly, "poly")
        self.assertGreater(poly, 1.004)
        self.assertLess(poly, 1.5)
        self.assertGreater(poly - 1.0, 3.0 * abs(near - 1.0))

    def test_unknown_value_refused(self):
        deck = "include %s\n" % os.path.join(ct.ROOT, "examples", "calibration", "in.compression")
        err = ct.run(deck, self.work, expect_error=True,
                     variables={"root": ct.ROOT, "data": self.mono, "contact": "min",
                                "outdir": os.path.join(self.work, "bad")})
        self.assertIn("unknown -var contact min", err)
        self.assertIn("deform", err)
        self.assertFalse(os.path.exists(os.path.join(self.work, "bad", "curve.txt")))

    def test_resume_with_another_contact_refused(self):
        from test_examples import run_deck
        out = os.path.join(self.work, "ck")
        run_deck("calibration/in.compression", self.work, data=self.poly, specimen="cube20",
                 outdir=out, vplaten=0.1, restart_every=1000, maxsteps=1500, dumps=0,
                 contact="series")
        deck = "include %s\n" % os.path.join(ct.ROOT, "examples", "calibration", "in.compression")
        err = ct.run(deck, self.work, expect_error=True,
                     variables={"root": ct.ROOT, "outdir": out, "resume": 1, "contact": "deform"})
        self.assertIn("differ from the checkpoint", err)
        self.assertIn("contact series", err)


if __name__ == "__main__":
    unittest.main()
