"""Setup checks of the bond styles (issue 15): rank 0 warns once, naming the
style (and the hybrid it is a sub-style of), when
  - the time step exceeds 1.2 dt_c, dt_c = min_i sqrt(m_i / K_i) with K_i
    the sum of the normal stiffnesses of particle i's bonds;
  - bonds take their reference state at an overlap or gap > 5 % of R_i + R_j;
  - a restart file holds no history of the style (written by the other one):
    the bond state is reset (warning); a history of another size is refused."""
import math
import os
import re
import subprocess
import unittest

import cdemtest as ct
import specimens as sp

M = sp.mass()
E_CONTACT = 18.3e9                         # specimens.lattice contact modulus
KPAIR = {"bpm/parallel": 18.3e9 + E_CONTACT,  # deck rule (examples/common/bond_*.lmp):
         "bpm/softening": max(24.5e9, E_CONTACT)}    # stiffest bond(+contact) per pair
KBOND = {"bpm/parallel": 18.3e9, "bpm/softening": 24.5e9}    # bond type 1, t = 1 m
HEAD = ("units si\ndimension 2\nboundary f f p\nnewton on off\natom_style bpm/sphere\n"
        "atom_modify map array\ncomm_modify vel yes\n")
SPECIAL = {"bpm/parallel": "special_bonds lj/coul 1 1 1",
           "bpm/softening": "special_bonds lj 0 1 1 coul 1 1 1"}


def warnings(log, what):
    return [l for l in log.splitlines() if l.startswith("WARNING") and what in l]


class TimeStep(ct.LammpsTestCase):
    """Hexagonal lattice of equal disks, bond type 1 only (6 bonds per inner disk)."""

    def run_dt(self, style, f, hybrid=False, steps=0):
        # f times the decks' stable step, dt = sqrt(m_min / (6 k_pair,max))
        deck = sp.lattice(style, nx=6, ny=6)
        if hybrid:
            deck = deck.replace(f"bond_style {style}", f"bond_style hybrid {style}")
            deck = re.sub(r"^bond_coeff (\d) ", rf"bond_coeff \1 {style} ", deck, flags=re.M)
        dt = f * math.sqrt(M / (6 * KPAIR[style]))
        deck += (f"timestep {dt}\nfix 1 all nve/sphere disc\nfix 2 all enforce2d\n"
                 f"run {steps}\nrun {steps}\n")
        return ct.run(deck, self.work), dt

    def check(self, style, hybrid=False):
        log, dt = self.run_dt(style, 3.0, hybrid)
        w = warnings(log, "time step")
        self.assertEqual(len(w), 1, log[-3000:])    # once, although two runs
        name = (f"Bond style {style} (sub-style of bond_style hybrid)" if hybrid
                else f"Bond style {style}:")
        self.assertIn(name, w[0])
        self.assertIn("stiffest bond type 1", w[0])
        dtc = math.sqrt(M / (6 * KBOND[style]))
        factor = float(re.search(r"is ([0-9.eE+-]+) x the stable estimate", w[0]).group(1))
        self.assertAlmostEqual(factor, dt / dtc, delta=2e-3 * factor)
        est = float(re.search(r"sqrt\(m/K\) = ([0-9.eE+-]+) s", w[0]).group(1))
        self.assertAlmostEqual(est, dtc, delta=1e-5 * dtc)
        log, _ = self.run_dt(style, 0.9, hybrid)
        self.assertEqual(warnings(log, "time step"), [])
        log, _ = self.run_dt(style, 1.0, hybrid)
        self.assertEqual(warnings(log, "time step"), [])

    def test_parallel(self):
        self.check("bpm/parallel")

    def test_softening(self):
        self.check("bpm/softening")

    def test_hybrid_names_substyle(self):
        self.check("bpm/parallel", hybrid=True)


