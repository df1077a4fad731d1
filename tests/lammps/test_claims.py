"""Claims of the doc pages that no other test checked (issue 15, item 3), each at
LAMMPS level on a few particles, with its reference and tolerance stated:

- bpm/softening: the `modulus` form gives the forces of the equivalent `stiffness` form
  (doc/bond_bpm_softening.md);
- bond_style hybrid bpm/parallel + bpm/softening: compute bpm/failures counts each
  style's failures (doc/compute_bpm_failures.md);
- hooke/deform and hooke/series against a wall: r = L = R, k_n = 2 E* t in 2D
  (doc/gran_sub_mod_normal_hooke_deform.md, doc/gran_sub_mod_normal_hooke_series.md);
- hooke/deform mixing: harmonic mean of E*, mean t, geometric mean of gamma (same page);
- bpm/parallel damage/atom: d_NAME = 1 once a bond of the atom failed, else 0
  (doc/bond_bpm_parallel.md);
- bpm/parallel `moments no`: no bending moment (same page);
- bpm/parallel residual friction: after a shear failure under compression
  |F_s| = tan(phi_r) (-F_n) while sliding (same page);
- bpm/parallel objectivity at large rotation increments (0.25 rad per step);
- bonds created between overlapping particles (`overlay/pair yes`, a lattice displaced
  at random by 0.1 d, then create_bonds) give the reference-state setup warning with
  the count of bonds beyond 0.05 (R_i + R_j).
"""
import math
import os
import re
import unittest

import numpy as np

import cdemtest as ct

R = 0.5e-3
HEAD2D = """
units si
dimension 2
boundary f f p
newton {newton}
atom_style bpm/sphere
atom_modify map array
comm_modify vel yes
region box block -5e-3 5e-3 -5e-3 1.5e-2 -1e-3 1e-3 units box
create_box {ntypes} box bond/types {nbt} extra/bond/per/atom 4 extra/special/per/atom 8
"""


def head(newton="on off", ntypes=1, nbt=1):
    return HEAD2D.format(newton=newton, ntypes=ntypes, nbt=nbt)


def pair_atoms(y, dx=2 * R, r2=R):
    """Two disks at height y: radius R at x = 0 and radius r2 at x = dx."""
    return (f"create_atoms 1 single 0 {y} 0 units box\n"
            f"create_atoms 1 single {dx} {y} 0 units box\n")


# --------------------------------------------------------------------------- softening
class SofteningModulusForm(ct.LammpsTestCase):
    """bond_coeff modulus E kappa sigma_n sigma_s ufn ufs mu == stiffness kn ks Sn Ss ...
    with kn = E A_c / L, ks = kn / kappa, S = sigma A_c, A_c = 2 r t (2D, r = min R),
    L = R_A + R_B; the stiffness form is per metre of thickness (multiplied by t).
    Unequal radii (0.5 and 0.75 mm) and t = 0.5 m, so that neither L = 2r nor t = 1
    hides a wrong factor.  Particle 2 is moved diagonally (tension + shear) through the
    peak into softening.  Reference: the stiffness-form run; tolerance 1e-9 of the peak
    force (the two forms differ only by the rounding of kn, S computed in the style)."""

    def forces(self, coeff):
        r1, r2, t = R, 0.75e-3, 0.5
        deck = head() + f"""
create_atoms 1 single 0 0 0 units box
create_atoms 1 single {r1 + r2} 0 0 units box
set atom 1 diameter {2 * r1}
set atom 2 diameter {2 * r2}
set group all density/disc 2100
pair_style zero 3e-3
pair_coeff * *
special_bonds lj 0 1 1 coul 1 1 1
bond_style bpm/softening thickness {t} overlay/pair no
bond_coeff 1 {coeff}
create_bonds single/bond 1 1 2
group b id 2
compute bl all bond/local b1
compute dmax all reduce max c_bl inputs local
timestep 1e-9
fix m b move linear 2.0 1.0 0 units box
variable fx1 equal fx[1]
variable fy1 equal fy[1]
fix p all print 5 "$(step) ${{fx1}} ${{fy1}} $(c_dmax)" file out.txt screen no title "# step fx fy D"
run 400
"""
        ct.run(deck, self.work)
        return ct.read_table(os.path.join(self.work, "out.txt"))

    def test_modulus_equals_stiffness(self):
        E, kappa, sn, ss, ufn, ufs, mu = 24.5e9, 1.77, 3.6e6, 4.0e6, 1e-6, 1.5e-6, 0.5
        r, L = R, R + 0.75e-3
        kn = E * 2 * r / L              # per metre of thickness
        a = self.forces(f"modulus {E} {kappa} {sn} {ss} {ufn} {ufs} {mu}")
        b = self.forces(f"stiffness {kn} {kn / kappa} {sn * 2 * r} {ss * 2 * r} {ufn} {ufs} {mu}")
        self.assertGreater(a["D"].max(), 0.3, "the run must reach softening")
        fmax = np.abs(b["fx"]).max()
        self.assertGreater(fmax, 0)
        np.testing.assert_allclose(a["fx"], b["fx"], rtol=0, atol=1e-9 * fmax)
        np.testing.assert_allclose(a["fy"], b["fy"], rtol=0, atol=1e-9 * fmax)
        np.testing.assert_allclose(a["D"], b["D"], rtol=0, atol=1e-9)


