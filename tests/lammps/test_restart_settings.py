"""Restart files restore the bond styles' settings and per-type coefficients
(issue 14): a run that writes a restart, then a new lmp process that reads it
WITHOUT bond_style / bond_coeff / special_bonds and continues, ends where one
continuous run ends (positions to round-off, same bonds, same failures),
with the events fix and the damage/atom property restored too."""
import os
import unittest

import numpy as np

import cdemtest as ct
import specimens as sp

THERMO = "thermo_style custom step ke c_sumnb c_fail[1] c_fail[2] c_fail[4]\n"
HEAD = ("units si\ndimension 2\nboundary f f p\nnewton on off\natom_style bpm/sphere\n"
        "atom_modify map array\ncomm_modify vel yes\n")


class RestartSettings:
    style = None
    extra = ""
    # pulling speed (m/s) and steps before / after the restart, chosen so that bonds
    # break in both parts (parallel: steps 0-300, softening at dtol 1e-3: 600-750)
    v = None
    steps = None

    def final(self, d):
        dump = ct.read_dump_local(os.path.join(d, "final.txt"))
        order = np.argsort(dump["id"])
        dump = {k: v[order] for k, v in dump.items()}
        with open(os.path.join(d, "log.lammps")) as f:
            log = f.read()
        rows = ct.thermo_rows(log, 6)    # THERMO
        return dump, rows

    def test_restart_without_bond_commands(self):
        head, load = sp.pull(self.style, nx=6, ny=8, v=self.v, style_extra=self.extra)
        n1, n2 = self.steps
        out = THERMO + "thermo 50\n"
        dump = ("write_dump all custom final.txt id x y vx vy omegaz d_dmg "
                "modify format float %.16g\n")
        a, b = os.path.join(self.work, "a"), os.path.join(self.work, "b")
        ct.run(head + load + out + f"run {n1 + n2}\n" + dump, a)
        self.log1 = ct.run(head + load + out + f"run {n1}\nwrite_restart mid.restart\n", b)
        # second process: only the pair style is given again (not under test here);
        # bond style, coefficients, settings (thickness, events, damage/atom, ...) and
        # special_bonds come from the restart file
        keep = [l for l in head.splitlines() if l.startswith(("pair_style", "pair_coeff"))]
        rest = [l for l in head.splitlines()
                if l.startswith(("variable", "region bot", "region tp", "group", "compute"))]
        self.assertFalse(any(l.startswith("bond_") for l in keep + rest))
        second = (HEAD + "read_restart mid.restart\n" + "\n".join(keep + rest) + "\n"
                  + "\n".join(l for l in load.splitlines() if not l.startswith("velocity"))
                  # the events fix exists right after read_restart: a dump can use it
                  + "\ndump ev all local 1 events2.txt f_ev[1] f_ev[2] f_ev[3] f_ev[7]\n"
                  + out + f"run {n2}\n" + dump)
        log2 = ct.run(second, b, np_=self.np2)
        self.assertIn("restoring bond style %s from restart" % self.style, log2)
        self.assertNotIn("WARNING: Bond style", log2)

        (da, ra), (db, rb) = self.final(a), self.final(b)
        r1 = ct.thermo_rows(self.log1, 6)
        np.testing.assert_array_equal(da["id"], db["id"])
        # same bonds at the end, and the failures of both halves add up to the continuous run's
        self.assertEqual(ra[-1, 2], rb[-1, 2])
        self.assertLess(ra[-1, 2], ra[0, 2], "no bond broke")
        self.assertLess(r1[-1, 2], ra[0, 2], "no bond broke before the restart")
        self.assertLess(rb[-1, 2], rb[0, 2], "no bond broke after the restart")
        # compute bpm/failures counts what this process saw (counters are not in the file)
        np.testing.assert_array_equal(ra[-1, 3:6], r1[-1, 3:6] + rb[-1, 3:6])
        for c in ("x", "y"):
            np.testing.assert_allclose(da[c], db[c], rtol=0, atol=1e-13 * np.abs(da[c]).max())
        vmax = max(np.abs(da["vx"]).max(), np.abs(da["vy"]).max())
        for c in ("vx", "vy"):
            np.testing.assert_allclose(da[c], db[c], rtol=0, atol=1e-9 * vmax)
        np.testing.assert_allclose(da["omegaz"], db["omegaz"], rtol=0,
                                   atol=1e-9 * np.abs(da["omegaz"]).max())
        # damage/atom restored from the file and carried on
        np.testing.assert_allclose(da["d_dmg"], db["d_dmg"], rtol=0, atol=1e-9)
        self.assertGreater(db["d_dmg"].max(), 0.0)
        # failure events after the restart were recorded by the restored events fix
        ev = ct.read_dump_local(os.path.join(b, "events2.txt"))
        broken = np.isin(ev.get("f_ev[7]", np.zeros(0)), (1, 2, 4)).sum()
        self.assertGreater(broken, 0)
        self.assertEqual(broken, rb[-1, 3:6].sum())


class RestartSettingsParallel(RestartSettings, ct.LammpsTestCase):
    style = "bpm/parallel"
    extra = "damage/atom dmg moments no"    # not the defaults: restored from the file
    v, steps = 2.0, (150, 150)
    np2 = 2           # the settings are read on rank 0 and broadcast


