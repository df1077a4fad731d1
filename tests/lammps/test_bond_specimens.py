"""Multi-particle tests of bpm/parallel and bpm/softening on small bonded
hexagonal lattices (tests/specimens.py): undamped energy conservation,
restart equality with breaking bonds, stability near the stable time step,
stiffness contrast, and a cascade of breaking bonds."""
import math
import os
import unittest

import numpy as np

import cdemtest as ct
import specimens as sp

M = math.pi * (sp.D / 2) ** 2 * sp.RHO      # disk mass per metre thickness


def kmax(E):
    """Normal stiffness of a bond (per metre) of modulus E between two equal disks."""
    return E / sp.D * sp.D    # kn_b A = (E/L)(2 R t), L = 2R


ENERGY = """
compute ke all ke
compute er all erotate/sphere
compute peb all pe bond
variable etot equal c_ke+1.25*c_er+c_peb
"""


class EnergyConservation(ct.LammpsTestCase):
    """Undamped vibration of a 4x4 bonded cluster (unbreakable parallel bonds with
    bending), 1e6 steps at dt = 0.1 sqrt(m/k).  Energy = KE + KE_rot (disks:
    I = m R^2/2; erotate/sphere assumes 2/5, hence 1.25) + bond energy.
    Drift = slope of a linear fit of the energy over the run, relative to the
    vibration energy (2 x mean bond energy).  Measured (3 seeds):
    still -2e-4..-8e-4, spinning 10 turns -1e-3..+1e-4; bound 2e-3.
    The velocity-Verlet fluctuation is O(dt^2): < 1 % here."""

    def drift(self, spin):
        strong = {k: "18.3e9 1.77 1.0 0.1 1e15 1e15 18 1.0 26.6" for k in (1, 2, 3)}
        dt = 0.1 * math.sqrt(M / kmax(18.3e9))
        deck = sp.lattice("bpm/parallel", nx=4, ny=4, coeffs=strong, pair=False) + ENERGY + f"""
timestep {dt}
run 0
displace_atoms all random 2e-8 2e-8 0 4 units box
variable xc equal xcm(all,x)
variable yc equal xcm(all,y)
variable vx atom -{spin}*(y-${{yc}})
variable vy atom {spin}*(x-${{xc}})
velocity all set v_vx v_vy 0 units box
set group all omega 0 0 {spin}
fix 1 all nve/sphere disc
fix 2 all enforce2d
thermo_style custom step v_etot c_ke c_peb
thermo_modify format float %.15g
thermo 500
run 1000000
"""
        log = ct.run(deck, self.work, timeout=900)
        rows = ct.thermo_rows(log, 4)[1:]
        e, evib = rows[:, 1], 2 * rows[:, 3].mean()
        self.assertGreater(evib, 0.1 * e.mean() if spin == 0 else 0.0, "no vibration")
        fluct = np.abs(e - e.mean()).max() / evib
        slope = np.polyfit(np.arange(len(e)), e, 1)[0] * len(e) / evib
        return fluct, slope, dt * 1e6 * spin / (2 * math.pi)

    def test_still(self):
        fluct, drift, _ = self.drift(0.0)
        self.assertLess(fluct, 1e-2)
        self.assertLess(abs(drift), 2e-3)

    def test_spinning_no_drift_from_rotation_update(self):
        fluct, drift, turns = self.drift(2000.0)
        self.assertGreater(turns, 9)
        self.assertLess(abs(drift), 2e-3)


class Pull:
    """Tension of a lattice (specimens.pull)."""
    style = None
    steps = 4000

    def deck(self, **kw):
        return sp.pull(self.style, **kw)

    def final_state(self, log_dir):
        d = ct.read_dump_local(os.path.join(log_dir, "final.txt"))
        order = np.argsort(d["id"])
        d = {k: v[order] for k, v in d.items()}
        log = open(os.path.join(log_dir, "log.lammps")).read()
        d["nb"] = float(log.split("NB ")[-1].split()[0])
        if "NB0 " in log:
            self.nb0 = float(log.split("NB0 ")[-1].split()[0])
        return d


