"""Resumable beam runs (issue 15, item 6): examples/beam/in.beam -var restart_every K writes a
checkpoint every K steps (examples/common/resume.lmp), -var resume 1 continues from the last
one; tools/run_beam.py --restart-every K / --resume.

Stated behaviour: a run stopped after a checkpoint (by a step cap past it, or killed with
SIGKILL while it runs) and resumed ends with the same outputs as the uninterrupted run with
the same restart_every, bit for bit: every curve.txt row, events.txt, dumps.txt, the
snapshots and results.txt (all but the wall time), on 1 rank and on 2 ranks.  (The
checkpoint's set-up after write_restart is part of both runs; see doc/examples.md,
"Resumable runs".)  The resumed run takes its options from the checkpoint; an option that
changes the dynamics given differently, a missing checkpoint and a restart_every that is
not a multiple of ncheck are refused.

The small beam of test_examples.NotchedBeam (50 mm deep, radii 1-2 mm, about 1100 disks,
platen 0.05 m/s); about 45 s on 2 cores.
"""
import os
import signal
import subprocess
import sys
import time

import cdemtest as ct
from cdem.post import lammps_io
from test_examples import results, run_deck, small_notched_beam

from cdem import beam as run_beam  # noqa: E402  (the library of tools/run_beam.py)

K = 2000     # steps between checkpoints (ncheck 500)


def rows(out):
    """curve.txt data rows as text (the comment lines, e.g. the resumed run's, left out)."""
    with open(os.path.join(out, "curve.txt")) as fh:
        return [l for l in fh.read().splitlines() if l.strip() and not l.startswith("#")]


def read(out, name):
    with open(os.path.join(out, name), "rb") as fh:
        return fh.read()


def snapshots(out):
    return sorted(f for f in os.listdir(out) if f.startswith(("atoms.", "bonds.")))


def assert_same_outputs(tc, ref, out):
    """Same outputs, bit for bit (curve rows, events, dumps, snapshots, results but the wall
    time); returns the results of ref."""
    a, b = rows(ref), rows(out)
    tc.assertEqual(len(a), len(b))
    tc.assertEqual(a, b)
    for name in ("events.txt", "dumps.txt"):
        tc.assertTrue(read(ref, name) == read(out, name), name)
    tc.assertEqual(snapshots(ref), snapshots(out))
    for f in snapshots(ref):
        tc.assertTrue(read(ref, f) == read(out, f), f)
    ra, rb = results(ref), results(out)
    ra.pop("wall_s"), rb.pop("wall_s")
    tc.assertEqual(ra, rb)
    return ra


def ck_step(out):
    path = os.path.join(out, "checkpoint.state")
    if not os.path.exists(path):
        return -1
    return int(float(run_beam.read_state(path).get("ck_step", -1)))