# ------------------------------------------------------------------------------ hybrid
class HybridFailureCounts(ct.LammpsTestCase):
    """bond_style hybrid bpm/parallel bpm/softening, four bonded pairs pulled or sheared
    kinematically: parallel pair 1-2 pulled (tension failure), parallel 3-4 sheared (shear
    failure; the residual bond opens and is deleted without a second event), softening
    5-6 pulled until broken, softening 7-8 pulled into softening only.  Exact counts:
    c_fail = [1, 1, 2, 1], energy > 0, one bond (7-8) left."""

    def test_counts_per_style(self):
        par = "18.3e9 1.77 1.0 0.1 8e6 51.3e6 18 1.0 26.6"
        soft = "stiffness 24.5e9 13.84e9 1800 2000 1e-7 2e-7 0.5"
        deck = head(nbt=2) + "".join(pair_atoms(3e-3 * k) for k in range(4)) + f"""
set group all diameter {2 * R}
set group all density/disc 2100
pair_style zero 3e-3
pair_coeff * *
special_bonds lj 0 1 1 coul 1 1 1
bond_style hybrid bpm/parallel thickness 1.0 overlay/pair no bpm/softening thickness 1.0 overlay/pair no
bond_coeff 1 bpm/parallel {par}
bond_coeff 2 bpm/softening {soft}
create_bonds single/bond 1 1 2
create_bonds single/bond 1 3 4
create_bonds single/bond 2 5 6
create_bonds single/bond 2 7 8
group g2 id 2
group g4 id 4
group g6 id 6
group g8 id 8
compute fail all bpm/failures
compute nb all nbond/atom
compute sumnb all reduce sum c_nb
timestep 1e-9
fix m2 g2 move linear 1.0 0 0 units box
fix m4 g4 move linear 0 5.0 0 units box
fix m6 g6 move linear 1.0 0 0 units box
fix m8 g8 move linear 0.075 0 0 units box
run 2000
print "FAIL $(c_fail[1]) $(c_fail[2]) $(c_fail[3]) $(c_fail[4]) $(c_fail[5]:%.10g) $(c_sumnb/2)"
"""
        log = ct.run(deck, self.work)
        v = [float(x) for x in log.split("FAIL ")[-1].split()[:6]]
        self.assertEqual(v[:4], [1.0, 1.0, 2.0, 1.0], log[-2000:])
        self.assertGreater(v[4], 0.0)
        self.assertEqual(v[5], 1.0)


