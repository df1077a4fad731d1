"""bond_style bpm/softening in LAMMPS, two-particle tests with the study's
verification set (diameter 0.1 m, kn 2e9, ks 1e9 N/m, Sn 1 kN, Ss 0.5 kN,
uf 1 um both, mu 0.5; doc/theory/README.md 1.5), 3D so the values are per contact.
The law is unit-tested on the kernel (tests/unit/test_softening_law.cpp);
these check the adapter: geometry and signs, history across steps,
breaking, events, per-atom damage, contact after breaking, errors."""
import math
import os
import unittest

import numpy as np

import cdemtest as ct

KN, KS, SN, SS, UFN, UFS, MU = 2.0e9, 1.0e9, 1000.0, 500.0, 1e-6, 1e-6, 0.5
DIAM = 0.1


def deck(body, coeff=None, extra_style="", dim=3):
    coeff = coeff or f"stiffness {KN} {KS} {SN} {SS} {UFN} {UFS} {MU}"
    return f"""
units si
dimension {dim}
boundary f f {'p' if dim == 2 else 'f'}
newton on off
atom_style bpm/sphere
atom_modify map array
comm_modify vel yes
region box block -1 1 -1 1 {'-0.01 0.01' if dim == 2 else '-1 1'}
create_box 1 box bond/types 1 extra/bond/per/atom 2 extra/special/per/atom 2
create_atoms 1 single 0 0 0
create_atoms 1 single {DIAM} 0 0
set group all diameter {DIAM}
set group all density 2100
pair_style granular
pair_coeff * * hooke/deform 1e9 1.0 0 tangential linear_history/ratio 2.0 {MU} damping velocity
special_bonds lj/coul 0 1 1
create_bonds single/bond 1 1 2
special_bonds lj 0 1 1 coul 1 1 1
bond_style bpm/softening thickness 1.0 overlay/pair no events ev 1 damage/atom dmg {extra_style}
bond_coeff 1 {coeff}
group a id 1
group b id 2
compute bl all bond/local b1 b2 b3 b4 b5 b6
compute fail all bpm/failures
compute fx all property/atom fx
compute fy all property/atom fy
variable fx1 equal C_fx[1]
variable fy1 equal C_fy[1]
variable un equal x[2]-x[1]-{DIAM}
variable us equal y[2]-y[1]
timestep 1e-7
{body}
"""


def load(vx, vy, steps, every=1, extra=""):
    return f"""
fix m b move linear {vx} {vy} 0
{extra}
fix p all print {every} "$(step) ${{un}} ${{us}} ${{fx1}} ${{fy1}} $(c_fail[3]) $(c_fail[4])" file out.txt screen no title "# step un us fn fs nsoft nbroken"
dump e all local 1 events.txt f_ev[1] f_ev[2] f_ev[3] f_ev[4] f_ev[5] f_ev[6] f_ev[7] f_ev[8] f_ev[9]
dump_modify e format float %.15g colname 1 time colname 2 id1 colname 3 id2 colname 4 x colname 5 y colname 6 z colname 7 mode colname 8 energy colname 9 mix
dump d all custom {steps} atoms.txt id d_dmg
run {steps}
"""


def analytic(u, ue, uf, S):
    return np.where(u <= ue, S * u / ue, S * np.exp(-(u - ue) / (uf - ue)))


