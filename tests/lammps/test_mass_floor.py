"""Mass floor (-var mfloor r_f, examples/common/styles.lmp; doc/examples.md "Mass floor").

Stated behaviour:
- every disk lighter than a disk of radius r_f gets that disk's mass, pi r_f^2 rho t; the
  heavier disks keep their own; the radii (and so the contact and bond geometry) do not change;
- the stable time step grows by exactly max(rmin, r_f) / rmin (2D: the pair stiffness does
  not depend on the radius, the lightest mass is now the floor's);
- the self weight stays the real one: with gravity the support reactions of the beam settled
  to rest carry the weight of the real masses plus the platen's force (within 1 %), and W is
  the same number as without the floor;
- in the elastic range the force at a given platen travel does not depend on the masses
  (quasi-static loading): within 2 % of the run without the floor at half the steps (dt x 2);
- a negative value stops the deck with an error naming it; mfloor <= rmin changes nothing;
- 3D: the light spheres get 4/3 pi r_f^3 rho, dt grows by r_f / rmin as well (K_max is taken
  at r_f), and the floored packing stays stable at that dt: free vibration from a random
  displacement, no damping, 3000 steps, the kinetic energy of the last 1000 steps no more
  than 2x that of the first 1000 (a time step 3x too large makes it grow by orders of
  magnitude, checked as the control).

Specimens at coarse radii (1-2 mm), a few hundred disks; about 30 s on 1 core.
"""
import math
import os
import re

import numpy as np

import cdemtest as ct
import test_3d
from test_examples import Specimens, generate, run_deck

COMMON = os.path.join(ct.ROOT, "examples", "common")


def vibration_deck(out, dim, damping=None, dump_masses=False):
    """The decks' set-up, then free vibration for 3000 steps from a random displacement of
    1e-7 m (2D: in the plane), optionally with the decks' local damping; thermo prints the
    kinetic energy (translation + rotation) every 50 steps."""
    lines = [f"include {COMMON}/setup.lmp"]
    if dump_masses:
        lines += ['print "rho_model ${rho_model}"',
                  f"write_dump all custom {out}/m.txt id radius mass modify format float %.17g"]
    if dim == 2:
        lines += ["displace_atoms all random 1e-7 1e-7 0 4711 units box",
                  "fix nve all nve/sphere disc", "fix e2d all enforce2d"]
    else:
        lines += ["displace_atoms all random 1e-7 1e-7 1e-7 4711 units box",
                  "fix nve all nve/sphere"]
    if damping is not None:
        lines.append(f"fix damp all damping/cundall {damping} {damping}")
    lines += ["compute kt all ke", "compute er all erotate/sphere", "variable ek equal c_kt+c_er",
              "thermo_style custom step v_ek", "thermo_modify format float %.10g norm no",
              "thermo 50", "run 3000"]
    return "\n".join(lines) + "\n"


def dt_of(log):
    return float(re.search(r"dt_stable \S+ s, dt (\S+) s", log).group(1))


