"""bond_style bpm/parallel in LAMMPS: two-particle analytic checks of the
adapter (geometry, signs, 2D thickness, 3D twist), failure handling,
events, errors and objectivity.  The strength envelope itself is unit-tested
on the kernel (tests/unit/test_parallel_law.cpp).

Two disks of radius R = 0.5 mm touching (r0 = 1 mm), thickness t:
  A = 2 R t, I = 2/3 t R^3, kn = Eb / (2R), ks = kn / kappa_b.
Shear and axial loading move particle 2 with fix move; bending and twist
give it a spin and no integrator, so the rotation increments w dt
accumulate exactly at fixed positions.
"""
import math
import os
import unittest

import numpy as np

import cdemtest as ct

R = 0.5e-3
EB, KAPPA, BETA, SIGT, C, PHI, A_CAP, PHIR = 22.1e9, 1.77, 0.1, 5e6, 38.1e6, 0.0, 1.0, 26.6


def deck(dim=2, t=1.0, coeff=None, extra_style="", body="", pair=True, x2=2 * R, y2=0.0, z2=0.0):
    coeff = coeff or f"{EB} {KAPPA} 1.0 {BETA} {SIGT} {C} {PHI} {A_CAP} {PHIR}"
    zb = "p" if dim == 2 else "f"
    zlo, zhi = (-1e-3, 1e-3) if dim == 2 else (-5e-3, 5e-3)
    dens = "density/disc 2100" if dim == 2 else "density 2100"
    pair_cmd = (f"pair_style granular\npair_coeff * * hooke/deform {EB} {t} 0 tangential "
                f"linear_history/ratio {KAPPA} 0.5 damping velocity") if pair else "pair_style zero 2e-3\npair_coeff * *"
    return f"""
units si
dimension {dim}
boundary f f {zb}
atom_style bpm/sphere
atom_modify map array
comm_modify vel yes
region box block -5e-3 5e-3 -5e-3 5e-3 {zlo} {zhi}
create_box 1 box bond/types 1 extra/bond/per/atom 2 extra/special/per/atom 2
create_atoms 1 single 0 0 0
create_atoms 1 single {x2} {y2} {z2}
set group all diameter {2 * R}
set group all {dens}
{pair_cmd}
special_bonds lj/coul 1 1 1
bond_style bpm/parallel thickness {t} overlay/pair yes events ev 1 {extra_style}
bond_coeff 1 {coeff}
create_bonds single/bond 1 1 2
group a id 1
group b id 2
compute bl all bond/local dist b1 b2 b3 b4 b5 b6
compute nb all nbond/atom
compute sumnb all reduce sum c_nb
compute fail all bpm/failures
timestep 1e-9
{body}
"""


def section2d(t=1.0):
    A, I, kn = 2 * R * t, 2.0 / 3.0 * t * R**3, EB / (2 * R)
    return A, I, kn, kn / KAPPA


class Axial(ct.LammpsTestCase):
    def test_stiffness_and_tension_failure(self):
        t = 0.1
        A, I, kn, ks = section2d(t)
        v = 1.0
        body = f"""
fix m b move linear {v} 0 0
variable fx1 equal fx[1]
variable un equal x[2]-x[1]-{2 * R}
variable nb equal c_sumnb/2
fix p all print 1 "$(step) ${{un}} ${{fx1}} ${{nb}} $(c_fail[1]) $(c_fail[5])" file out.txt screen no title "# step un f nb ntens energy"
dump e all local 1 events.txt f_ev[1] f_ev[2] f_ev[3] f_ev[4] f_ev[5] f_ev[6] f_ev[7] f_ev[8] f_ev[9]
dump_modify e format float %.15g colname 1 time colname 2 id1 colname 3 id2 colname 4 x colname 5 y colname 6 z colname 7 mode colname 8 energy colname 9 mix
run 400
"""
        ct.run(deck(t=t, body=body), self.work)
        d = ct.read_table(os.path.join(self.work, "out.txt"))
        intact = d["nb"] > 0.5
        k = d["f"][intact][5:] / d["un"][intact][5:]
        # axial stiffness kn A (the pull separates the pair: no contact force)
        np.testing.assert_allclose(k, kn * A, rtol=1e-9)
        # fails on the first step with fn / A >= sigma_t
        last = np.where(intact)[0][-1]
        self.assertLess(d["f"][last] / A, SIGT)
        self.assertGreaterEqual(kn * A * d["un"][last + 1] / A, SIGT)
        self.assertTrue(np.all(d["f"][last + 1:] == 0.0), "force left after tension failure")
        ev = ct.read_dump_local(os.path.join(self.work, "events.txt"))
        self.assertEqual(len(ev["mode"]), 1)
        self.assertEqual(ev["mode"][0], 1)
        fn = kn * A * d["un"][last + 1]
        self.assertAlmostEqual(ev["energy"][0] / (fn**2 / (2 * kn * A)), 1.0, places=9)
        self.assertAlmostEqual(ev["x"][0], 0.5 * (2 * R + v * (last + 1) * 1e-9), delta=1e-12)
        self.assertEqual(d["ntens"][-1], 1)