class PureModes(ct.LammpsTestCase):
    def run_mode(self, vx, vy, steps):
        ct.run(deck(load(vx, vy, steps)), self.work)
        d = ct.read_table(os.path.join(self.work, "out.txt"))
        ev = ct.read_dump_local(os.path.join(self.work, "events.txt"))
        return d, ev

    def test_mode_I(self):
        # 1e-3 m/s, dt 1e-7: 1e-10 m per step, break near 8 um
        d, ev = self.run_mode(1e-3, 0.0, 100000)
        ue = SN / KN
        intact = d["nbroken"] == 0
        # force on particle 1 is +fn n (tension pulls it towards 2): curve within 1e-9 of S
        err = np.abs(d["fn"][intact] - analytic(d["un"][intact], ue, UFN, SN)).max()
        self.assertLess(err, 1e-9 * SN)
        self.assertAlmostEqual(d["fn"].max() / SN, 1.0, places=6)
        self.assertEqual(list(ev["mode"]), [3, 4])
        self.assertAlmostEqual(ev["mix"][0], 0.0, places=6)
        # contact never acts afterwards (the particles separate): force 0
        self.assertTrue(np.all(d["fn"][~intact] == 0.0))
        # dissipated energy at break = area under the curve, S ue/2 + S (uf-ue), within 1 %
        # (tail beyond the break ~ S (uf - ue) exp(-x_b), dtol 1e-6)
        self.assertAlmostEqual(ev["energy"][1] / (SN * ue / 2 + SN * (UFN - ue)), 1.0, delta=1e-2)
        a = ct.read_dump_local(os.path.join(self.work, "atoms.txt"))
        self.assertTrue(np.all(a["d_dmg"][:2] == 0.0))      # first snapshot
        self.assertTrue(np.all(a["d_dmg"][-2:] == 1.0))     # last: both ends broke

    def test_mode_II(self):
        d, ev = self.run_mode(0.0, 1e-3, 100000)
        ue = SS / KS
        intact = d["nbroken"] == 0
        # small rotation of the pair (us/r ~ 1e-4): magnitude of the force vs |us|
        f = np.hypot(d["fn"], d["fs"])[intact]
        u = np.hypot(d["un"], d["us"])[intact]
        err = np.abs(f - analytic(u, ue, UFS, SS)).max()
        self.assertLess(err, 1e-3 * SS)
        self.assertAlmostEqual(f.max() / SS, 1.0, delta=1e-3)
        self.assertEqual(list(ev["mode"]), [3, 4])
        self.assertAlmostEqual(ev["mix"][0], 90.0, delta=0.1)

    def test_compression_shear_ends_sliding_at_mu_N(self):
        # press with a constant 200 N on particle 2 (fix addforce, no integration in x:
        # particle 2 integrated with nve, its shear imposed by a y velocity)
        body = f"""
velocity all set 0 0 0 units box
fix hold a setforce 0 0 0
fix push b addforce -200 0 0
fix ydrive b setforce NULL 0 0
fix nve b nve
fix damp b viscous 5e4
run 20000
unfix damp
velocity b set NULL 1e-3 0 units box
fix p all print 10 "$(step) $(c_fail[4])" file out.txt screen no title "# step nbroken"
dump d all local 10 bonds.txt c_bl[*]
dump_modify d format float %.15g
run 200000
"""
        ct.run(deck(body), self.work)
        d = ct.read_table(os.path.join(self.work, "out.txt"))
        b = ct.read_dump_local(os.path.join(self.work, "bonds.txt"))
        D, fn, fs = b["c_bl[1]"], b["c_bl[2]"], b["c_bl[3]"]
        self.assertTrue(np.all(d["nbroken"] == 0), "broke under compression")
        # the bond carries the applied compression (fn < 0)
        self.assertAlmostEqual(fn[-1] / -200.0, 1.0, delta=1e-3)
        # shear force: peak S_s + mu N = 600 N (sampled every 1e-9 m: 1 N), end mu N
        self.assertAlmostEqual(fs.max() / (SS + MU * 200.0), 1.0, delta=3e-3)
        self.assertAlmostEqual(fs[-1] / (MU * 200.0), 1.0, delta=1e-2)
        self.assertLess(D[-1], 1.0)       # damage below 1
        self.assertGreater(D[-1], 0.99)


class Errors(ct.LammpsTestCase):
    def test_bad_coefficients(self):
        cases = {
            "ufn": f"stiffness {KN} {KS} {SN} {SS} 4e-7 {UFS} {MU}",       # uf <= ue = 5e-7
            "ufs": f"stiffness {KN} {KS} {SN} {SS} {UFN} 5e-7 {MU}",
            "kn": f"stiffness -1 {KS} {SN} {SS} {UFN} {UFS} {MU}",
            "Sn": f"stiffness {KN} {KS} -5 {SS} {UFN} {UFS} {MU}",
            "mu": f"stiffness {KN} {KS} {SN} {SS} {UFN} {UFS} -0.2",
            "sigma_n": f"modulus 30e9 1.5 -1 2e6 {UFN} {UFS} {MU}",
        }
        for needle, coeff in cases.items():
            msg = ct.run(deck("run 0", coeff=coeff), self.work, expect_error=True)
            self.assertIn(needle, msg, coeff)

    def test_modulus_form_checks_elastic_limit_per_bond(self):
        # u_e = sigma L / E = 1e6 * 0.1 / 1e9 = 1e-4 m > uf = 1e-6
        msg = ct.run(deck("run 0", coeff=f"modulus 1e9 2 1e6 1e6 1e-6 1e-6 0.5"), self.work,
                     expect_error=True)
        self.assertIn("must exceed", msg)

    def test_2d_needs_thickness(self):
        d = deck("run 0", dim=2).replace("thickness 1.0 ", "")
        self.assertIn("thickness", ct.run(d, self.work, expect_error=True))

    def test_overlay_yes_rejected(self):
        d = deck("run 0").replace("overlay/pair no", "overlay/pair yes").replace(
            "special_bonds lj 0 1 1 coul 1 1 1", "special_bonds lj/coul 1 1 1")
        self.assertIn("overlay/pair no", ct.run(d, self.work, expect_error=True))

    def test_bad_dtol(self):
        msg = ct.run(deck("run 0", extra_style="dtol 2"), self.work, expect_error=True)
        self.assertIn("dtol", msg)


if __name__ == "__main__":
    unittest.main()
