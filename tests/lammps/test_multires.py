"""A multi-resolution beam (tools/generate --band 0.048, fine 0.5-1 mm in the band, coarse 2-4 mm
outside, about 1800 particles) sits still in our lmp: with the C10 parallel bonds and the
contacts on 2 ranks the kinetic energy stays 0 and no atom moves over 500 undamped steps at
the deck's stable time step; and examples/beam/in.beam with a platen practically at rest (vplaten 1e-12 m/s; 0 divides by 0 in the deck,
300 steps) measures no force, no CMOD and breaks no bond."""
import os
import subprocess

import numpy as np

import cdemtest as ct
from cdem.post import lammps_io

GEN = os.path.join(ct.ROOT, "tools", "generate")


class MultiresSitsStill(ct.LammpsTestCase):
    def generate(self):
        out = os.path.join(self.work, "mr")
        subprocess.run(["/usr/bin/python3", GEN, "beam", "--depth", "0.05", "--material", "C10",
                        "--dmax", "8e-3", "--rmin", "0.5e-3", "--rmax", "1e-3", "--band", "0.048",
                        "--seed", "2", "-q", "-o", out],
                       check=True, capture_output=True, text=True, timeout=300)
        return out

    def test_still_parallel_2ranks(self):
        out = self.generate()
        bc = "".join(f"bond_coeff {t} ${{pb_Eb_{t}}} ${{pb_kappab_{t}}} ${{pb_lambda_{t}}} "
                     f"${{pb_beta_{t}}} ${{pb_sigmat_{t}}} ${{pb_C_{t}}} ${{pb_phi_{t}}} ${{pb_a_{t}}} "
                     f"${{pb_phir_{t}}}\n" for t in (1, 2, 3))
        pc = "".join(f"pair_coeff {a} hooke/deform ${{ct_E_{e}}} 1.0 0 tangential linear_history/ratio "
                     f"${{ct_kappa_{e}}} ${{ct_mu}} damping velocity\n"
                     for a, e in (("1 1", "1"), ("2 2", "2"), ("1 2", "12"), ("* 3", "1")))
        deck = ct.DECK_2D + f"""include {os.path.join(ct.ROOT, 'potentials', 'C10.params')}
special_bonds lj/coul 1 1 1
read_data {out}.data extra/special/per/atom 20
include {out}.vars
comm_modify vel yes cutoff $(3.3*v_rmax)
set group all density/disc ${{mat_rho}}
pair_style granular
{pc}bond_style bpm/parallel thickness 1.0 overlay/pair yes
{bc}compute nb all nbond/atom
compute sumnb all reduce sum c_nb
compute dsp all displace/atom
compute dmax all reduce max c_dsp[4]
compute fmag all property/atom fx fy
compute fmax all reduce max c_fmag[1] c_fmag[2]
fix 1 all nve/sphere disc
fix 2 all enforce2d
# the deck's stable step (examples/common/styles.lmp): 0.2 sqrt(m_min / k), m_min of the fine rmin
timestep $(0.2*sqrt(PI*v_rmin^2*v_mat_rho/(v_pb_Eb_3*v_pb_lambda_3)))
thermo_style custom step ke c_sumnb c_dmax c_fmax[1] c_fmax[2]
thermo_modify format float %.10g norm no
thermo 100
run 500
"""
        log = ct.run(deck, self.work, np_=2)
        rows = ct.thermo_rows(log, 6)
        self.assertEqual(len(rows), 6)
        self.assertTrue(np.all(rows[:, 2] == rows[0, 2]))       # no bond broke
        self.assertTrue(np.all(rows[:, 1] == 0.0), rows[:, 1])  # no kinetic energy
        self.assertTrue(np.all(rows[:, 3] == 0.0), rows[:, 3])  # no displacement
        self.assertTrue(np.all(np.abs(rows[:, 4:6]) == 0.0))

    def test_beam_deck_platen_at_rest(self):
        out = self.generate()
        run = os.path.join(self.work, "run")
        ct.run("include %s\n" % os.path.join(ct.ROOT, "examples", "beam", "in.beam"), self.work,
               np_=2, variables={"root": ct.ROOT, "data": out, "material": "C10",
                                 "outdir": run, "vplaten": 1e-12, "maxsteps": 300, "nout": 50,
                                 "ncheck": 100})
        c = ct.read_table(os.path.join(run, "curve.txt"))
        self.assertGreaterEqual(len(c["step"]), 5)
        self.assertLess(np.abs(c["force"]).max(), 1e-6)
        self.assertLess(np.abs(c["cmod"]).max(), 1e-12)
        meta = lammps_io.read_keyvalue(os.path.join(run, "meta.txt"))
        self.assertAlmostEqual(float(meta["rmax"]), 4e-3)
        ev = os.path.join(run, "events.txt")
        if os.path.exists(ev):                 # a dump local of the failures: no entry
            d = ct.read_dump_local(ev)
            self.assertEqual(sum(len(v) for v in d.values()), 0)


if __name__ == "__main__":
    import unittest
    unittest.main()