class Kinematic(ct.LammpsTestCase):
    def bond_state(self, body, dim=2, t=1.0, **kw):
        ct.run(deck(dim=dim, t=t, body=body, **kw), self.work)
        return ct.read_dump_local(os.path.join(self.work, "bonds.txt"))

    def test_shear_stiffness(self):
        A, I, kn, ks = section2d()
        v, n = 1e-3, 200
        body = f"""
fix m b move linear 0 {v} 0
dump b all local {n} bonds.txt c_bl[*]
dump_modify b format float %.15g
run {n}
"""
        s = self.bond_state(body)
        # |fs| = ks A v n dt, moment-free since rotations are zero
        self.assertAlmostEqual(s["c_bl[3]"][-1] / (ks * A * v * n * 1e-9), 1.0, places=9)
        self.assertEqual(s["c_bl[4]"][-1], 0.0)

    def test_bending_stiffness_and_beta(self):
        A, I, kn, ks = section2d()
        for beta in (1.0, 0.1):
            w = 50.0
            coeff = f"{EB} {KAPPA} 1.0 {beta} {SIGT} {C} {PHI} {A_CAP} {PHIR}"
            mfail = SIGT * I / (beta * R)
            nfail = mfail / (kn * I * w * 1e-9)
            n = int(nfail * 1.2)
            body = f"""
set atom 2 omega 0 0 {w}
dump b all local 1 bonds.txt c_bl[*]
dump_modify b format float %.15g
run {n}
"""
            ct.run(deck(coeff=coeff, body=body), self.work)
            s = ct.read_dump_local(os.path.join(self.work, "bonds.txt"))
            m = s["c_bl[4]"]
            # bending stiffness kn I per unit relative rotation
            self.assertAlmostEqual(m[10] / (kn * I * w * 10e-9), 1.0, places=9)
            # fails when beta |M| R / I reaches sigma_t (within one step of rotation)
            self.assertLess(m[-1], mfail)
            self.assertGreater(m[-1] + kn * I * w * 1e-9, mfail)
            self.assertAlmostEqual(len(m) / nfail, 1.0, delta=2.0 / nfail + 1e-9)

    def test_twist_stiffness_3d(self):
        A, I, J = math.pi * R**2, math.pi * R**4 / 4, math.pi * R**4 / 2
        kn = EB / (2 * R)
        ks = kn / KAPPA
        w, n = 20.0, 100
        body = f"""
set atom 2 omega {w} 0 0
compute tq all property/atom tqx
variable tx equal C_tq[1]
fix p all print {n} "${{tx}}" file out.txt screen no title "# tx"
run {n}
"""
        ct.run(deck(dim=3, body=body), self.work)
        d = ct.read_table(os.path.join(self.work, "out.txt"))
        # twisting moment on particle 1 = +ks J theta (reaction of -ks J theta on 2)
        self.assertAlmostEqual(d["tx"][-1] / (ks * J * w * n * 1e-9), 1.0, places=9)