class Reference(ct.LammpsTestCase):
    """Bonds created at 50 % overlap or 20 % gap warn once; stress-free ones do not."""

    def pair_deck(self, style, r_over_D, extra_atoms=""):
        D = sp.D
        coeff = (sp.PARALLEL if style == "bpm/parallel" else sp.SOFTENING)[1]
        overlay = "yes" if style == "bpm/parallel" else "no"
        return HEAD + f"""
region box block -0.01 0.01 -0.01 0.01 -1e-3 1e-3 units box
create_box 1 box bond/types 1 extra/bond/per/atom 4 extra/special/per/atom 8
create_atoms 1 single 0 0 0 units box
create_atoms 1 single {r_over_D * D} 0 0 units box
create_atoms 1 single 0 {3 * D} 0 units box
create_atoms 1 single {1.2 * D} {3 * D} 0 units box
create_atoms 1 single 0 {6 * D} 0 units box
create_atoms 1 single {D} {6 * D} 0 units box
set group all diameter {D}
set group all density/disc {sp.RHO}
pair_style zero {2 * D}
pair_coeff * *
{SPECIAL[style]}
create_bonds single/bond 1 1 2
create_bonds single/bond 1 3 4
create_bonds single/bond 1 5 6
bond_style {style} thickness 1.0 overlay/pair {overlay}
bond_coeff 1 {coeff}
timestep 1e-9
fix 1 all nve/sphere disc
fix 2 all enforce2d
run 10
run 10
"""

    def check(self, style):
        log = ct.run(self.pair_deck(style, 0.5), self.work)
        w = warnings(log, "reference")
        self.assertEqual(len(w), 1, log[-3000:])
        self.assertIn(f"Bond style {style}: 2 bond(s) took their reference", w[0])
        self.assertIn("largest: overlap of 0.5 (R_i + R_j), bond 1-2", w[0])

    def test_parallel(self):
        self.check("bpm/parallel")

    def test_softening(self):
        self.check("bpm/softening")

    def test_generated_specimen_is_quiet(self):
        # a stress-free specimen of tools/generate, at the decks' time step (f = 1):
        # neither warning
        out = os.path.join(self.work, "spec")
        subprocess.run(["/usr/bin/python3", os.path.join(ct.ROOT, "tools", "generate"), "rect",
                        "--width", "0.02", "--height", "0.02", "--material", "C10",
                        "--dmax", "8e-3", "--seed", "3", "-q", "-o", out],
                       check=True, capture_output=True, text=True, timeout=300)
        common = os.path.join(ct.ROOT, "examples", "common")
        for bond in ("parallel", "softening"):
            # the decks' own set-up (examples/common/setup.lmp without the protocol)
            deck = f"""
variable root string {ct.ROOT}
variable material index C10
variable bond index {bond}
variable tmodel index 1.0
variable mscale index 1.0
variable dtf index 1.0
variable friction index 1
variable moments index 1
variable nevents index 100
include {common}/material.lmp
include {common}/system.lmp
read_data {out}.data
include {out}.vars
include {common}/styles.lmp
fix 1 all nve/sphere disc
fix 2 all enforce2d
run 20
"""
            log = ct.run(deck, os.path.join(self.work, bond))
            self.assertIn("dt_stable", log)
            self.assertEqual(warnings(log, "Bond style"), [], bond)
            # the same specimen at 3x the decks' step warns
            log = ct.run(deck.replace("variable dtf index 1.0", "variable dtf index 3.0")
                         .replace("run 20", "run 0"), os.path.join(self.work, bond + "3"))
            w = warnings(log, "time step")
            self.assertEqual(len(w), 1, bond)
            factor = float(re.search(r"is ([0-9.eE+-]+) x the stable estimate", w[0]).group(1))
            print(f"\n{bond}: generated C10 specimen, decks' dt = {factor / 3:.3g} dt_c")


class CrossStyleRestart(ct.LammpsTestCase):
    """A restart of one style read with the other: warning, bond state reset."""

    def write(self, style, work):
        deck = sp.lattice(style, nx=6, ny=6) + f"""
timestep {0.2 * math.sqrt(M / (6 * KPAIR[style]))}
velocity all set 0 0 0 units box
velocity top set 0 0.5 0 units box
fix 1 all nve/sphere disc
fix 2 all enforce2d
run 50
write_restart w.restart
"""
        ct.run(deck, work)
        return os.path.join(work, "w.restart")

    def read(self, restart, style, work, expect_error=False):
        coeffs = sp.PARALLEL if style == "bpm/parallel" else sp.SOFTENING
        overlay = "yes" if style == "bpm/parallel" else "no"
        deck = HEAD + f"""read_restart {restart}
pair_style zero {2 * sp.D}
pair_coeff * *
{SPECIAL[style]}
bond_style {style} thickness 1.0 overlay/pair {overlay}
""" + "".join(f"bond_coeff {t} {coeffs[t]}\n" for t in (1, 2, 3)) + """
fix 1 all nve/sphere disc
fix 2 all enforce2d
run 10
run 10
"""
        return ct.run(deck, work, expect_error=expect_error)

    def check(self, writer, reader):
        restart = self.write(writer, os.path.join(self.work, "w"))
        log = self.read(restart, reader, os.path.join(self.work, "r"))
        w = warnings(log, "RESET")
        self.assertEqual(len(w), 1, log[-3000:])
        self.assertIn(f"Bond style {reader}: the restart file holds no bond history of this "
                      "style", w[0])
        self.assertIn(f"written by bond style {writer}", w[0])
        # the same style read back: no such warning
        log = self.read(restart, writer, os.path.join(self.work, "s"))
        self.assertEqual(warnings(log, "RESET"), [])

    def test_parallel_read_as_softening(self):
        self.check("bpm/parallel", "bpm/softening")

    def test_softening_read_as_parallel(self):
        self.check("bpm/softening", "bpm/parallel")

    def test_other_history_size_is_refused(self):
        restart = self.write("bpm/parallel", os.path.join(self.work, "w"))
        with open(restart, "rb") as f:
            data = bytearray(f.read())
        k = data.find((0x43444d31).to_bytes(4, "little"))
        self.assertGreater(k, 0)
        self.assertEqual(int.from_bytes(data[k + 8:k + 12], "little"), 13)    # 4 + 9 values
        data[k + 8:k + 12] = (14).to_bytes(4, "little")
        with open(restart, "wb") as f:
            f.write(data)
        err = self.read(restart, "bpm/parallel", os.path.join(self.work, "r"), expect_error=True)
        self.assertIn("Bond style bpm/parallel: the restart file was written by a build of "
                      "bpm/parallel with 14 history values per bond, this build has 13", err)


if __name__ == "__main__":
    unittest.main()