class RestartParallel(Pull, ct.LammpsTestCase):
    style = "bpm/parallel"

    def run_pair(self):
        head, load = self.deck()
        n = self.steps // 2
        head = head + 'run 0\nprint "NB0 ${nbonds}"\n'
        dump = "write_dump all custom final.txt id x y vx vy omegaz modify format float %.16g\n"
        full = head + load + f"run {2 * n}\nprint \"NB ${{nbonds}}\"\n" + dump
        ct.run(full, os.path.join(self.work, "a"))
        first = head + load + f"run {n}\nwrite_restart mid.restart\n"
        ct.run(first, os.path.join(self.work, "b"))
        # read_restart: re-issue the styles and fixes (BPM bonds keep their history,
        # coefficients and settings are given again)
        lines = [l for l in head.splitlines() if l.startswith(("bond_style", "bond_coeff", "pair_style", "pair_coeff", "special_bonds lj/coul", "special_bonds lj 0 1 1 coul 1 1 1"))]
        second = ("units si\ndimension 2\nboundary f f p\nnewton on off\natom_style bpm/sphere\natom_modify map array\ncomm_modify vel yes\n"
                  "read_restart mid.restart\n" + "\n".join(lines[-(len(lines) - lines.index(next(l for l in lines if l.startswith('bond_style')))) :]) + "\n"
                  + "\n".join(l for l in head.splitlines() if l.startswith(("variable", "region bot", "region tp", "group", "compute")))
                  + "\n" + "\n".join(l for l in load.splitlines() if not l.startswith("velocity"))
                  + f"\nrun {n}\nprint \"NB ${{nbonds}}\"\n" + dump)
        ct.run(second, os.path.join(self.work, "b"))
        return self.final_state(os.path.join(self.work, "a")), self.final_state(os.path.join(self.work, "b"))

    def test_restart_equals_continuous(self):
        a, b = self.run_pair()
        # no local damping here: fix damping/cundall re-evaluates sign(v) with
        # full-step velocities in the setup of every run, so even two
        # consecutive run commands differ from one (LAMMPS behaviour, not ours)
        np.testing.assert_array_equal(a["id"], b["id"])
        self.assertEqual(a["nb"], b["nb"])
        self.assertLess(a["nb"], self.nb0, "no bond broke")
        # equal to round-off (summation order after re-neighbouring at the restart)
        for c in ("x", "y"):
            np.testing.assert_allclose(a[c], b[c], rtol=0, atol=1e-13 * np.abs(a[c]).max())
        vmax = max(np.abs(a["vx"]).max(), np.abs(a["vy"]).max())
        for c in ("vx", "vy"):
            np.testing.assert_allclose(a[c], b[c], rtol=0, atol=1e-9 * vmax)
        np.testing.assert_allclose(a["omegaz"], b["omegaz"], rtol=0,
                                   atol=1e-9 * np.abs(a["omegaz"]).max())


    def test_periodic_restart_output_loses_no_history(self):
        # LAMMPS trap: writing a restart file in the middle of a run clears the
        # bond-history "updated" flag; the next re-neighbouring would reload the
        # values saved at the restart step.  The run must not notice the output.
        head, load = self.deck()
        dump = "write_dump all custom final.txt id x y vx vy omegaz modify format float %.16g\nprint \"NB ${nbonds}\"\n"
        ct.run(head + load + f"run {self.steps}\n" + dump, os.path.join(self.work, "a"))
        ct.run(head + load + f"restart {self.steps // 7} r.*.restart\nrun {self.steps}\n" + dump,
               os.path.join(self.work, "b"))
        a = self.final_state(os.path.join(self.work, "a"))
        b = self.final_state(os.path.join(self.work, "b"))
        self.assertTrue(any(f.endswith(".restart") for f in os.listdir(os.path.join(self.work, "b"))))
        for c in ("x", "y", "vx", "vy", "omegaz"):
            np.testing.assert_array_equal(a[c], b[c])
        self.assertEqual(a["nb"], b["nb"])


class RestartSoftening(RestartParallel):
    style = "bpm/softening"

    def test_restart_equals_continuous(self):
        super().test_restart_equals_continuous()


