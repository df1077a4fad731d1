"""Resumable compression, direct-tension and Brazilian runs: the calibration decks with
-var restart_every K write a checkpoint every K steps (examples/common/uni_resume.lmp),
the same deck with -var resume 1 -var outdir OUT continues from the last one.

Stated behaviour (as for the beam, test_resume): a run stopped after a checkpoint and
resumed ends with the same outputs as the uninterrupted run with the same restart_every,
bit for bit: every curve.txt row, events.txt, dumps.txt, the snapshots and results.txt
(all but the wall time), here on 1 rank (compression, before and after the peak;
Brazilian between curved jaws; the 3D cube) and on 2 ranks (direct tension, whose plates are moved by
fix move).  What the resumed run must not redo: the platen placement (it would put the
platens on the deformed specimen), the gauges' groups and initial lengths, the load
clock's origin.  A fresh run without restart_every is not changed by any of this.
Refused: an option that changes the dynamics given differently, a beam checkpoint, a
resume without -var outdir.

The small specimens of test_examples.CalibrationDecks; about 30 s on 2 cores.
"""
import os

import cdemtest as ct
from test_examples import Specimens, generate, results, run_deck, small_cube
from test_resume import assert_same_outputs, ck_step, rows

ROOT = ct.ROOT


class ResumeUniaxial(ct.LammpsTestCase):
    @classmethod
    def setUpClass(cls):
        b = Specimens.make()
        cls.cube = small_cube("cube_resume")
        cls.tension = generate(os.path.join(b, "tension_resume"), "tension", "--width", "0.03",
                               "--height", "0.09", "--material", "modified_mortar",
                               "--rmin", "1e-3", "--rmax", "2e-3")
        cls.disc = generate(os.path.join(b, "disc_resume"), "disc", "--diameter", "0.04",
                            "--material", "C10", "--rmin", "1e-3", "--rmax", "2e-3")

    def assertSameRun(self, ref, out):
        with open(os.path.join(out, "curve.txt")) as fh:
            self.assertEqual(fh.read().count("# resumed"), 1)
        ra = assert_same_outputs(self, ref, out)
        self.assertGreater(ra["n_tension"] + ra["n_shear"], 0)
        return ra

    def stop_and_resume(self, deck, cap, ck, np_=1, **v):
        """The deck run to its end (ref) and stopped at step cap (run), resumed from the
        checkpoint of step ck; returns (ref, run, results of ref)."""
        ref, out = os.path.join(self.work, "ref"), os.path.join(self.work, "run")
        run_deck(deck, self.work, np_=np_, outdir=ref, **v)
        self.assertIn("force_below", results(ref)["stop_reason"])
        run_deck(deck, self.work, np_=np_, outdir=out, maxsteps=cap, **v)
        self.assertEqual(ck_step(out), ck)
        self.assertIn("step_cap", results(out)["stop_reason"])
        # only outdir, resume and the step cap: the options come from the checkpoint
        log = run_deck(deck, self.work, np_=np_, outdir=out, resume=1, maxsteps=1000000000)
        self.assertIn("resuming %s at step %d" % (out, ck), log)
        return ref, out, self.assertSameRun(ref, out)

    def test_compression_before_and_after_the_peak(self):
        v = dict(data=self.cube, specimen="cube20", vplaten=0.1, restart_every=2000)
        # the peak is near step 6500: resumed before it (4000) ...
        ref, out, r = self.stop_and_resume("calibration/in.compression", 5000, 4000, **v)
        self.assertGreater(r["step_peak"], 4000)
        for k in ("strength", "E", "poisson"):
            self.assertGreater(r[k], 0)
        # ... and after it (8000: the peak's snapshot is a pending candidate no longer)
        ref2, out2, r2 = self.stop_and_resume("calibration/in.compression", 9000, 8000, **v)
        self.assertLess(r2["step_peak"], 8000)
        # both slots were written and alternate
        self.assertTrue(os.path.exists(os.path.join(out2, "checkpoint.1.restart")))
        self.assertTrue(os.path.exists(os.path.join(out2, "checkpoint.2.restart")))

    def test_tension_two_ranks(self):
        # peak near step 2500; resumed at 2000
        ref, out, r = self.stop_and_resume("calibration/in.tension", 2200, 2000, np_=2,
                                           data=self.tension, vplaten=0.05, restart_every=500)
        self.assertEqual(r["nprocs"], 2)
        self.assertGreater(r["step_peak"], 2000)

    def test_brazilian_jaws(self):
        # the jaws' centres come from the fitted disc radius R_fit of the checkpoint
        ref, out, r = self.stop_and_resume("calibration/in.brazilian", 8500, 8000,
                                           data=self.disc, vplaten=0.1, platen="jaw",
                                           restart_every=2000)
        self.assertGreater(r["step_peak"], 8000)

    def test_compression_3d(self):
        # the 3D deck: the lateral gauges of both directions (groups gft, gbk; D0) too
        import test_3d
        data = test_3d.generate(os.path.join(Specimens.make(), "cube3d_resume"), "--phi", "0.55",
                                "--width", "0.02", "--height", "0.02", "--b", "0.02",
                                "--rmin", "1.5e-3", "--rmax", "2.25e-3", "--seed", "3")
        ref, out = os.path.join(self.work, "ref3"), os.path.join(self.work, "run3")
        v = dict(data=data, vplaten=0.1, restart_every=1000)
        run_deck("calibration/in.compression3d", self.work, outdir=ref, **v)
        run_deck("calibration/in.compression3d", self.work, outdir=out, maxsteps=3500, **v)
        self.assertEqual(ck_step(out), 3000)
        run_deck("calibration/in.compression3d", self.work, outdir=out, resume=1,
                 maxsteps=1000000000)
        self.assertSameRun(ref, out)
        self.assertEqual(len(rows(ref)[-1].split()), 11)      # ... lat_x lat_z

    def test_paused_by_wall_limit(self):
        # -var wall_limit S pauses at the first checkpoint after S s of this process (here
        # the first, step 2000) without results.txt; resumed, the run is the uninterrupted one
        v = dict(data=self.cube, specimen="cube20", vplaten=0.1, restart_every=2000)
        ref, out = os.path.join(self.work, "ref_wl"), os.path.join(self.work, "run_wl")
        run_deck("calibration/in.compression", self.work, outdir=ref, **v)
        log = run_deck("calibration/in.compression", self.work, outdir=out, wall_limit=1e-6,
                       **v)
        self.assertIn("paused at step 2000 (its checkpoint)", log)
        self.assertEqual(ck_step(out), 2000)
        self.assertFalse(os.path.exists(os.path.join(out, "results.txt")))
        run_deck("calibration/in.compression", self.work, outdir=out, resume=1)
        self.assertSameRun(ref, out)
        deck = "include %s\n" % os.path.join(ROOT, "examples", "calibration", "in.compression")
        err = ct.run(deck, self.work, expect_error=True,
                     variables={"root": ROOT, "data": self.cube, "wall_limit": 3600,
                                "outdir": os.path.join(self.work, "none")})
        self.assertIn("wall_limit 3600", err)

    def test_a_fresh_run_is_not_changed(self):
        # without restart_every the run has no extra set-up: the same rows as a run whose
        # checkpoints are never reached (restart_every beyond the end)
        a, b = os.path.join(self.work, "a"), os.path.join(self.work, "b")
        v = dict(data=self.cube, specimen="cube20", vplaten=0.1, dumps=0)
        run_deck("calibration/in.compression", self.work, outdir=a, **v)
        run_deck("calibration/in.compression", self.work, outdir=b, restart_every=1000000, **v)
        self.assertEqual(rows(a), rows(b))
        self.assertFalse(os.path.exists(os.path.join(a, "checkpoint.state")))

    def test_refused(self):
        out = os.path.join(self.work, "run")
        run_deck("calibration/in.compression", self.work, data=self.cube, specimen="cube20",
                 outdir=out, vplaten=0.1, restart_every=1000, maxsteps=1500, dumps=0)
        self.assertEqual(ck_step(out), 1000)
        deck = "include %s\n" % os.path.join(ROOT, "examples", "calibration", "in.compression")
        err = ct.run(deck, self.work, expect_error=True,
                     variables={"root": ROOT, "outdir": out, "resume": 1, "vplaten": 0.2})
        self.assertIn("differ from the checkpoint", err)
        self.assertIn("vplaten 0.1", err)
        err = ct.run(deck, self.work, expect_error=True, variables={"root": ROOT, "resume": 1})
        self.assertIn("needs -var outdir", err)
        err = ct.run(deck, self.work, expect_error=True,
                     variables={"root": ROOT, "resume": 1,
                                "outdir": os.path.join(self.work, "none")})
        self.assertIn("checkpoint.state", err)
        err = ct.run(deck, self.work, expect_error=True,
                     variables={"root": ROOT, "data": self.cube, "restart_every": 300,
                                "outdir": os.path.join(self.work, "bad")})
        self.assertIn("restart_every 300", err)
        # a beam's checkpoint is not a compression test's
        beam = os.path.join(self.work, "beamck")
        os.makedirs(beam, exist_ok=True)
        with open(os.path.join(beam, "checkpoint.state"), "w") as fh:
            fh.write("variable ck_step equal 1000\nvariable ck_slot equal 1\n")
        err = ct.run(deck, self.work, expect_error=True,
                     variables={"root": ROOT, "resume": 1, "outdir": beam})
        self.assertIn("three-point-bending checkpoint", err)


if __name__ == "__main__":
    import unittest
    unittest.main()
