"""Adaptive loading rate of three-point bending (-var rate adaptive, examples/common/tpb.lmp,
tpb_adaptive.lmp).

Stated behaviour: the platen starts at vfast; once the tangent stiffness has fallen below
kfrac x its largest value on two checks in a row (or at the first bond failure, or once the
force exceeds ffrac x P_exp) it slows down linearly to vplaten over tdecel and stays there.  On an elastic specimen (strengths 1e12 Pa: no bond can fail) an
adaptive run reaches the same state as a constant-rate run: the force at the same platen
displacement agrees within 2 % of the final force over the loaded part of the curve (at
vfast = 10 vplaten the force oscillates by about 1.5 % about the constant-rate curve), and
within 1 % at the end once the platen has slowed down to vplaten.  The ETA's fitted line
(eta_stiffness, eta_offset in results.txt) is the curve's slope within 2 % and passes within
0.05 dmax of the origin; before the peak of a specimen far stronger than eta_sigma its end
lies ahead of the platen (by (eta_dendf - 1) x the travel from d0; asserted: a tenth of the
travel) and moves on with it.  The platen velocity stays within [0, vfast] before the
switch, never increases after it and is vplaten (to 1e-6) once tdecel has passed; the displacement is
continuous.  Unknown or inconsistent options stop with an error naming them.

A 20 x 80 mm mortar prism at radii 1-2 mm (173 disks); about 30 s on one core.
"""
import os
import re

import numpy as np

import cdemtest as ct
from test_examples import Specimens, generate, run_deck

VPLATEN, VFAST, DMAX = 0.005, 0.05, 2e-5
ELASTIC = dict(pb_sigmat_1=1e12, pb_C_1=1e12, material="M02", vplaten=VPLATEN, dmax=DMAX,
               dumps=0, ncheck=100, nout=100)


def curve(out):
    c = np.loadtxt(os.path.join(out, "curve.txt"), comments="#")
    return c[:, 1], c[:, 2], c[:, 3]    # time, disp, force (averaged over the last nout steps)


def averaged(out):
    """(displacement, force) pairs of one curve.txt interval each: the force is the average
    over the interval, so it belongs to the mean displacement of the interval (for a
    linear response exactly), not to the displacement at its end"""
    _, d, f = curve(out)
    return 0.5 * (d[1:] + d[:-1]), f[1:]