class Objectivity(ct.LammpsTestCase):
    def test_rigid_rotation_of_pair_and_cluster(self):
        # a triangle of bonded disks spun rigidly through two full turns
        body = """
create_atoms 1 single 5e-4 8.660254037844386e-4 0
set atom 3 diameter 1e-3
set atom 3 density/disc 2100
create_bonds single/bond 1 1 3
create_bonds single/bond 1 2 3
fix m all move rotate 5e-4 2.886751345948129e-4 0 0 0 1 1e-5
variable f equal sqrt(fx[1]^2+fy[1]^2+fx[2]^2+fy[2]^2+fx[3]^2+fy[3]^2)
compute tq all property/atom tqz
variable tq equal abs(C_tq[1])+abs(C_tq[2])+abs(C_tq[3])
compute pe all pe bond
fix p all print 100 "${f} ${tq} $(c_pe:%.6g)" file out.txt screen no title "# f tq pe"
run 20000
"""
        ct.run(deck(body=body, pair=False), self.work)
        d = ct.read_table(os.path.join(self.work, "out.txt"))
        A, I, kn, ks = section2d()
        # two full turns (2e4 steps * 1e-9 s / 1e-5 s period): force below 1e-7 of
        # the bond's force at 1 nm of shear (a shear of 1e-16 m, 1e-13 of the 1e-3 m
        # coordinates: round-off of the positions fix move sets), no moment, no energy.
        # Measured: max |f| = 1.02e-8 kn A 1e-9 m (2.2e-7 N), tq 1.05e-13 kn I,
        # |pe| 8.5e-25 J; bounds = measured x 10 (force, torque) and 1e-20 J.
        # (The old comment claimed 1e-12 of the 1 nm force, but asserted 1e6 x that;
        # the code gives 1e-8: the bound is the measured value x 10.)
        self.assertLess(d["f"].max(), 1e-7 * kn * A * 1e-9)
        self.assertLess(d["tq"].max(), 1e-12 * kn * I)
        self.assertLess(np.abs(d["pe"]).max(), 1e-20)


    def test_prestressed_pair_rotates_its_force(self):
        # shear the pair kinematically, then turn it rigidly by a quarter turn:
        # the stored shear force must turn with it, magnitude unchanged
        v, n = 1e-3, 100
        period = 4e-6
        quarter = int(round(period / 4 / 1e-9))
        body = f"""
fix m b move linear 0 {v} 0
run {n}
unfix m
set atom 2 vx 0 vy 0
reset_timestep 0
fix m all move rotate 5e-4 0 0 0 0 1 {period}
compute fx all property/atom fx
compute fy all property/atom fy
variable fx2 equal C_fx[2]
variable fy2 equal C_fy[2]
dump b all local {quarter} bonds.txt c_bl[*]
dump_modify b format float %.15g
fix p all print {quarter} "${{fx2}} ${{fy2}}" file out.txt screen no title "# fx fy"
run {quarter}
"""
        ct.run(deck(body=body, pair=False), self.work)
        d = ct.read_table(os.path.join(self.work, "out.txt"))
        s = ct.read_dump_local(os.path.join(self.work, "bonds.txt"))
        A, I, kn, ks = section2d()
        fs0 = ks * A * v * n * 1e-9
        # |fs| after the quarter turn equals the sheared value (measured 1e-9 relative,
        # asserted below to 1e-8; this first bound 1e-6 is the original, kept)
        self.assertAlmostEqual(s["c_bl[3]"][-1] / fs0, 1.0, delta=1e-6)
        # before: force on 2 along -y; after +90 degrees: along +x
        self.assertAlmostEqual(d["fy"][0] / -fs0, 1.0, places=6)
        self.assertAlmostEqual(d["fx"][-1] / fs0, 1.0, places=6)
        self.assertLess(abs(d["fy"][-1]), 1e-6 * fs0)
        # tightened to the measured values x 10 (measured: |fs| and fx after the turn
        # 9.9e-10 from fs0, fy before 9e-15, fy left after the turn 1.17e-8 fs0: the
        # rounding of the 1e-12 m shear steps on 1e-3 m coordinates, ~1e-9 relative)
        self.assertAlmostEqual(s["c_bl[3]"][-1] / fs0, 1.0, delta=1e-8)
        self.assertAlmostEqual(d["fy"][0] / -fs0, 1.0, delta=1e-13)
        self.assertAlmostEqual(d["fx"][-1] / fs0, 1.0, delta=1e-8)
        self.assertLess(abs(d["fy"][-1]), 1.2e-7 * fs0)


class Errors(ct.LammpsTestCase):
    def test_bad_coefficients(self):
        cases = {
            "Eb = -1": f"-1 {KAPPA} 1 0.1 {SIGT} {C} 0 1 26.6",
            "kappa_b = 0": f"{EB} 0 1 0.1 {SIGT} {C} 0 1 26.6",
            "lambda = 0": f"{EB} {KAPPA} 0 0.1 {SIGT} {C} 0 1 26.6",
            "beta = 1.5": f"{EB} {KAPPA} 1 1.5 {SIGT} {C} 0 1 26.6",
            "beta = -0.1": f"{EB} {KAPPA} 1 -0.1 {SIGT} {C} 0 1 26.6",
            "a = 0.5": f"{EB} {KAPPA} 1 0.1 {SIGT} {C} 0 0.5 26.6",
            "phi = 90": f"{EB} {KAPPA} 1 0.1 {SIGT} {C} 90 1 26.6",
            "phi_r = -5": f"{EB} {KAPPA} 1 0.1 {SIGT} {C} 0 1 -5",
            "sigma_t = 0": f"{EB} {KAPPA} 1 0.1 0 {C} 0 1 26.6",
            "C = -1": f"{EB} {KAPPA} 1 0.1 {SIGT} -1 0 1 26.6",
        }
        for needle, coeff in cases.items():
            msg = ct.run(deck(coeff=coeff, body="run 0"), self.work, expect_error=True)
            self.assertIn(needle, msg, coeff)

    def test_missing_thickness_2d(self):
        d = deck(body="run 0").replace("thickness 1.0 ", "")
        self.assertIn("thickness", ct.run(d, self.work, expect_error=True))

    def test_atom_style_without_rotation(self):
        d = deck(body="run 0").replace("atom_style bpm/sphere", "atom_style bond")
        d = d.replace("set group all diameter 0.001\n", "").replace("set group all density/disc 2100\n", "")
        msg = ct.run(d, self.work, expect_error=True)
        self.assertTrue("radius" in msg or "bpm/sphere" in msg or "granular" in msg, msg)

    def test_newton_bond_off_without_overlay(self):
        # overlay/pair no with breaking needs newton_bond off (LAMMPS' BPM rule)
        d = deck(body="run 0").replace("overlay/pair yes", "overlay/pair no")
        d = d.replace("special_bonds lj/coul 1 1 1", "special_bonds lj 0 1 1 coul 1 1 1")
        msg = ct.run(d, self.work, expect_error=True)
        self.assertIn("Newton bond off", msg)


if __name__ == "__main__":
    unittest.main()
