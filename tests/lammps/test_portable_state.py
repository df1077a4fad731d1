"""Portable bond state (issue 15, item 4): fix bpm/history/data writes the bond
history into write_data's data file (comment lines) and sets it back after
read_data, so that `run N; write_data; (new lmp) read_data; run N` equals
`run 2N`: positions to round-off, the same failure events after the restart
point, for both bond styles, 1 and 2 ranks (writing and reading).  Without the
history the continuation is visibly different (the test is sensitive to it).
Clear errors for a mismatched history layout, bond style or a missing bond."""
import os
import re
import unittest

import numpy as np

import cdemtest as ct
import specimens as sp

THERMO = "thermo_style custom step ke c_sumnb c_fail[1] c_fail[2] c_fail[4]\nthermo 50\n"
HEAD = ("units si\ndimension 2\nboundary f f p\nnewton on off\natom_style bpm/sphere\n"
        "atom_modify map array\ncomm_modify vel yes\n")
DUMP = ("write_dump all custom final.txt id x y vx vy omegaz modify format float %.17g\n")
EVENTS = "dump ev all local 1 events.txt f_ev[1] f_ev[2] f_ev[3] f_ev[7]\n"


class PortableState:
    style = None
    extra = ""
    newton_bond = "off"
    breaks = True  # bonds break before and after the restart point
    v = None       # pulling speed (m/s)
    steps = None   # steps before / after write_data; bonds break in both parts

    def deck(self):
        # no contact forces: the contact history of pair granular is not in data files
        head, load = sp.pull(self.style, nx=6, ny=8, v=self.v, style_extra=self.extra,
                             pair=False, newton_bond=self.newton_bond)
        return head, load

    def second(self, head, load, data, fix=True, np_=1):
        """A new lmp: read_data, the same styles again, the history set back, N steps."""
        lines = head.splitlines()
        keep = [l for l in lines if l.startswith(("pair_", "special_bonds", "bond_"))]
        rest = [l for l in lines
                if l.startswith(("variable", "region bot", "region tp", "group", "compute"))]
        dt = re.search(r"^timestep (\S+)", load, re.M).group(1)
        deck = (HEAD.replace("newton on off", "newton on " + self.newton_bond)
                + f"read_data {data}\n" + "\n".join(keep) + "\n"
                + (f"fix hist all bpm/history/data read {data}\n" if fix else "")
                + f"timestep {dt}\nreset_timestep {self.steps[0]}\n"
                + "\n".join(rest) + "\n"
                + "\n".join(l for l in load.splitlines() if not l.startswith("velocity"))
                + "\n" + EVENTS + THERMO + f"run {self.steps[1]}\n" + DUMP)
        return deck

    def final(self, d):
        dump = ct.read_dump_local(os.path.join(d, "final.txt"))
        order = np.argsort(dump["id"])
        dump = {k: v[order] for k, v in dump.items()}
        ev = ct.read_dump_local(os.path.join(d, "events.txt"))
        return dump, ev

    def events_after(self, ev, t0):
        if not ev:
            return np.zeros((0, 4))
        rows = np.column_stack([ev["f_ev[1]"], ev["f_ev[2]"], ev["f_ev[3]"], ev["f_ev[7]"]])
        rows = rows[rows[:, 0] > t0 * (1 + 1e-12)]
        return rows[np.lexsort((rows[:, 2], rows[:, 1], rows[:, 0]))]

    def test_data_file_continuation(self):
        head, load = self.deck()
        n1, n2 = self.steps
        dt = float(re.search(r"^timestep (\S+)", load, re.M).group(1))
        fix = "fix hist all bpm/history/data\n"
        a = os.path.join(self.work, "a")
        ct.run(head + load + fix + EVENTS + THERMO + f"run {n1 + n2}\n" + DUMP, a)
        da, eva = self.final(a)
        ref_events = self.events_after(eva, n1 * dt)
        extent = max(np.ptp(da["x"]), np.ptp(da["y"]))
        if self.breaks:
            self.assertGreater(len(ref_events), 0, "no bond broke after the restart point")
            self.assertLess(len(ref_events), len(eva["f_ev[1]"]), "no bond broke before it")

        for np_ in (1, 2):
            b = os.path.join(self.work, "b%d" % np_)
            ct.run(head + load + fix + THERMO + f"run {n1}\nwrite_data mid.data nocoeff\n", b,
                   np_=np_)
            with open(os.path.join(b, "mid.data")) as f:
                text = f.read()
            nbonds = int(re.search(r"^(\d+) bonds", text, re.M).group(1))
            m = re.search(r"^# BPM Bond History: bond_style (\S+) nhistory (\d+) bonds (\d+)$",
                          text, re.M)
            self.assertIsNotNone(m)
            self.assertEqual((m.group(1), int(m.group(3))), (self.style, nbonds))
            self.assertEqual(len(re.findall(r"^#H ", text, re.M)), nbonds)
            log = ct.run(self.second(head, load, "mid.data"), b, np_=np_)
            self.assertIn("Fix bpm/history/data: history of %d bonds" % nbonds, log)
            self.assertNotIn("WARNING: Bond style", log)    # no bond took a new reference
            db, evb = self.final(b)
            np.testing.assert_array_equal(da["id"], db["id"])
            for c in ("x", "y"):
                np.testing.assert_allclose(db[c], da[c], rtol=0, atol=1e-12 * extent,
                                           err_msg="np %d" % np_)
            vmax = max(np.abs(da["vx"]).max(), np.abs(da["vy"]).max())
            for c in ("vx", "vy"):
                np.testing.assert_allclose(db[c], da[c], rtol=0, atol=1e-9 * vmax)
            np.testing.assert_allclose(db["omegaz"], da["omegaz"], rtol=0,
                                       atol=1e-9 * np.abs(da["omegaz"]).max())
            got = self.events_after(evb, n1 * dt)
            self.assertEqual(len(got), len(ref_events), "np %d" % np_)
            np.testing.assert_array_equal(got[:, 1:], ref_events[:, 1:])
            np.testing.assert_allclose(got[:, 0], ref_events[:, 0], rtol=1e-12)

        # without the history every bond starts from its current geometry: not the same run
        c = os.path.join(self.work, "b1")
        ct.run(self.second(head, load, "mid.data", fix=False), c)
        dc, _ = self.final(c)
        self.assertGreater(np.abs(dc["y"] - da["y"]).max(), 1e-6 * extent)