# ----------------------------------------------------------------------------- contact
class WallContact(ct.LammpsTestCase):
    """A disk of radius R on a fix wall/gran yplane: r = L = R, k_n = E* 2 R t / R
    = 2 E* t (2D).  E* 1e6 Pa, t 0.5 m: k_n = 1e6 N/m.  Pressed with F = 10 N and
    damped (fix viscous), it settles at the analytic overlap F / (2 E* t) = 1e-5 m
    (tolerance 1e-6 relative: the damping leaves e^-80 of the initial transient)."""

    def test_pressed_disk_overlap(self):
        for form in ("deform", "series"):     # hooke/series: the same wall (no wall spring)
            with self.subTest(form=form):
                self.pressed_disk_overlap(form)

    def pressed_disk_overlap(self, form):
        E, t, Rw, F = 1e6, 0.5, 0.01, 10.0
        k = 2 * E * t
        m = math.pi * Rw**2 * 1000.0
        period = 2 * math.pi * math.sqrt(m / k)
        dt = period / 100
        deck = f"""
units si
dimension 2
boundary f f p
atom_style sphere
atom_modify map array
comm_modify vel yes
region box block -0.05 0.05 -0.05 0.05 -0.01 0.01 units box
create_box 1 box
create_atoms 1 single 0 {Rw} 0 units box
set atom 1 diameter {2 * Rw}
set atom 1 density/disc 1000
pair_style granular
pair_coeff * * hooke/{form} {E} {t} 0 tangential linear_history/ratio 1.5 0.5 damping velocity
fix w all wall/gran granular hooke/{form} {E} {t} 0 tangential linear_history/ratio 1.5 0.5 damping velocity yplane 0 NULL
fix 1 all nve/sphere disc
fix 2 all enforce2d
fix v all viscous {0.9 * 2 * math.sqrt(k * m)}
fix f all addforce 0 {-F} 0
timestep {dt}
run 3000
print "Y $(y[1]:%.15g) $(fy[1]:%.15g)"
"""
        log = ct.run(deck, self.work)
        y = float(log.split("Y ")[-1].split()[0])
        self.assertAlmostEqual((Rw - y) / (F / k), 1.0, delta=1e-6)


class Mixing(ct.LammpsTestCase):
    """pair_coeff 1 1 and 2 2 only: the 1-2 contact uses E* = 2 E1 E2 / (E1 + E2),
    t = (t1 + t2) / 2, gamma = sqrt(g1 g2) (doc/gran_sub_mod_normal_hooke_deform.md).
    Radii 0.5 and 1, overlap 0.01: F = E* 2 r t / L delta (analytic, 1e-9 relative);
    a relative normal velocity v adds gamma v (damping velocity, analytic, 1e-9)."""

    def force(self, vrel):
        deck = f"""
units si
dimension 2
boundary f f p
atom_style sphere
atom_modify map array
comm_modify vel yes
region box block -5 5 -5 5 -0.5 0.5 units box
create_box 2 box
create_atoms 1 single 0 0 0 units box
create_atoms 2 single 1.49 0 0 units box
set atom 1 diameter 1.0
set atom 2 diameter 2.0
set group all density/disc 1000
pair_style granular
pair_coeff 1 1 hooke/deform 1000 1.0 1.0 tangential linear_history/ratio 1.5 0.5 damping velocity
pair_coeff 2 2 hooke/deform 4000 0.5 100.0 tangential linear_history/ratio 1.5 0.5 damping velocity
velocity all set 0 0 0 units box
set atom 2 vx {-vrel}
run 0
print "F $(fx[1]:%.15g)"
"""
        log = ct.run(deck, self.work)
        return float(log.split("F ")[-1].split()[0])

    def test_mixed_coefficients(self):
        E = 2 * 1000 * 4000 / 5000.0
        t = 0.75
        gamma = math.sqrt(1.0 * 100.0)
        kn = E * 2 * 0.5 * t / 1.5
        f0 = self.force(0.0)
        self.assertAlmostEqual(-f0 / (kn * 0.01), 1.0, delta=1e-9)
        f1 = self.force(0.1)
        self.assertAlmostEqual(abs(f1 - f0) / (gamma * 0.1), 1.0, delta=1e-9)


# ---------------------------------------------------------------------- parallel bond
PAR = "22.1e9 1.77 1.0 0.1 5e6 38.1e6 0 1.0 26.6"