class MassFloor(ct.LammpsTestCase):
    @classmethod
    def setUpClass(cls):
        b = Specimens.make()
        cls.cube = generate(os.path.join(b, "cube_mf"), "rect", "--width", "0.02", "--height",
                            "0.02", "--material", "M02", "--rmin", "1e-3", "--rmax", "2e-3")
        cls.prism = generate(os.path.join(b, "prism_mf"), "prism", "--scale", "0.5",
                             "--material", "M02", "--rmin", "1e-3", "--rmax", "2e-3")

    def setup_only(self, name, mfloor):
        """The decks' set-up (setup.lmp: material, system, styles) on the cube, then a dump of
        radius and mass; returns (log, radius, mass, rho t)."""
        out = os.path.join(self.work, name)
        deck = """include {c}/setup.lmp
print "rho_model ${{rho_model}}"
write_dump all custom {o}/m.txt id radius mass modify format float %.17g
""".format(c=COMMON, o=out)
        os.makedirs(out, exist_ok=True)
        log = ct.run(deck, out, variables={"root": ct.ROOT, "data": self.cube, "material": "M02",
                                           "bond": "parallel", "mfloor": mfloor})
        rows = np.loadtxt(os.path.join(out, "m.txt"), skiprows=9)
        rho_t = float(re.search(r"^rho_model (\S+)", log, re.M).group(1))
        return log, rows[:, 1], rows[:, 2], rho_t

    def test_masses_and_time_step(self):
        log0, r0, m0, rho_t = self.setup_only("off", 0)
        rf = 1.5e-3
        log1, r1, m1, _ = self.setup_only("on", rf)
        np.testing.assert_array_equal(r0, r1)                 # geometry unchanged
        np.testing.assert_allclose(m0, math.pi * r0 ** 2 * rho_t, rtol=1e-12)
        light = r0 < rf
        self.assertTrue(light.any() and (~light).any(), "the floor must split the specimen")
        np.testing.assert_allclose(m1[light], math.pi * rf ** 2 * rho_t, rtol=1e-12)
        np.testing.assert_array_equal(m1[~light], m0[~light])
        rmin = r0.min()
        self.assertGreater(rmin, 1e-3 * (1 - 1e-9))            # the generator's rmin bounds it
        self.assertAlmostEqual(dt_of(log1) / dt_of(log0), rf / 1e-3, places=12)
        # a floor at or below rmin changes nothing
        log2, _, m2, _ = self.setup_only("below", 0.5e-3)
        np.testing.assert_array_equal(m2, m0)
        self.assertEqual(dt_of(log2), dt_of(log0))

    def test_negative_refused(self):
        out = os.path.join(self.work, "bad")
        txt = ct.run("include %s\n" % os.path.join(ct.ROOT, "examples", "calibration",
                                                   "in.prism_bending"),
                     out, expect_error=True,
                     variables={"root": ct.ROOT, "data": self.prism, "mfloor": "-1e-3",
                                "outdir": out})
        self.assertIn("mfloor -1e-3", txt)

    def test_real_weight_with_gravity(self):
        # settled to rest (KE/E ~1e-15 after 16 000 steps): the supports carry the weight and
        # whatever the platen, resting on the beam, pushes down with
        settled = {}
        for mf in (0, 2e-3):
            out = os.path.join(self.work, "grav_%g" % mf)
            log = run_deck("calibration/in.prism_bending", self.work, data=self.prism,
                           outdir=out, gravity=1, mfloor=mf, nsettle=16000, maxsteps=10,
                           ncheck=1000, dumps=0)
            m = re.search(r"settled: R_l \+ R_r = (\S+) N .*platen force (\S+) N, "
                          r"weight W = (\S+) N, KE/E = (\S+)", log)
            self.assertIsNotNone(m, log[-2000:])
            settled[mf] = [float(x) for x in m.groups()]
        (r0, p0, w0, ke0), (r1, p1, w1, ke1) = settled[0], settled[2e-3]
        self.assertLess(max(ke0, ke1), 1e-6)                  # at rest
        self.assertGreater(w0, 0)
        self.assertEqual(w1, w0)                              # W from the real masses
        self.assertLess(abs(r0 - p0 - w0), 0.011 + 0.01 * w0)  # 2-decimal print + 1 %
        # the real weight, not the floor's (which is 1.7x here: radii 1-2 mm, floor 2 mm)
        self.assertLess(abs(r1 - p1 - w1), 0.011 + 0.01 * w1)

    def test_elastic_force_independent_of_masses(self):
        curves = {}
        for mf, steps in ((0, 12000), (2e-3, 6000)):          # dt doubles: the same travel
            out = os.path.join(self.work, "el_%g" % mf)
            run_deck("calibration/in.prism_bending", self.work, data=self.prism, outdir=out,
                     mfloor=mf, maxsteps=steps, ncheck=500, dumps=0)
            curves[mf] = ct.read_table(os.path.join(out, "curve.txt"))
        c0, c1 = curves[0], curves[2e-3]
        d0, f0 = np.asarray(c0["disp"]), np.asarray(c0["force"])
        d1, f1 = np.asarray(c1["disp"]), np.asarray(c1["force"])
        self.assertAlmostEqual(d1[-1] / d0[-1], 1.0, delta=0.01)
        fmax = f0.max()
        self.assertGreater(fmax, 0)
        # past the start ramp: the same force at the same travel within 2 % of the force
        sel = d0 > 0.5 * d0[-1]
        f1i = np.interp(d0[sel], d1, f1)
        self.assertLess(np.max(np.abs(f1i - f0[sel])) / fmax, 0.02)


