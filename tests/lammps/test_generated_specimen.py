"""A specimen from tools/generate loads in our lmp and sits still: with the
bond styles and the contact, a 20 mm C10 square (three phases, three bond
types) and a small notched beam keep zero kinetic energy and carry no
force over a short undamped run (no spurious initial stress)."""
import os
import subprocess
import unittest

import numpy as np

import cdemtest as ct

GEN = os.path.join(ct.ROOT, "tools", "generate")

STYLES = {
    "parallel": """special_bonds lj/coul 1 1 1
bond_style bpm/parallel thickness 1.0 overlay/pair yes
""" + "".join(f"bond_coeff {t} ${{pb_Eb_{t}}} ${{pb_kappab_{t}}} ${{pb_lambda_{t}}} ${{pb_beta_{t}}} "
              f"${{pb_sigmat_{t}}} ${{pb_C_{t}}} ${{pb_phi_{t}}} ${{pb_a_{t}}} ${{pb_phir_{t}}}\n" for t in (1, 2, 3)),
    "softening": """special_bonds lj 0 1 1 coul 1 1 1
bond_style bpm/softening thickness 1.0 overlay/pair no
""" + "".join(f"bond_coeff {t} stiffness ${{sb_kn_{t}}} ${{sb_ks_{t}}} ${{sb_Sn_{t}}} ${{sb_Ss_{t}}} "
              f"${{sb_ufn_{t}}} ${{sb_ufs_{t}}} ${{sb_mu_{t}}}\n" for t in (1, 2, 3)),
}
PARAMS = {"parallel": "C10.params", "softening": "softening_C10.params"}


class SitsStill(ct.LammpsTestCase):
    def generate(self, *args):
        out = os.path.join(self.work, "spec")
        subprocess.run(["/usr/bin/python3", GEN] + list(args) + ["--seed", "3", "-q", "-o", out],
                       check=True, capture_output=True, text=True, timeout=300)
        return out

    def still(self, out, bond):
        deck = ct.DECK_2D + f"""comm_modify vel yes
include {os.path.join(ct.ROOT, 'potentials', PARAMS[bond])}
special_bonds lj/coul 1 1 1
read_data {out}.data extra/special/per/atom 20
include {out}.vars
set group all density/disc ${{mat_rho}}
pair_style granular
pair_coeff 1 1 hooke/deform ${{ct_E_1}} 1.0 0 tangential linear_history/ratio ${{ct_kappa_1}} ${{ct_mu}} damping velocity
pair_coeff 2 2 hooke/deform ${{ct_E_2}} 1.0 0 tangential linear_history/ratio ${{ct_kappa_2}} ${{ct_mu}} damping velocity
pair_coeff 1 2 hooke/deform ${{ct_E_12}} 1.0 0 tangential linear_history/ratio ${{ct_kappa_12}} ${{ct_mu}} damping velocity
pair_coeff * 3 hooke/deform ${{ct_E_1}} 1.0 0 tangential linear_history/ratio ${{ct_kappa_1}} ${{ct_mu}} damping velocity
{STYLES[bond]}
compute nb all nbond/atom
compute sumnb all reduce sum c_nb
compute fmag all property/atom fx fy
compute fmax all reduce max c_fmag[1] c_fmag[2]
compute fmin all reduce min c_fmag[1] c_fmag[2]
compute ntype all count/type bond
fix 1 all nve/sphere disc
fix 2 all enforce2d
timestep 1e-8
thermo_style custom step ke c_sumnb c_fmax[1] c_fmax[2] c_fmin[1] c_fmin[2] c_ntype[1] c_ntype[2] c_ntype[3]
thermo_modify format float %.10g norm no
thermo 100
run 500
"""
        log = ct.run(deck, self.work)
        rows = ct.thermo_rows(log, 10)
        self.assertEqual(len(rows), 6)
        # all three bond types present and none broke
        self.assertTrue(np.all(rows[:, 7:] > 0), rows[0])
        self.assertTrue(np.all(rows[:, 2] == rows[0, 2]))
        # no force, no motion: bonds take their reference length at the first
        # evaluation and the packing leaves no contact overlap
        self.assertTrue(np.all(rows[:, 1] == 0.0), rows[:, 1])
        self.assertTrue(np.all(np.abs(rows[:, 3:7]) == 0.0))

    def test_c10_square_parallel(self):
        self.still(self.generate("rect", "--width", "0.02", "--height", "0.02", "--material", "C10",
                                 "--dmax", "8e-3"), "parallel")

    def test_c10_square_softening(self):
        self.still(self.generate("rect", "--width", "0.02", "--height", "0.02", "--material", "C10",
                                 "--dmax", "8e-3"), "softening")

    def test_small_notched_beam(self):
        self.still(self.generate("beam", "--depth", "0.02", "--material", "C10", "--dmax", "5e-3",
                                 "--rmin", "0.5e-3", "--rmax", "1e-3"), "parallel")


if __name__ == "__main__":
    unittest.main()