def parallel_deck(body, natoms=2, style_extra="", coeff=PAR, pair=False):
    atoms = "".join(f"create_atoms 1 single {k * 2 * R} 0 0 units box\n" for k in range(natoms))
    pair_cmd = ("pair_style granular\npair_coeff * * hooke/deform 22.1e9 1.0 0 tangential "
                "linear_history/ratio 1.77 0.5 damping velocity") if pair else \
        "pair_style zero 3e-3\npair_coeff * *"
    return head() + atoms + f"""
set group all diameter {2 * R}
set group all density/disc 2100
{pair_cmd}
special_bonds lj/coul 1 1 1
bond_style bpm/parallel thickness 1.0 overlay/pair yes {style_extra}
bond_coeff 1 {coeff}
compute bl all bond/local b1 b2 b3 b4
compute nb all nbond/atom
compute sumnb all reduce sum c_nb
compute fail all bpm/failures
compute tq all property/atom tqz
timestep 1e-9
{body}
"""


class DamageAtom(ct.LammpsTestCase):
    """A chain 1-2-3 (bonds 1-2, 2-3); atom 3 pulled until bond 2-3 fails in tension.
    doc: d_NAME = 1 once any bond of the atom failed, else 0: exactly [0, 0, 0] before,
    [0, 1, 1] after (exact values)."""

    def test_damage_after_tension_failure(self):
        body = """
create_bonds single/bond 1 1 2
create_bonds single/bond 1 2 3
group g3 id 3
run 0
write_dump all custom before.txt id d_dmg modify sort id
fix m g3 move linear 1.0 0 0 units box
run 1000
write_dump all custom after.txt id d_dmg modify sort id
print "NB $(c_sumnb/2) $(c_fail[1])"
"""
        log = ct.run(parallel_deck(body, natoms=3, style_extra="damage/atom dmg"), self.work)
        self.assertEqual(log.split("NB ")[-1].split()[:2], ["1", "1"])
        for f, ref in (("before.txt", [0, 0, 0]), ("after.txt", [0, 1, 1])):
            rows = np.loadtxt(os.path.join(self.work, f), skiprows=9, ndmin=2)
            np.testing.assert_array_equal(rows[:, 1], ref, f)


class MomentsNo(ct.LammpsTestCase):
    """A bonded pair whose disks spin in opposite senses (omega -w, +w, no integrator):
    a relative rotation 2 w dt per step with no shear at the contact point (d_1 theta_1
    + d_2 theta_2 = 0).  moments yes: |M_b| = k_n I 2 w n dt (analytic, 1e-9, the
    control); moments no: no moment and no torque on either disk (exactly 0 expected,
    asserted below 1e-12 of the moments-yes torque)."""

    def state(self, extra):
        w, n = 50.0, 200
        body = f"""
create_bonds single/bond 1 1 2
set atom 1 omega 0 0 {-w}
set atom 2 omega 0 0 {w}
run {n}
print "S $(C_tq[1]:%.15g) $(C_tq[2]:%.15g)"
dump b all local 1 bonds.txt c_bl[*]
dump_modify b format float %.15g
run 0
"""
        log = ct.run(parallel_deck(body, style_extra=extra), self.work)
        tq = [float(x) for x in log.split("S ")[-1].split()[:2]]
        s = ct.read_dump_local(os.path.join(self.work, "bonds.txt"))
        return tq, s, w, n

    def test_no_bending_moment(self):
        kn = 22.1e9 / (2 * R)
        I = 2.0 / 3.0 * R**3
        tq, s, w, n = self.state("moments yes")
        mb = kn * I * 2 * w * n * 1e-9
        self.assertAlmostEqual(s["c_bl[3]"][-1] / mb, 1.0, delta=1e-9)
        self.assertAlmostEqual(abs(tq[0]) / mb, 1.0, delta=1e-9)
        tq, s, w, n = self.state("moments no")
        self.assertLess(abs(s["c_bl[3]"][-1]), 1e-12 * mb)
        self.assertLess(max(abs(tq[0]), abs(tq[1])), 1e-12 * mb)
        self.assertLess(abs(s["c_bl[2]"][-1]), 1e-12 * kn * 1e-3 * 1e-9)   # no shear