class Stability(ct.LammpsTestCase):
    """Hard cases: stiffness contrast, a step at 0.9 of the stable limit, cascades.

    Stated stable limit (doc/bond_bpm_parallel.md): dt_c = sqrt(m_min / K_max)
    with K_max the largest sum over one particle of its bonds' and contacts'
    normal stiffness (kn_b A + k_n).  A hexagonal lattice has 6 bonds per disk.
    Measured stability limit of the contrast-100 lattice (free vibration, bisection):
    1.29 dt_c; tested stable at 0.95 x and unstable at 1.1 x that (DT_LIMIT below)."""

    def dtc(self, Emax, E_contact=18.3e9):
        return math.sqrt(M / (6 * (Emax + E_contact)))

    def run_case(self, style, coeffs, Emax, f, v=20.0, steps=3000, extra=""):
        head = sp.lattice(style, nx=8, ny=10, two_phase=True, coeffs=coeffs)
        dt = f * self.dtc(Emax)
        deck = head + ENERGY + f"""
timestep {dt}
velocity all set 0 0 0 units box
velocity top set 0 {v} 0 units box
fix 1 all nve/sphere disc
fix 2 all enforce2d
fix hold1 bottom setforce 0 0 0
fix hold2 top setforce 0 0 0
{extra}
variable work equal 0
thermo_style custom step c_ke c_er c_peb c_sumnb c_fail[1] c_fail[2] c_fail[4]
thermo_modify format float %.10g norm no
thermo 100
run {steps}
"""
        log = ct.run(deck, self.work)
        return ct.thermo_rows(log, 8)

    def check(self, rows, top_ke, bound=3.0):
        self.assertTrue(np.all(np.isfinite(rows)), "NaN/inf")
        # energy stays of the order of what the moving boundary puts in: KE of the
        # driven row plus the elastic energy stored; blow-up would be orders above
        ke = rows[:, 1] + 1.25 * rows[:, 2]
        self.assertLess(ke.max(), bound * (top_ke + rows[:, 3].max()) + 1e-30)

    def test_contrast_and_09_stable_step_parallel(self):
        top_ke = 0.5 * 8 * M * 20.0**2
        for ratio in (30.1 / 14.6, 100.0):
            c = dict(sp.PARALLEL)
            c[3] = f"{14.6e9 * ratio} 1.6 1.0 0.1 45e6 288.6e6 18 1.0 26.6"    # aggregate
            rows = self.run_case("bpm/parallel", c, 14.6e9 * ratio, 0.9)
            self.check(rows, top_ke)
            self.assertLess(rows[-1, 4], rows[0, 4], "no bond broke")

    def test_unstable_step_blows_up(self):
        # the same scene at 3x the stated limit is unstable: the check can fail
        c = dict(sp.PARALLEL)
        c[3] = f"{14.6e9 * 100} 1.6 1.0 0.1 1e15 1e15 18 1.0 26.6"
        c[1] = c[2] = "18.3e9 1.77 1.0 0.1 1e15 1e15 18 1.0 26.6"
        try:
            rows = self.run_case("bpm/parallel", c, 14.6e9 * 100, 3.0, steps=2000)
            blown = (not np.all(np.isfinite(rows))) or \
                (rows[:, 1] + 1.25 * rows[:, 2]).max() > 1e3 * (0.5 * 8 * M * 400 + rows[:, 3].max())
        except ct.LammpsError:
            blown = True    # LAMMPS stops on lost atoms / NaN: also a blow-up
        self.assertTrue(blown)

    # Measured stability limit (this file's dt_c, the stated estimate) of the contrast-100
    # lattice of test_unstable_step_blows_up (unbreakable bonds, contacts on), vibrating
    # freely from random displacements of 2e-8 m (no driven row: the driven scene's limit
    # drifts with the strain, 1.24-1.25 dt_c over 2000 steps, below 1.2 over 6000, from the
    # geometric stiffness of the stretched bonds).  Bisection, 5000 steps each (energy
    # KE + 1.25 KE_rot + bond energy relative to its start, max over the run):
    #   1.285 dt_c: max 1.0 (also over 20000 steps), 1.29: 1.028 (growing),
    #   1.295: lost atoms.  Measured limit 1.29 dt_c (4Feb2025 build, 1 rank).
    DT_LIMIT = 1.29

    def free_vibration(self, f, steps=5000):
        c = dict(sp.PARALLEL)
        c[3] = f"{14.6e9 * 100} 1.6 1.0 0.1 1e15 1e15 18 1.0 26.6"
        c[1] = c[2] = "18.3e9 1.77 1.0 0.1 1e15 1e15 18 1.0 26.6"
        deck = sp.lattice("bpm/parallel", nx=8, ny=10, two_phase=True, coeffs=c) + ENERGY + f"""
timestep {f * self.dtc(14.6e9 * 100)}
run 0
displace_atoms all random 2e-8 2e-8 0 4 units box
fix 1 all nve/sphere disc
fix 2 all enforce2d
thermo_style custom step v_etot c_ke c_peb
thermo_modify format float %.10g norm no
thermo 100
run {steps}
"""
        try:
            rows = ct.thermo_rows(ct.run(deck, self.work), 4)[1:]
        except ct.LammpsError:
            return math.inf        # lost atoms / NaN: blown up
        if not np.all(np.isfinite(rows)):
            return math.inf
        return rows[:, 1].max() / rows[0, 1]

    def test_measured_limit_bracket(self):
        # stable at 0.95 x the measured limit: the energy never exceeds its start by
        # 1 % (measured: exactly 1.0, the contacts' friction only takes energy out)
        self.assertLess(self.free_vibration(0.95 * self.DT_LIMIT), 1.01)
        # unstable at 1.1 x the measured limit: energy grows by orders of magnitude
        # (measured: lost atoms within 5000 steps from 1.295 dt_c on)
        self.assertGreater(self.free_vibration(1.1 * self.DT_LIMIT), 1e3)

    def test_driven_scene_unstable_at_1_1_measured_limit(self):
        # the scene of test_unstable_step_blows_up at 1.1 x the measured limit (instead
        # of 3 x dt_c) also blows up (measured: from 1.25 dt_c on within 2000 steps)
        c = dict(sp.PARALLEL)
        c[3] = f"{14.6e9 * 100} 1.6 1.0 0.1 1e15 1e15 18 1.0 26.6"
        c[1] = c[2] = "18.3e9 1.77 1.0 0.1 1e15 1e15 18 1.0 26.6"
        try:
            rows = self.run_case("bpm/parallel", c, 14.6e9 * 100, 1.1 * self.DT_LIMIT, steps=2000)
            blown = (not np.all(np.isfinite(rows))) or \
                (rows[:, 1] + 1.25 * rows[:, 2]).max() > 1e3 * (0.5 * 8 * M * 400 + rows[:, 3].max())
        except ct.LammpsError:
            blown = True
        self.assertTrue(blown)

    def test_contrast_softening(self):
        top_ke = 0.5 * 8 * M * 20.0**2
        c = dict(sp.SOFTENING)
        c[3] = "stiffness 2.45e12 1.384e12 180000 200000 30e-6 40e-6 0.5"   # 100x mortar
        rows = self.run_case("bpm/softening", c, 2.45e12, 0.9)
        self.check(rows, top_ke)

    def cascade(self, style, coeffs):
        # stretch the whole lattice by 2 % in one go: every bond is far past its
        # strength and most break within a few steps
        head = sp.lattice(style, nx=8, ny=10, coeffs=coeffs)
        dt = 0.9 * self.dtc(30.1e9)
        deck = head + ENERGY + f"""
timestep {dt}
run 0
variable xc equal xcm(all,x)
variable yc equal xcm(all,y)
variable sx atom 0.02*(x-${{xc}})
variable sy atom 0.02*(y-${{yc}})
displace_atoms all move v_sx v_sy 0 units box
fix 1 all nve/sphere disc
fix 2 all enforce2d
thermo_style custom step c_ke c_er c_peb c_sumnb c_fail[1] c_fail[2] c_fail[4]
thermo_modify format float %.10g norm no
thermo 1
run 10
"""
        log = ct.run(deck, self.work)
        nb0 = ct.thermo_rows(log, 5)[0, 2]     # before the stretch (run 0)
        self.assertGreater(nb0, 100)
        rows = ct.thermo_rows(log, 8)
        rows[:, 4] /= nb0                      # fraction of bond ends left
        return rows

    def test_cascade_parallel(self):
        rows = self.cascade("bpm/parallel", sp.PARALLEL)
        self.assertTrue(np.all(np.isfinite(rows)))
        self.assertLess(rows[-1, 4], 0.2, "most bonds should break")
        # energy after the cascade is bounded by the elastic energy of the stretch
        e_in = (2 * 8 * 10 * 3) * 0.5 * 30.1e9 * (0.02 * sp.D) ** 2
        self.assertLess((rows[1:, 1] + 1.25 * rows[1:, 2]).max(), e_in)

    def test_cascade_softening(self):
        brittle = {k: "stiffness 24.5e9 13.84e9 1800 2000 1e-7 2e-7 0.5" for k in (1, 2, 3)}
        rows = self.cascade("bpm/softening", brittle)
        self.assertTrue(np.all(np.isfinite(rows)))
        self.assertLess(rows[-1, 4], 0.2, "most bonds should break")
        self.assertLess((rows[1:, 1] + 1.25 * rows[1:, 2]).max(), 1.0)


if __name__ == "__main__":
    unittest.main()