class FloorTimeStepLimit(ct.LammpsTestCase):
    """With every particle raised to the floor the masses are equal, and the local (Cundall)
    damping of the decks lowers the stable time-step factor below the polydisperse packing's:
    on the three-phase concrete16 (aggregate contact modulus 2x the mortar's), radii 0.5-0.75
    mm, a 40 mm square, floor 0.75 mm (all 1104 disks raised), damping/cundall 0.7, free
    vibration from a random displacement of 1e-7 m, 3000 steps, kinetic energy every 50:
    - f = 1.2 (cap dtf_floor_max raised to it): the largest kinetic energy of the last 1000
      steps is below 1e-9 of that of the first 1000 (measured ~1e-16: it decays to round-off);
    - f = 1.3: above 1e-9 (measured ~6e-7: a mode the damping does not take out; at this
      factor a floored concrete16 cylinder came out 7 % stiffer);
    - f = 1.5 with the cap raised: its largest kinetic energy is more than 1e3 x that of
      f = 1.0 (bonds break within 100 steps), and f = 1.2 stays below 2x that of f = 1.0;
    - above the default cap (1.0) without raising it, f = 1.2 and 1.5: the deck stops with
      an error naming the factor.  The probe is necessary, not sufficient: at f = 1.2, where
      it decays, the floored concrete16 cylinder (16 896 disks) came out 10 % stronger than
      with the floor alone, with a platen force imbalance of 1-2 % instead of 0.1-0.2 %
      (validation/reproduction.md); hence the default cap 1.0."""

    @classmethod
    def setUpClass(cls):
        cls.spec = generate(os.path.join(Specimens.make(), "c16_cube_dt"), "rect", "--width",
                            "0.04", "--height", "0.04", "--material", "concrete16", "--rmin",
                            "0.5e-3", "--rmax", "0.75e-3", "--radius-dist", "volume",
                            "--seed", "1")

    def vibrate(self, name, dtf, **extra):
        out = os.path.join(self.work, name)
        os.makedirs(out, exist_ok=True)
        deck = vibration_deck(out, dim=2, damping=0.7)
        v = {"root": ct.ROOT, "data": self.spec, "material": "concrete16", "mfloor": 0.75e-3,
             "dtf": dtf}
        v.update(extra)
        return ct.run(deck, out, variables=v)

    def energy(self, log):
        ek = ct.thermo_rows(log, 2)
        ek = ek[(ek[:, 0] % 50 == 0) & (ek[:, 0] <= 3000)]
        self.assertEqual(len(ek), 61)
        self.assertTrue(np.all(np.isfinite(ek[:, 1])))
        return ek[:, 0], ek[:, 1]

    def test_cap_stable_and_above_it_unstable(self):
        log = self.vibrate("f1.2", 1.2, dtf_floor_max=1.2)
        m = re.search(r"mass floor \S+ m: (\d+) of (\d+) particles raised", log)
        self.assertIsNotNone(m)
        self.assertEqual(m.group(1), m.group(2))              # every mass equal
        s12, e12 = self.energy(log)
        s13, e13 = self.energy(self.vibrate("f1.3", 1.3, dtf_floor_max=1.3))
        _, e10 = self.energy(self.vibrate("f1.0", 1.0))
        _, e15 = self.energy(self.vibrate("f1.5", 1.5, dtf_floor_max=2))

        def decay(s, e):
            return e[s > 2000].max() / e[(s > 0) & (s <= 1000)].max()
        print("last/first 1000 steps: f 1.2 %.3g, f 1.3 %.3g; max kinetic energy / that of "
              "f 1.0: f 1.2 %.3g, f 1.5 %.3g" % (decay(s12, e12), decay(s13, e13),
                                                 e12.max() / e10.max(), e15.max() / e10.max()))
        self.assertGreater(e10.max(), 0)
        self.assertLess(decay(s12, e12), 1e-9)                # damped out to round-off
        self.assertGreater(decay(s13, e13), 1e-9)             # above the cap: it is not
        self.assertLess(e12.max(), 2 * e10.max())             # no energy made
        self.assertGreater(e15.max(), 1e3 * e10.max())        # the control diverges

    def test_above_cap_refused(self):
        out = os.path.join(self.work, "refused")
        txt = ct.run("include %s/setup.lmp\n" % COMMON, out, expect_error=True,
                     variables={"root": ct.ROOT, "data": self.spec, "material": "concrete16",
                                "mfloor": 0.75e-3, "dtf": 1.5})
        self.assertIn("dtf 1.5 with mfloor 0.00075", txt)
        txt = ct.run("include %s/setup.lmp\n" % COMMON, os.path.join(self.work, "refused12"),
                     expect_error=True,
                     variables={"root": ct.ROOT, "data": self.spec, "material": "concrete16",
                                "mfloor": 0.75e-3, "dtf": 1.2})
        self.assertIn("dtf 1.2 with mfloor 0.00075", txt)
        self.assertIn("dtf_floor_max 1.0", txt)
        txt = ct.run("include %s/setup.lmp\n" % COMMON, os.path.join(self.work, "dtf0"),
                     expect_error=True, variables={"root": ct.ROOT, "data": self.spec,
                                                   "material": "concrete16", "dtf": 0})
        self.assertIn("dtf 0: need > 0", txt)