class ResidualFriction(ct.LammpsTestCase):
    """A bonded pair pressed together by a constant force F_N = 1000 N on disk 2 (sigma_n
    = 1 MPa < C = 5 MPa, phi 0, phi_r 26.6 deg), settled with fix viscous, then sheared
    at 1 m/s (fy held 0, x free, undamped: a damper would resist the x motion r = const
    needs while sliding, 6e-3 m/s at 6 um, and take 6 % of F_N).  The bond fails in shear (status 1, one shear failure, the bond stays,
    d_NAME = 1 for both disks) and then slides with |F_s| = tan(phi_r) (-F_n) (analytic,
    1e-9 relative at every sliding output) and -F_n = F_N within 1 %."""

    def test_sliding_at_tan_phi_r(self):
        FN = 1000.0
        body = f"""
create_bonds single/bond 1 1 2
group g2 id 2
fix 1 g2 nve
fix v g2 viscous 1e4
fix s g2 setforce NULL 0 0
fix a g2 addforce {-FN} 0 0
run 3000
unfix v
velocity g2 set 0 1.0 0 units box
dump b all local 100 bonds.txt c_bl[*]
dump_modify b format float %.15g
run 6000
write_dump all custom dmg.txt id d_dmg modify sort id
print "NB $(c_sumnb/2) $(c_fail[1]) $(c_fail[2])"
"""
        coeff = "22.1e9 1.77 1.0 0.1 5e6 5e6 0 1.0 26.6"
        log = ct.run(parallel_deck(body, coeff=coeff, style_extra="damage/atom dmg"), self.work)
        self.assertEqual(log.split("NB ")[-1].split()[:3], ["1", "0", "1"])
        s = ct.read_dump_local(os.path.join(self.work, "bonds.txt"))
        fn, fs, status = s["c_bl[1]"], s["c_bl[2]"], s["c_bl[4]"]
        res = np.where(status == 1)[0]
        self.assertGreater(len(res), 20)
        late = res[len(res) // 2:]
        np.testing.assert_allclose(fs[late] / -fn[late], math.tan(math.radians(26.6)), rtol=1e-9)
        # -F_n stays at F_N up to the undamped x oscillation the failure and the start of
        # the shear excite (measured: 993-999 N over the second half): 1 %
        self.assertTrue(np.all(np.abs(-fn[late] / FN - 1.0) < 0.01), fn[late])
        d = np.loadtxt(os.path.join(self.work, "dmg.txt"), skiprows=9, ndmin=2)
        np.testing.assert_array_equal(d[:, 1], [1, 1])


class LargeRotationIncrements(ct.LammpsTestCase):
    """A bonded triangle spun rigidly (fix move rotate) at 0.25 rad per step for 2000
    steps (80 turns): the doc claims objectivity 'for any rotation per step'.  Forces,
    torques and energy stay at round-off.  Measured (max over the run, fluctuating, not
    growing steadily): |f| 2.1e-6 N = 9.6e-8 of the bond force at 1 nm of stretch (a
    shear of 1e-16 m), tq 1.15e-12 kn I, |pe| 6e-23 J; bounds = measured x 10 and 1e-20 J
    (the 2-turn small-increment test, test_parallel_bond.Objectivity, measures 1.0e-8 and
    1.05e-13)."""

    def test_rigid_spin_large_steps(self):
        period = 2 * math.pi / 0.25 * 1e-9
        body = f"""
create_atoms 1 single 5e-4 8.660254037844386e-4 0 units box
set atom 3 diameter 1e-3
set atom 3 density/disc 2100
create_bonds single/bond 1 1 2
create_bonds single/bond 1 1 3
create_bonds single/bond 1 2 3
fix m all move rotate 5e-4 2.886751345948129e-4 0 0 0 1 {period}
variable f equal sqrt(fx[1]^2+fy[1]^2+fx[2]^2+fy[2]^2+fx[3]^2+fy[3]^2)
variable tq equal abs(C_tq[1])+abs(C_tq[2])+abs(C_tq[3])
compute pe all pe bond
fix p all print 10 "${{f}} ${{tq}} $(c_pe:%.6g)" file out.txt screen no title "# f tq pe"
run 2000
"""
        ct.run(parallel_deck(body), self.work)
        d = ct.read_table(os.path.join(self.work, "out.txt"))
        kn = 22.1e9 / (2 * R)
        A, I = 2 * R, 2.0 / 3.0 * R**3
        print(f"\nlarge rotation: max f {d['f'].max():.3g} N = "
              f"{d['f'].max() / (kn * A * 1e-9):.3g} kn A 1nm, tq {d['tq'].max() / (kn * I):.3g} "
              f"kn I, pe {np.abs(d['pe']).max():.3g}")
        self.assertLess(d["f"].max(), 1e-6 * kn * A * 1e-9)
        self.assertLess(d["tq"].max(), 1.2e-11 * kn * I)
        self.assertLess(np.abs(d["pe"]).max(), 1e-20)


class OverlappingBondsWarn(ct.LammpsTestCase):
    """LAMMPS' impact-like packing: a hexagonal lattice (d = 1 mm) displaced at random by
    up to 0.1 d, bonds created between neighbours (create_bonds many, 0.5-1.5 d), with
    `overlay/pair yes`.  The setup warns once with the count of bonds whose
    |r0 - (R_i + R_j)| > 0.05 (R_i + R_j): reference count from the bond lengths dumped
    at step 0 (exact), largest deviation to the 3 digits printed."""

    def test_reference_warning_count(self):
        deck = ct.DECK_2D + f"""comm_modify vel yes
lattice custom 1e-3 a1 1 0 0 a2 0 1.7320508075688772 0 a3 0 0 1 basis 0 0 0 basis 0.5 0.5 0 spacing 1 0.8660254037844386 1 origin 0.25 0.25 0
region spec block 0 6e-3 0 5.2e-3 -0.5 0.5 units box
region box block -2e-3 8e-3 -2e-3 8e-3 -1e-3 1e-3 units box
create_box 1 box bond/types 1 extra/bond/per/atom 10 extra/special/per/atom 30
create_atoms 1 region spec
set group all diameter 1e-3
set group all density/disc 2100
displace_atoms all random 1e-4 1e-4 0 7 units box
pair_style granular
pair_coeff * * hooke/deform 18.3e9 1.0 0 tangential linear_history/ratio 1.77 0.5 damping velocity
special_bonds lj/coul 0 1 1
create_bonds many all all 1 0.5e-3 1.5e-3
special_bonds lj/coul 1 1 1
bond_style bpm/parallel thickness 1.0 overlay/pair yes
bond_coeff 1 18.3e9 1.77 1.0 0.1 8e6 51.3e6 18 1.0 26.6
compute bl all bond/local dist
dump b all local 1 bonds.txt c_bl
dump_modify b format float %.15g
fix 1 all nve/sphere disc
fix 2 all enforce2d
timestep 1e-9
run 0
undump b
run 10
"""
        log = ct.run(deck, self.work)
        dist = ct.read_dump_local(os.path.join(self.work, "bonds.txt"))["c_bl"]
        dev = (dist - 1e-3) / 1e-3
        nbad = int(np.sum(np.abs(dev) > 0.05))
        self.assertGreater(nbad, 10)
        w = [l for l in log.splitlines() if l.startswith("WARNING") and "reference" in l]
        self.assertEqual(len(w), 1, log[-3000:])
        m = re.search(r"(\d+) bond\(s\) took their reference .* largest: (overlap|gap) of "
                      r"([0-9.eE+-]+) \(R_i", w[0])
        self.assertIsNotNone(m, w[0])
        self.assertEqual(int(m.group(1)), nbad)
        worst = dev[np.argmax(np.abs(dev))]
        self.assertEqual(m.group(2), "overlap" if worst < 0 else "gap")
        self.assertAlmostEqual(float(m.group(3)), abs(worst), delta=5e-3 * abs(worst))


if __name__ == "__main__":
    unittest.main()