class Resume(ct.LammpsTestCase):
    @classmethod
    def setUpClass(cls):
        cls.data = small_notched_beam("beam_resume")

    def beam(self, out, np_=1, **v):
        return run_deck("beam/in.beam", self.work, np_=np_, data=self.data, outdir=out,
                        vplaten=0.05, **v)

    def assertSameRun(self, ref, out, resumed_at):
        ra = assert_same_outputs(self, ref, out)
        # the resumed part holds the peak and the failures
        self.assertGreater(ra["n_tension"], 0)
        self.assertGreater(ra["step_peak"], resumed_at)

    def test_one_rank_stopped_past_a_checkpoint(self):
        ref, out = os.path.join(self.work, "ref"), os.path.join(self.work, "run")
        self.beam(ref, restart_every=K)
        self.assertIn("force_below", results(ref)["stop_reason"])
        # stopped 1000 steps after the checkpoint of step 8000: its final snapshot, rows,
        # events and results must go
        self.beam(out, restart_every=K, maxsteps=9000)
        self.assertEqual(ck_step(out), 8000)
        self.assertIn("step_cap", results(out)["stop_reason"])
        self.assertIn("9000 ", rows(out)[-1][:5])
        log = self.beam(out, resume=1, maxsteps=1000000000)
        self.assertIn("resuming", log)
        self.assertIn("force_below", results(out)["stop_reason"])
        with open(os.path.join(out, "curve.txt")) as fh:
            self.assertEqual(fh.read().count("# resumed"), 1)
        self.assertSameRun(ref, out, 8000)
        # restart files alternate: both slots exist, the state names the last one
        self.assertTrue(os.path.exists(os.path.join(out, "checkpoint.1.restart")))
        self.assertTrue(os.path.exists(os.path.join(out, "checkpoint.2.restart")))

    def test_paused_by_wall_limit(self):
        # -var wall_limit S: the run pauses at its first checkpoint after S s (here the
        # first one), exits normally without results.txt, and resumes as uninterrupted
        ref, out = os.path.join(self.work, "ref_wl"), os.path.join(self.work, "run_wl")
        self.beam(ref, restart_every=K)
        log = self.beam(out, restart_every=K, wall_limit=1e-6)
        self.assertIn("concrete-dem tpb: paused at step %d (its checkpoint)" % K, log)
        self.assertEqual(ck_step(out), K)
        self.assertFalse(os.path.exists(os.path.join(out, "results.txt")))
        self.beam(out, resume=1)
        self.assertSameRun(ref, out, K)
        # refused without checkpoints
        deck = "include %s\n" % os.path.join(ct.ROOT, "examples", "beam", "in.beam")
        err = ct.run(deck, self.work, expect_error=True,
                     variables={"root": ct.ROOT, "data": self.data, "wall_limit": 3600,
                                "outdir": os.path.join(self.work, "none")})
        self.assertIn("wall_limit 3600", err)

    def assertResumesAsUninterrupted(self, v, caps, in_log):
        """A run of the beam at vplaten 0.01 with the variables v, stopped at each step cap
        of caps (cap, checkpoint step) and resumed, gives the uninterrupted run's curve rows
        and results (in_log: what the uninterrupted log must show)."""
        ref = os.path.join(self.work, "ref")
        log = run_deck("beam/in.beam", self.work, data=self.data, outdir=ref, vplaten=0.01, **v)
        self.assertIn(in_log, log)
        self.assertIn("force_below", results(ref)["stop_reason"])
        for cap, ck in caps:
            out = os.path.join(self.work, "run%d" % cap)
            run_deck("beam/in.beam", self.work, data=self.data, outdir=out, vplaten=0.01,
                     maxsteps=cap, **v)
            self.assertEqual(ck_step(out), ck)
            run_deck("beam/in.beam", self.work, data=self.data, outdir=out, vplaten=0.01,
                     resume=1, maxsteps=1000000000, **v)
            self.assertEqual(rows(ref), rows(out), "resumed at %d" % ck)
            ra, rb = results(ref), results(out)
            ra.pop("wall_s"), rb.pop("wall_s")
            self.assertEqual(ra, rb)

    def test_adaptive_rate_before_and_after_its_switch(self):
        # -var rate adaptive switches at step 4500 here (force 0.5 x P_exp): a checkpoint
        # before the switch must carry the stiffness ring of the last checks, one after it
        # the switch state (time, displacement, velocity), else the resumed platen jumps
        self.assertResumesAsUninterrupted(dict(restart_every=K, rate="adaptive"),
                                          ((3500, 2000), (9000, 8000)), "adaptive rate: switch")

    def test_servo_rate_before_and_after_its_first_slow_down(self):
        # -var rate servo slows down at step 5500 here: a checkpoint after it must carry the
        # velocity profile (anchor time, displacement, velocities) and the utilization of the
        # last check, else the resumed platen jumps or decides differently
        self.assertResumesAsUninterrupted(dict(restart_every=K, rate="servo"),
                                          ((3500, 2000), (9000, 8000)), "servo rate: utilization")

    def test_two_ranks_killed_and_resumed_by_run_beam(self):
        ref, out = os.path.join(self.work, "ref"), os.path.join(self.work, "run")
        v = {"maxsteps": 11000}    # past the peak (about step 10500); kept by the checkpoint
        run_beam.run(self.data, ref, vplaten=0.05, np_=2, variables=v, echo=False,
                     restart_every=K)
        cmd = [sys.executable, os.path.join(ct.ROOT, "tools", "run_beam.py"), "--data",
               self.data, "--out", out, "--vplaten", "0.05", "--np", "2", "--restart-every",
               str(K), "--no-post", "--quiet"]
        p = subprocess.Popen(cmd + ["--var", "maxsteps", "11000"], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                             start_new_session=True)
        try:
            t0 = time.time()
            while ck_step(out) < 4000 and p.poll() is None and time.time() - t0 < 300:
                time.sleep(0.05)
        finally:
            os.killpg(p.pid, signal.SIGKILL)
            p.wait()
        killed_at = ck_step(out)
        self.assertGreaterEqual(killed_at, 4000)
        self.assertLess(killed_at, 10000, "the run was not killed mid-way")
        self.assertFalse(os.path.exists(os.path.join(out, "results.txt")))
        # the same command plus --resume (maxsteps comes from the checkpoint)
        subprocess.run(cmd + ["--resume"], check=True, stdout=subprocess.DEVNULL)
        self.assertTrue(os.path.exists(os.path.join(out, "log.lammps.1")))
        self.assertEqual(results(out)["nprocs"], 2)
        self.assertIn("step_cap_11000", results(out)["stop_reason"])
        self.assertSameRun(ref, out, killed_at)
        c = lammps_io.read_columns(os.path.join(out, "curve.txt"))
        self.assertEqual(int(c["step"][-1]), 11000)

    def test_refused(self):
        out = os.path.join(self.work, "run")
        self.beam(out, restart_every=500, maxsteps=1200, dumps=0)
        self.assertEqual(ck_step(out), 1000)
        err = ct.run("include %s\n" % os.path.join(ct.ROOT, "examples", "beam", "in.beam"),
                     self.work, expect_error=True,
                     variables={"root": ct.ROOT, "outdir": out, "resume": 1, "vplaten": 0.1})
        self.assertIn("differ from the checkpoint", err)
        err = ct.run("include %s\n" % os.path.join(ct.ROOT, "examples", "beam", "in.beam"),
                     self.work, expect_error=True,
                     variables={"root": ct.ROOT, "outdir": os.path.join(self.work, "none"),
                                "resume": 1})
        self.assertIn("checkpoint.state", err)
        err = ct.run("include %s\n" % os.path.join(ct.ROOT, "examples", "beam", "in.beam"),
                     self.work, expect_error=True,
                     variables={"root": ct.ROOT, "data": self.data, "restart_every": 300,
                                "outdir": os.path.join(self.work, "bad")})
        self.assertIn("restart_every 300", err)


if __name__ == "__main__":
    import unittest
    unittest.main()