class MassFloor3D(ct.LammpsTestCase):
    @classmethod
    def setUpClass(cls):
        cls.spec = test_3d.generate(os.path.join(Specimens.make(), "cube3d_mf"), "--width",
                                    "0.03", "--height", "0.03", "--b", "0.03", "--rmin", "2e-3",
                                    "--rmax", "3e-3", "--seed", "3")

    def vibrate(self, name, mfloor, dtf=1.0, cap=1.2):
        """Setup with dim 3, masses dumped, a random displacement of 1e-7 m, no damping."""
        out = os.path.join(self.work, name)
        os.makedirs(out, exist_ok=True)
        deck = vibration_deck(out, dim=3, dump_masses=True)
        log = ct.run(deck, out, variables={"root": ct.ROOT, "data": self.spec, "dim": 3,
                                           "material": "M02", "mfloor": mfloor, "dtf": dtf,
                                           "dtf_floor_max": cap})
        rows = np.loadtxt(os.path.join(out, "m.txt"), skiprows=9)
        rho = float(re.search(r"^rho_model (\S+)", log, re.M).group(1))
        ek = ct.thermo_rows(log, 2)
        ek = ek[(ek[:, 0] % 50 == 0) & (ek[:, 0] <= 3000)]
        return log, rows[:, 1], rows[:, 2], rho, ek

    def growth(self, ek):
        steps, e = ek[:, 0], ek[:, 1]
        return e[steps > 2000].max() / e[(steps > 0) & (steps <= 1000)].max()

    def test_masses_time_step_and_stability(self):
        log0, r0, m0, rho, ek0 = self.vibrate("off", 0)
        rf = 2.5e-3
        log1, r1, m1, _, ek1 = self.vibrate("on", rf)
        light = r0 < rf
        self.assertTrue(light.any() and (~light).any())
        np.testing.assert_allclose(m0, 4 / 3 * math.pi * r0 ** 3 * rho, rtol=1e-12)
        np.testing.assert_allclose(m1[light], 4 / 3 * math.pi * rf ** 3 * rho, rtol=1e-12)
        np.testing.assert_array_equal(m1[~light], m0[~light])
        self.assertAlmostEqual(dt_of(log1) / dt_of(log0), rf / 2e-3, places=12)
        for ek in (ek0, ek1):
            print("kinetic energy growth %.3f" % self.growth(ek))
            self.assertTrue(np.all(np.isfinite(ek[:, 1])))
            self.assertGreater(ek[:, 1].max(), 0)
            self.assertLess(self.growth(ek), 2.0)
        # control: three times the step (f = 3) with the floor is unstable by this measure
        # (it grows until atoms leave the box, which LAMMPS stops with "Lost atoms")
        try:
            _, _, _, _, ek3 = self.vibrate("f3", rf, dtf=3.0, cap=4.0)
            g3 = self.growth(ek3) if np.all(np.isfinite(ek3[:, 1])) else np.inf
        except ct.LammpsError as e:
            self.assertIn("Lost atoms", str(e))
            g3 = np.inf
        self.assertGreater(g3, 10.0)


if __name__ == "__main__":
    import unittest
    unittest.main()
