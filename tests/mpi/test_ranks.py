"""Rank-count invariance: the same bonded lattice pulled apart on 1 and 2 MPI
ranks gives the same broken bonds (ids and modes, each recorded once), the
same failure counts and, to round-off, the same positions and velocities.
Bonds straddling the rank boundary (the lattice is split in x) included.
Also on 4 ranks (oversubscribed), after a `balance ... shift` and under
`comm_style tiled` with an RCB `balance`: identical events and counters, positions
to 1e-12 of the extent."""
import os
import unittest

import numpy as np

import cdemtest as ct
import specimens as sp


class Ranks(ct.LammpsTestCase):
    _ref = {}     # 1-rank reference runs, shared by the tests of the class

    def run_np(self, style, np_, newton_bond, decomp="", newton_pair="on"):
        """decomp: commands inserted before the run (a balance, comm_style tiled)."""
        head, load = sp.pull(style, nx=16, ny=12, newton_bond=newton_bond,
                             newton_pair=newton_pair)
        deck = head + load + decomp + """
dump ev all local 1 events.txt f_ev[1] f_ev[2] f_ev[3] f_ev[7]
dump_modify ev colname 1 time colname 2 id1 colname 3 id2 colname 4 mode
thermo_style custom step c_sumnb c_fail[1] c_fail[2] c_fail[3] c_fail[4] c_fail[5]
thermo_modify format float %.15g
thermo 500
run 3000
write_dump all custom final.txt id x y vx vy modify format float %.16g sort id
"""
        work = os.path.join(self.work, "np%d_%d" % (np_, abs(hash(decomp + newton_pair)) % 10000))
        log = ct.run(deck, work, np_=np_)
        fin = ct.read_dump_local(os.path.join(work, "final.txt"))
        ev = ct.read_dump_local(os.path.join(work, "events.txt"))
        rows = ct.thermo_rows(log, 7)
        events = sorted(zip(ev["id1"].astype(int), ev["id2"].astype(int), ev["mode"].astype(int))) if ev else []
        return fin, events, rows[-1]

    def compare(self, style, newton_bond, np_=2, decomp="", newton_pair="on"):
        key = (style, newton_bond, newton_pair)
        if key not in Ranks._ref:
            Ranks._ref[key] = self.run_np(style, 1, newton_bond, newton_pair=newton_pair)
        f1, e1, t1 = Ranks._ref[key]
        f2, e2, t2 = self.run_np(style, np_, newton_bond, decomp, newton_pair)
        self.assertGreater(len(e1), 5, "too few events to compare")
        self.assertEqual(len(e1), len(set(e1)), "an event recorded twice")
        self.assertEqual(e1, e2)
        np.testing.assert_array_equal(t1[:6], t2[:6])         # bonds left and counters
        self.assertAlmostEqual(t1[6] / t2[6], 1.0, places=9)   # energy released
        for c in ("x", "y"):
            np.testing.assert_allclose(f1[c], f2[c], rtol=0, atol=1e-12 * np.abs(f1[c]).max())
        vmax = max(np.abs(f1["vx"]).max(), np.abs(f1["vy"]).max())
        for c in ("vx", "vy"):
            np.testing.assert_allclose(f1[c], f2[c], rtol=0, atol=1e-8 * vmax)

    def test_parallel_newton_bond_off(self):
        self.compare("bpm/parallel", "off")

    def test_parallel_newton_bond_on(self):
        self.compare("bpm/parallel", "on")

    def test_softening_newton_bond_off(self):
        self.compare("bpm/softening", "off")

    # other decompositions (what a user's balance / comm_style may turn on): 4 ranks
    # (oversubscribed on a 2-core machine), a shifted and an RCB-tiled decomposition
    def test_parallel_4_ranks(self):
        self.compare("bpm/parallel", "off", np_=4)

    def test_softening_4_ranks(self):     # (bpm/softening replaces the contact: newton_bond off)
        self.compare("bpm/softening", "off", np_=4)

    def test_parallel_balance_shift(self):
        self.compare("bpm/parallel", "off", np_=2, decomp="balance 1.0 shift x 20 1.0\n")

    # comm_style tiled: LAMMPS' fix neigh/history (the contacts' shear history of pair
    # granular) has no reverse communication under CommTiled ("Reverse comm fix variable
    # not yet supported by CommTiled"), so tiled needs `newton off` for the pair
    def test_parallel_tiled_rcb(self):
        self.compare("bpm/parallel", "on", np_=4, newton_pair="off",
                     decomp="comm_style tiled\nbalance 1.0 rcb\n")

    def test_softening_tiled_rcb(self):
        self.compare("bpm/softening", "off", np_=2, newton_pair="off",
                     decomp="comm_style tiled\nbalance 1.0 rcb\n")


if __name__ == "__main__":
    unittest.main()
