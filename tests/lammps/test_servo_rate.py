"""Servo loading rate of three-point bending (-var rate servo, examples/common/tpb.lmp,
tpb_servo.lmp; the bond utilization of bpm/parallel, compute bond/local b8).

Stated behaviour: the platen runs at vfast while the largest bond utilization u is low; it
slows to vplaten once u is expected to reach uslow by the end of a slow-down decided at this
check, at a bond failure or past the peak, and speeds up again once that expected u is below
ufast, with no new failure and not past the peak (checked check by check from the progress
lines).  The velocity moves linearly to its target (a full
swing in tdecel), so the displacement and the velocity are continuous: the platen velocity
stays within [vplaten, vfast] once the start ramp is over and changes by at most
(vfast - vplaten) / tdecel per second.  On the notched beam below the first slow-down
comes from u, before the first bond failure.  The checks' maximum u, the strength-check
ratio of the most loaded bond, lies in [0, 1].  Wrong options and the softening bond (no utilization) stop with an error naming
the value.

The small beam of test_resume (50 mm deep, radii 1-2 mm, about 1100 disks), vplaten
0.01 m/s, vfast 0.05 m/s; about 30 s on one core.
"""
import os
import re

import numpy as np

import cdemtest as ct
from test_examples import results, run_deck, small_notched_beam

VPLATEN, VFAST = 0.01, 0.05


def curve(out):
    c = np.loadtxt(os.path.join(out, "curve.txt"), comments="#")
    return c[:, 0], c[:, 1], c[:, 2], c[:, 3]    # step, time, disp, force


def events(out):
    """times of the bond failures in events.txt (dump local: 9 columns per row)"""
    t = []
    with open(os.path.join(out, "events.txt")) as fh:
        rows = fh.read().split("ITEM: ENTRIES")[1:]
    for block in rows:
        for line in block.splitlines()[1:]:
            p = line.split()
            if len(p) == 9:
                t.append(float(p[0]))
            elif line.startswith("ITEM"):
                break
    return np.array(sorted(t))


class ServoRate(ct.LammpsTestCase):
    @classmethod
    def setUpClass(cls):
        cls.data = small_notched_beam("beam_servo")

    def beam(self, name, **v):
        out = os.path.join(self.work, name)
        log = run_deck("beam/in.beam", self.work, data=self.data, outdir=out, vplaten=VPLATEN,
                       dumps=0, **v)
        return out, log

    def test_speed_follows_the_bond_utilization(self):
        out, log = self.beam("servo", rate="servo", vfast=VFAST)
        self.assertIn("force_below", results(out)["stop_reason"])
        sw = {int(m.group(2)): (m.group(1), float(m.group(3)), float(m.group(4)))
              for m in re.finditer(r"servo rate: (\S+) at step (\d+) \(force \S+ N\): platen "
                                   r"(\S+) -> (\S+) m/s", log)}
        self.assertGreaterEqual(len(sw), 1)
        first = min(sw)
        self.assertTrue(sw[first][0].startswith("utilization_"), "the first slow-down comes from u")
        self.assertEqual(sw[first][2], VPLATEN)
        # the rule, check by check: (u, expected u, platen velocity) of every progress line
        checks = [(int(m.group(1)), float(m.group(2)), float(m.group(3)), float(m.group(4)))
                  for m in re.finditer(r"^progress: step (\d+) .* servo u (\S+) expected (\S+) "
                                       r"platen (\S+) m/s", log, re.M)]
        self.assertGreater(len(checks), 10)
        target = VFAST
        past_peak = False
        for step, u, uexp, vnow in checks:
            self.assertGreaterEqual(u, 0.0)
            self.assertLess(u, 1.0 + 1e-9)
            if step in sw:
                self.assertNotEqual(sw[step][2], target, "a switch changes the target")
                target = sw[step][2]
            if "past_the_peak" in sw.get(step, ("",))[0]:
                past_peak = True
            if uexp >= 0.85:
                self.assertEqual(target, VPLATEN, "slow once u is expected to reach uslow (step %d)" % step)
            if target == VFAST and step in sw:
                self.assertLess(uexp, 0.75)
                self.assertFalse(past_peak)
        step, t, d, f = curve(out)
        v = np.diff(d) / np.diff(t)
        tm = 0.5 * (t[1:] + t[:-1])
        with open(os.path.join(out, "meta.txt")) as fh:
            meta = dict(l.split(None, 1) for l in fh if not l.startswith("#"))
        tdecel = float(meta["tdecel"])
        tramp_end = step[1:] > 2 * first / 3
        # (velocities from disp differences printed to 10 digits: 1e-5 relative)
        self.assertTrue(np.all(v[tramp_end] >= VPLATEN * (1 - 1e-5)) and np.all(v <= VFAST * (1 + 1e-5)),
                        "velocity within [vplaten, vfast]")
        self.assertTrue(np.all(np.abs(np.diff(d)) <= VFAST * np.diff(t) * (1 + 1e-6)), "continuous")
        acc = np.abs(np.diff(v)) / np.diff(tm)
        self.assertLessEqual(acc[tramp_end[1:]].max(), (VFAST - VPLATEN) / tdecel * (1 + 1e-3),
                             "acceleration bounded by (vfast - vplaten) / tdecel")
        self.assertTrue(np.any(np.abs(v / VPLATEN - 1) < 1e-5), "reaches vplaten")
        # the slow-down comes before the first bond failure
        ev = events(out)
        self.assertGreater(len(ev), 0)
        self.assertGreater(ev[0], t[np.searchsorted(step, first)], "first failure after the slow-down began")

    def test_bad_values_refused(self):
        for kw, word in ((dict(rate="servo", ufast=0.9), "ufast (0.9) < uslow (0.85)"),
                         (dict(rate="servo", uslow=1.5), "uslow (1.5)"),
                         (dict(rate="servo", vfast=0.001), "vfast (0.001)"),
                         (dict(rate="servo", bond="softening", material="softening_C10"), "bond softening")):
            with self.assertRaises(ct.LammpsError) as e:
                self.beam("bad", maxsteps=10, **kw)
            self.assertIn(word, str(e.exception))


if __name__ == "__main__":
    import unittest
    unittest.main()
