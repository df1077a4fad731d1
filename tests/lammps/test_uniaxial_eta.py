"""The compression deck's progress-line ETA (examples/common/uni_check.lmp, uni_eta.lmp).

Before the peak, once the force exceeds F_arm, the estimate expects the run to stop at the
platen travel eta_dendf x max(F_exp, F) / K (K = F / disp, the secant so far; at most dmax),
F_exp = eta_sigma W b, and counts the steps to it from the platens' motion (uniform
acceleration over tramp, then 2 vplaten of approach).  Stated behaviour, on a 20 mm M02
cube (radii 0.5-1 mm) loaded elastically to a small dmax (no bond fails):
- with an expected strength far above what dmax reaches, the end is the displacement cap,
  reached at a step the deck knows exactly (the start ramp included): every "(estimate)"
  line names the final step to within one check interval;
- with eta_dendf 1 and the expected peak force set to the force of the first run's last
  estimate, the expected end is that check's travel: at that check the estimate names
  its own step (to 2 steps: the printed force is rounded), and before it a later step,
  within 30 % (the cube stiffens as the platens seat: the secant from zero is softer
  than the tangent, 28 % at the first estimate);
- eta_sigma 0 gives the bound only; a negative eta_sigma or eta_dendf is refused, naming it.
About 15 s on one core.
"""
import os
import re

import cdemtest as ct
from test_examples import run_deck, small_cube

NCHECK = 200
DMAX = 1.5e-5      # platen approach (m): a gauge strain of ~7e-4, about 1/4 of the peak's


class CompressionEta(ct.LammpsTestCase):
    @classmethod
    def setUpClass(cls):
        cls.cube = small_cube("cube_eta")

    def run_cube(self, name, **v):
        out = os.path.join(self.work, name)
        log = run_deck("calibration/in.compression", self.work, data=self.cube,
                       specimen="cube20", material="M02", dumps=0, outdir=out,
                       ncheck=NCHECK, **dict(dict(dmax=DMAX), **v))
        stop = re.search(r"concrete-dem \S+: stopped \((\S+)\) at step (\d+)", log)
        self.assertIsNotNone(stop, name)
        lines = re.findall(r"^progress: step (\d+) disp (\S+) mm force (\S+) N .* ETA (-?\d+) s "
                           r"\((\S+)\) end_step (-?\d+)", log, re.M)
        return stop.group(1), int(stop.group(2)), lines

    def test_estimate_names_the_last_step(self):
        reason, last, lines = self.run_cube("cap", eta_sigma=1e9)
        self.assertIn("displacement_cap", reason)
        est = [(int(s), float(d), float(f), int(n)) for s, d, f, _, note, n in lines
               if note == "estimate"]
        self.assertGreaterEqual(len(est), 3, "estimates before the cap")
        for _, _, _, n in est:
            self.assertLessEqual(abs(n - last), NCHECK, "expected end step")
        # the secant: expect the end at the travel of the last check of this run
        s1, d1, f1, _ = est[-1]
        sigma = f1 / 0.02                # F_exp = F_last, W b = 0.02 x 1 m
        _, _, lines2 = self.run_cube("secant", eta_sigma=sigma, eta_dendf=1, dmax=2 * DMAX,
                                     maxsteps=last)
        est2 = {int(s): int(n) for s, d, f, _, note, n in lines2 if note == "estimate"}
        self.assertGreaterEqual(len(est2), 3)
        # the same loading as the first run to step s1 (dmax moves only the platen band,
        # whose forces are exact): at s1 the secant travel is that check's own
        self.assertIn(s1, est2)
        self.assertLessEqual(abs(est2[s1] - s1), 2, "end step at the expected travel")
        # before it, the secant of the cube's start (platens seating) is softer: the
        # estimate lies beyond s1, and within 30 % of it from the first estimate on
        for s, n in est2.items():
            if s < s1:
                self.assertGreater(n, s1 - 2)
                self.assertLess((n - s1) / s1, 0.3, "estimate at step %d: %d vs %d" % (s, n, s1))
        # no estimate without an expected strength: the bound
        _, _, lines0 = self.run_cube("none", eta_sigma=0, maxsteps=4 * NCHECK)
        self.assertTrue(lines0)
        self.assertTrue(all(note == "to_dmax" for *_, note, _ in lines0))

    def test_bad_values_refused(self):
        deck = "include %s\n" % os.path.join(ct.ROOT, "examples", "calibration", "in.compression")
        for k, val in (("eta_sigma", "-1"), ("eta_dendf", "0")):
            err = ct.run(deck, self.work, expect_error=True,
                         variables={"root": ct.ROOT, "data": self.cube, "maxsteps": 10,
                                    "outdir": os.path.join(self.work, "bad"), k: val})
            self.assertIn("%s %s" % (k, val), err)


if __name__ == "__main__":
    import unittest
    unittest.main()