class AdaptiveRate(ct.LammpsTestCase):
    @classmethod
    def setUpClass(cls):
        b = Specimens.make()
        cls.prism = generate(os.path.join(b, "prism_ad"), "prism", "--scale", "0.5",
                             "--material", "M02", "--rmin", "1e-3", "--rmax", "2e-3")

    def run_prism(self, name, **kw):
        out = os.path.join(self.work, name)
        v = dict(ELASTIC)
        v.update(kw)
        log = run_deck("calibration/in.prism_bending", self.work, data=self.prism, outdir=out, **v)
        return out, log

    def test_elastic_adaptive_reaches_constant_state(self):
        cst, _ = self.run_prism("constant")
        # ffrac 0: no switch by the force level; elastic: no stiffness drop, no failure
        ada, log = self.run_prism("adaptive", rate="adaptive", vfast=VFAST, ffrac=0)
        self.assertNotIn("adaptive rate: switch", log)
        dc, fc = averaged(cst)
        da, fa = averaged(ada)
        self.assertLess(len(da), len(dc) / 4)    # far fewer steps (rows every nout steps)
        fend = fc[-1]
        sel = (da > 0.3 * DMAX) & (da <= dc[-1])
        self.assertGreater(sel.sum(), 5)
        dev = np.abs(fa[sel] - np.interp(da[sel], dc, fc)) / fend
        self.assertLess(dev.max(), 0.02, "force vs displacement, adaptive against constant")
        self.assertLess(abs(fa[-1] - np.interp(da[-1], dc, fc)) / fend, 0.02)
        # the ETA's straight line (tpb_check.lmp): on this linear response the least-squares
        # fit through the checks is the slope of the curve, and its offset d0 is small
        res = {}
        with open(os.path.join(cst, "results.txt")) as fh:
            for line in fh:
                p = line.split()
                if len(p) == 2 and not line.startswith("#"):
                    res[p[0]] = p[1]
        self.assertGreaterEqual(int(float(res["eta_fit_checks"])), 3)
        lin = dc > 0.3 * DMAX
        k_ref = np.polyfit(dc[lin], fc[lin], 1)[0]
        self.assertLess(abs(float(res["eta_stiffness"]) / k_ref - 1.0), 0.02)
        self.assertLess(abs(float(res["eta_offset"])), 0.05 * DMAX)

    def test_switch_rate_bounds_and_continuity(self):
        # kfrac 0.99999: the first window after the ramp with any scatter switches; a short
        # deceleration (1e-4 s) and a longer travel leave 1e-2 s at vplaten
        ada, log = self.run_prism("switch", rate="adaptive", vfast=VFAST, kfrac=0.99999,
                                  tdecel=1e-4, dmax=3e-5)
        m = re.search(r"adaptive rate: switch \((\S+)\) at step (\d+) .* over ([0-9.eE+-]+) s", log)
        self.assertIsNotNone(m, "the switch is reported")
        tdecel = float(m.group(3))
        t, d, f = curve(ada)
        v = np.diff(d) / np.diff(t)
        tm = 0.5 * (t[1:] + t[:-1])
        self.assertTrue(np.all(v >= -1e-6 * VFAST) and np.all(v <= VFAST * (1 + 1e-6)),
                        "rate within [0, vfast]")
        # continuous: no row-to-row jump beyond what vfast covers in the interval
        self.assertTrue(np.all(np.abs(np.diff(d)) <= VFAST * np.diff(t) * (1 + 1e-6)), "continuous")
        # after the switch: non-increasing, and vplaten once tdecel has passed
        step = np.loadtxt(os.path.join(ada, "curve.txt"), comments="#")[:, 0]
        sstep = int(m.group(2))
        after = step[1:] > sstep
        # (velocities from disp differences printed to 10 digits: 1e-6 relative)
        self.assertTrue(np.all(np.diff(v[after]) <= 1e-6 * VFAST), "no acceleration after the switch")
        tsw = t[np.searchsorted(step, sstep)]
        late = tm > tsw + tdecel
        self.assertGreater(late.sum(), 3)
        np.testing.assert_allclose(v[late], VPLATEN, rtol=1e-6)
        self.assertTrue(np.any(v[~after] > 0.5 * VFAST), "ran at vfast before the switch")
        # the elastic end state again
        cst, _ = self.run_prism("constant2", dmax=3e-5)
        dc, fc = averaged(cst)
        da, fa = averaged(ada)
        self.assertLess(abs(fa[-1] - np.interp(da[-1], dc, fc)) / fc[-1], 0.01)

    def test_eta_prior_expects_the_last_step(self):
        # below F_arm the ETA takes the prior stiffness eta_kprior x E x b; with the elastic
        # prism's end beyond dmax the expected end is the displacement cap, reached at a
        # step the deck knows exactly (the start ramp included), so every "(prior)" line
        # must name the final step to within one check interval
        out, log = self.run_prism("prior", eta_kprior=0.01)
        stop = re.search(r"concrete-dem tpb: stopped \((\S+)\) at step (\d+)", log)
        self.assertIsNotNone(stop)
        self.assertIn("displacement_cap", stop.group(1))
        last = int(stop.group(2))
        prior = [int(n) for n in re.findall(r"\(prior\) end_step (\d+)", log)]
        self.assertGreaterEqual(len(prior), 3, "prior estimates before F_arm")
        for n in prior:
            self.assertLessEqual(abs(n - last), ELASTIC["ncheck"], "expected end step")
        # without a prior (the prism has no notch: default 0) the same lines are the bound
        _, log0 = self.run_prism("noprior", maxsteps=2000)
        self.assertNotIn("(prior)", log0)
        self.assertIn("(to_dmax)", log0)

    def test_bad_values_refused(self):
        for kw, word in ((dict(rate="fast"), "rate fast"), (dict(rate="adaptive", kfrac=1.5), "kfrac (1.5)"),
                         (dict(rate="adaptive", vfast=0.001), "vfast (0.001)"),
                         (dict(eta_kprior=-1), "eta_kprior -1"), (dict(eta_pkmin=-1), "eta_pkmin -1")):
            with self.assertRaises(ct.LammpsError) as e:
                self.run_prism("bad", maxsteps=10, **kw)
            self.assertIn(word, str(e.exception))

    def test_eta_keeps_the_rising_estimate_through_a_dip(self):
        # the prism with its own (breaking) strengths, constant rate: the ETA only prints, so
        # the curve is the same whatever its options.  With P_exp out of reach (eta_sigma
        # 1e12 Pa) the rising-branch estimate ends at the displacement cap, and every force
        # drop is below eta_pkmin x P_exp: after the peak the line must keep naming the step
        # at which the platen reaches dmax, as it did before the peak; with eta_pkmin 0 the
        # drop is the peak and the force decay since it sets an earlier end
        v = dict(material="M02", vplaten=VPLATEN, dumps=0, ncheck=100, nout=100, eta_sigma=1e12)
        runs = {}
        for k in (0.7, 0):
            out = os.path.join(self.work, "dip_%g" % k)
            runs[k] = (out, run_deck("calibration/in.prism_bending", self.work, data=self.prism,
                                     outdir=out, eta_pkmin=k, **v))
        with open(os.path.join(runs[0.7][0], "curve.txt")) as a, open(os.path.join(runs[0][0], "curve.txt")) as b:
            self.assertEqual(a.read(), b.read(), "the ETA's options change the physics")
        ends = {}
        for k, (out, log) in runs.items():
            stop = re.search(r"^concrete-dem tpb: stopped \((\S+)\) at step (\d+)", log, re.M)
            self.assertIsNotNone(stop)
            self.assertIn("force_below", stop.group(1), "the prism breaks before dmax")
            past = re.search(r"^concrete-dem tpb: past the peak", log, re.M)
            self.assertIsNotNone(past)
            pat = r"^progress: step (\d+) .*\(estimate\) end_step (\d+)"
            ends[k] = ([int(e) for _, e in re.findall(pat, log[:past.start()], re.M)],
                       [int(e) for _, e in re.findall(pat, log[past.end():], re.M)], int(stop.group(2)))
        before, after, last = ends[0.7]
        self.assertGreater(len(before), 5)
        self.assertGreater(len(after), 5)
        cap = before[-1]
        self.assertGreater(cap, 2 * last, "the rising-branch estimate ends at dmax, far beyond the break")
        for e in after:
            self.assertLessEqual(abs(e - cap), v["ncheck"], "kept through the dip")
        _, after0, _ = ends[0]
        self.assertGreater(len(after0), 5)
        self.assertLess(max(after0[1:]), cap / 2, "eta_pkmin 0: the force decay sets the end")

    def test_eta_grows_past_the_expected_peak(self):
        # a prism far stronger than eta_sigma (1e5 Pa: P_exp is passed early on the rising
        # branch): the assumed end d0 + eta_dendf x P_exp / K is soon behind the platen.
        # Before the peak every estimate must still lie ahead of its own step, by at least
        # (eta_dendf - 1) x the travel so far (less the fitted offset d0, at most a few
        # checks here), and must grow with the run; it used to read ETA 0 s there
        v = dict(material="M02", vplaten=VPLATEN, dumps=0, ncheck=100, nout=100, eta_sigma=1e5)
        out = os.path.join(self.work, "past_pexp")
        log = run_deck("calibration/in.prism_bending", self.work, data=self.prism, outdir=out, **v)
        past = re.search(r"^concrete-dem tpb: past the peak", log, re.M)
        self.assertIsNotNone(past, "the prism breaks")
        pat = r"^progress: step (\d+) disp ([0-9.eE+-]+) mm .*\(estimate\) end_step (\d+)"
        rows = [(int(a), float(d), int(e)) for a, d, e in re.findall(pat, log[:past.start()], re.M)]
        self.assertGreater(len(rows), 5)
        for (st, d, e) in rows:
            self.assertGreater(e, st, "an estimate before the peak ends after its own step")
        ends = [e for _, _, e in rows]
        self.assertTrue(all(b >= a for a, b in zip(ends, ends[1:])), "the end moves on with the run")
        st, d, e = rows[-1]
        # (travel d mm at vplaten per step dt; the last rising check: at least 0.1 x that travel ahead)
        dt = float(re.search(r"^dt ([0-9.eE+-]+)", open(os.path.join(out, "results.txt")).read(), re.M).group(1))
        self.assertGreater((e - st) * VPLATEN * dt, 0.1 * d * 1e-3)


if __name__ == "__main__":
    import unittest
    unittest.main()