class PortableParallel(PortableState, ct.LammpsTestCase):
    style = "bpm/parallel"
    v, steps = 2.0, (150, 150)


class PortableSoftening(PortableState, ct.LammpsTestCase):
    style = "bpm/softening"
    extra = "dtol 1e-3"
    v, steps = 1.0, (680, 120)


class PortableNewtonBond(PortableState, ct.LammpsTestCase):
    """newton_bond on (break no, overlay/pair yes): each bond is stored on one atom only."""
    style = "bpm/parallel"
    extra = "break no"
    newton_bond = "on"
    breaks = False
    v, steps = 0.1, (100, 100)


class PortableErrors(ct.LammpsTestCase):
    """A history that does not fit the data file or the build stops with a clear error."""

    def test_errors(self):
        head = sp.lattice("bpm/parallel", nx=3, ny=3, pair=False)
        ct.run(head + "fix hist all bpm/history/data\ntimestep 1e-8\nfix 1 all nve/sphere disc\n"
               "run 5\nwrite_data w.data nocoeff\n", self.work)
        with open(os.path.join(self.work, "w.data")) as f:
            text = f.read()
        bond_lines = [l for l in head.splitlines() if l.startswith(("pair_", "special_bonds"))]

        def read(data, style_lines, name):
            with open(os.path.join(self.work, name), "w") as f:
                f.write(data)
            deck = (HEAD + f"read_data ../{name}\n" + "\n".join(bond_lines + style_lines)
                    + f"\nfix hist all bpm/history/data read ../{name}\n")
            return ct.run(deck, os.path.join(self.work, name + ".d"), expect_error=True)

        par = [l for l in head.splitlines() if l.startswith("bond_")]
        # another history size (a build with another layout)
        err = read(re.sub(r"nhistory (\d+)", "nhistory 12", text), par, "n.data")
        self.assertIn("has 12 values per bond", err)
        # written by another bond style
        soft = sp.lattice("bpm/softening", nx=3, ny=3, pair=False).splitlines()
        err = read(text, [l for l in soft if l.startswith("bond_")], "s.data")
        self.assertIn("written by bond_style bpm/parallel, the bond style now is bpm/softening",
                      err)
        # a bond without its line: named
        lines = text.splitlines(keepends=True)
        k = next(i for i, l in enumerate(lines) if l.startswith("#H "))
        t1, t2 = lines[k].split()[1:3]
        nb = int(re.search(r"bonds (\d+)$", text, re.M).group(1))
        cut = "".join(lines[:k] + lines[k + 1:]).replace("bonds %d\n" % nb, "bonds %d\n" % (nb - 1))
        err = read(cut, par, "m.data")
        self.assertRegex(err, r"bond (%s-%s|%s-%s) of the data file has no line" % (t1, t2, t2, t1))
        # a line for a bond the data file does not have
        extra = lines[k].replace("#H %s %s" % (t1, t2), "#H 1 %d" % 10 ** 6)
        more = ("".join(lines[:k] + [extra] + lines[k:])
                .replace("bonds %d\n" % nb, "bonds %d\n" % (nb + 1)))
        err = read(more, par, "x.data")
        self.assertIn("bond 1-%d" % 10 ** 6, err)


if __name__ == "__main__":
    unittest.main()