class RestartSettingsSoftening(RestartSettings, ct.LammpsTestCase):
    style = "bpm/softening"
    extra = "damage/atom dmg dtol 1e-3"
    v, steps = 1.0, (680, 120)
    np2 = 1


class OlderRestartFile(ct.LammpsTestCase):
    """A restart file without the settings block (as written before the styles stored
    their settings; made here by cutting the block out) is still read: a warning, and
    bond_style / bond_coeff are needed again, as they were then."""

    def test_file_without_settings(self):
        head = sp.lattice("bpm/parallel", nx=4, ny=4)
        ct.run(head + "timestep 1e-8\nfix 1 all nve/sphere disc\nrun 10\nwrite_restart w.restart\n",
               self.work)
        path = os.path.join(self.work, "w.restart")
        with open(path, "rb") as f:
            data = bytearray(f.read())
        k = data.find((0x43444d31).to_bytes(4, "little"))
        self.assertGreater(k, 0)
        # magic version nhistory, "bpm/parallel", the field (flag, fix ID "", types ""),
        # 5 flags, thickness, "ev", "", moments; then per type: 3 setflags, 3 x 9 coefficients
        size = 12 + (4 + 13) + (4 + 5 + 5) + 20 + 8 + (4 + 3) + (4 + 1) + 4 + 3 * 4 + 27 * 8
        # the block is where expected: len("bpm/parallel") + 1 after the three ints
        self.assertEqual(int.from_bytes(data[k + 12:k + 16], "little"), 13)
        del data[k:k + size]
        with open(path, "wb") as f:
            f.write(data)
        bond = [l for l in head.splitlines() if l.startswith(("bond_style", "bond_coeff"))]
        deck = (HEAD + "read_restart ../w.restart\n" + "\n".join(bond) + "\n"
                + "fix 1 all nve/sphere disc\nrun 10\n")
        log = ct.run(deck, os.path.join(self.work, "r"))
        self.assertIn("stores no settings or coefficients of this style (older file)", log)
        err = ct.run(HEAD + "read_restart ../w.restart\nfix 1 all nve/sphere disc\nrun 10\n",
                     os.path.join(self.work, "s"), expect_error=True)
        self.assertIn("Bond coeffs are not set", err)


class RestartAfterMigration(ct.LammpsTestCase):
    """write_restart between runs migrates atoms (comm->exchange) before FixBondHistory
    copies the bond states to them through the bond list of the last neighbour build:
    the bonds of migrated atoms must still be written with their current state.  A
    two-phase lattice on 2 ranks drifts across the rank boundary (x = centre, 0.9 mm)
    while it is sheared, without a neighbour rebuild (skin 3 mm); the shear forces |F_s|
    after read_restart must equal those of the same run dumped at the same step (before
    the fix: the migrated atoms' bonds came back with the shear of the last neighbour
    build, zero, 64 of 793 bonds here), the same run on 1 rank being the reference."""

    def test_bond_state_of_migrated_atoms(self):
        for style in ("bpm/parallel", "bpm/softening"):
            head = sp.lattice(style, nx=24, ny=12, two_phase=True)
            dt = 0.2 * (sp.mass() / 30.1e9) ** 0.5
            col = "b2" if style == "bpm/parallel" else "b3"
            computes = f"compute bl all bond/local {col}\ncompute pl all property/local batom1 batom2\n"
            dump = "write_dump all local {f} c_pl[1] c_pl[2] c_bl modify format float %.17g\n"
            run = head + f"""
neighbor 3e-3 bin
comm_modify vel yes cutoff 8e-3
neigh_modify delay 0 every 1 check yes
timestep {dt}
fix 1 all nve/noforce
variable vx atom 20.0+5.0*(y-0.005)
velocity all set v_vx 0 0 units box
""" + computes + """run 1000
"""
            w = os.path.join(self.work, style.replace("/", "_"))
            log = ct.run(run + "write_restart state.rst\n", os.path.join(w, "a"), np_=2)
            self.assertIn("Neighbor list builds = 0", log)
            # the reference: the same run on 1 rank (no migration), dumped at the same step
            ct.run(run + dump.format(f="direct.txt"), os.path.join(w, "b"), np_=1)
            rst = os.path.join(w, "a", "state.rst")
            ct.run(f"read_restart {rst}\ncomm_modify vel yes cutoff 8e-3\n" + computes + "run 0\n"
                   + dump.format(f="restarted.txt"), os.path.join(w, "a"), np_=2)

            def load(path):
                d = ct.read_dump_local(path)
                k = list(d)
                return {(int(min(a, b)), int(max(a, b))): v for a, b, v in zip(d[k[0]], d[k[1]], d[k[2]])}

            a = load(os.path.join(w, "b", "direct.txt"))
            b = load(os.path.join(w, "a", "restarted.txt"))
            self.assertEqual(set(a), set(b))
            fs = np.array(list(a.values()))
            self.assertGreater(np.sum(fs > 0), len(fs) / 2, "the shear must load most bonds")
            bad = [k for k in a if abs(a[k] - b[k]) > 1e-9 * max(abs(a[k]), 1e-30)]
            self.assertEqual(bad, [], "%s: %d of %d bonds changed by the restart" % (style, len(bad), len(a)))


if __name__ == "__main__":
    unittest.main()
