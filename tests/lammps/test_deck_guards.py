"""The decks refuse unknown values of their enumerated -var options with a LAMMPS
error naming the value and the allowed ones, and a non-zero exit, before anything
is built or generated (issue 15): a typo such as `-var test modeIII` used to run
with nothing moving.

Run: cd tests/lammps && CDEM_LMP=... CDEM_ROOT=... /usr/bin/python3 -m unittest -v test_deck_guards
"""
import os
import unittest

import cdemtest as ct

ROOT = ct.ROOT


def run_deck(deck, workdir, **variables):
    """Run examples/<deck> on one rank (no mpirun); returns (exit code, output)."""
    cmd = ct.lmprun.lmp_command(os.path.join(ROOT, "examples", deck), lmp=ct.LMP, np=1,
                                pre=["-nocite"], log="none",
                                variables=dict({"root": ROOT}, **variables), mpirun=None)
    p = ct.lmprun.run(cmd, cwd=workdir, capture=True, timeout=120)
    return p.returncode, p.output


class DeckGuards(ct.LammpsTestCase):
    def refused(self, deck, *needles, **variables):
        # a data prefix that does not exist and a size the generator refuses: if a guard
        # did not fire, the deck would stop on the data file (or fail generating) instead
        variables.setdefault("outdir", os.path.join(self.work, "out"))
        code, out = run_deck(deck, self.work, **variables)
        self.assertNotEqual(code, 0, out[-2000:])
        err = "\n".join(l for l in out.splitlines() if "ERROR" in l)
        for n in needles:
            self.assertIn(n, err, out[-2000:])
        self.assertNotIn("not found", err)
        return err

    def test_two_particle_unknown_test(self):
        self.refused("two_particle/in.two_particle", "-var test modeIII",
                     "modeI, modeII, tension_shear or compression_shear", test="modeIII")
        self.assertFalse(os.path.exists(os.path.join(self.work, "out", "fd.txt")))

    def test_two_particle_unknown_bond(self):
        self.refused("two_particle/in.two_particle", "-var bond parallell",
                     "softening or parallel", bond="parallell")

    def test_beam_unknown_bond_and_material(self):
        data = os.path.join(self.work, "nodata", "beam")
        self.refused("beam/in.beam", "-var bond soft", "parallel or softening", bond="soft",
                     data=data, size="D9")
        self.refused("beam/in.beam", "-var material C11", "potentials/C11.params",
                     material="C11", data=data, size="D9")
        self.assertFalse(os.path.exists(data + ".data"))

    def test_calibration_decks_unknown_bond_and_material(self):
        data = os.path.join(self.work, "nodata", "specimen")
        for deck in ("in.compression", "in.brazilian", "in.tension", "in.prism_bending",
                     "in.notched40"):
            self.refused("calibration/" + deck, "-var bond paralel", "parallel or softening",
                         bond="paralel", data=data)
            self.refused("calibration/" + deck, "-var material M2", "potentials/M2.params",
                         material="M2", data=data)

    def test_brazilian_unknown_platen(self):
        data = os.path.join(self.work, "nodata", "disc")
        self.refused("calibration/in.brazilian", "-var platen curved", "flat or jaw",
                     platen="curved", data=data)

    def test_valid_values_pass_the_guards(self):
        # valid bond/material: the deck gets past the guards to the data-file check
        code, out = run_deck("calibration/in.compression", self.work, bond="softening",
                             material="M02", data=os.path.join(self.work, "nodata", "x"))
        self.assertNotEqual(code, 0)
        self.assertIn("x.data not found", out)


if __name__ == "__main__":
    unittest.main()
