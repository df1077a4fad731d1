"""fix random/field and the bond styles' keyword `field`: the generated field has
the target statistics, bonds take their multipliers from it, identically on 1
and 2 ranks and across a restart, the multiplier scales the strengths, and
cov 0 reproduces the deterministic run exactly.

Tolerances of the field statistics: over a square of area A, the sample mean of
a unit Gaussian field with correlation rho has the standard deviation
sqrt(int rho dA / A) (2 pi L^2 for exponential, pi L^2 for Gaussian correlation),
the sample variance and lag products about sqrt(2 int rho^2 dA / A); with
L = 0.01 m, A = 1 m^2 and NSEEDS seeds averaged these are <= 0.0125; the tests
allow 0.05 (4 standard deviations)."""
import math
import os
import re
import unittest

import numpy as np

import cdemtest as ct
import specimens
import test_parallel_bond as tpb
import test_softening_bond as tsb

NSEEDS = 4
L = 0.01

FIELD_DECK = """
units si
dimension 2
boundary f f p
atom_style bpm/sphere
region box block 0 1 0 1 -0.01 0.01
create_box 1 box
create_atoms 1 single 0.5 0.5 0
fix rf all random/field seed ${seed} correlation ${corr} ${L} cov ${cov} marginal ${marg} file field.txt
run 0
print "STATS $(f_rf[1]) $(f_rf[2]) $(f_rf[3]) $(f_rf[4])"
"""


def rho(corr, r):
    return np.exp(-r / L) if corr == "exponential" else np.exp(-(r / L) ** 2)


class FieldStatistics(ct.LammpsTestCase):
    def field(self, seed, corr, cov=0.2, marg="lognormal"):
        work = os.path.join(self.work, f"{corr}_{seed}_{marg}")
        log = ct.run(FIELD_DECK, work, variables=dict(seed=seed, corr=corr, L=L, cov=cov, marg=marg))
        d = np.loadtxt(os.path.join(work, "field.txt"))
        nx, ny = int(d[:, 0].max()) + 1, int(d[:, 1].max()) + 1
        stats = [float(v) for v in re.search(r"STATS (\S+) (\S+) (\S+) (\S+)", log).groups()]
        return d[:, 6].reshape(ny, nx), d[:, 7], d[1, 3] - d[0, 3], stats

    def check(self, corr):
        lags = [1, 2, 4, 8]    # h = L/4 (default spacing): lags L/4, L/2, L, 2L
        mean, var, cx, cy = [], [], [], []
        for s in range(1, NSEEDS + 1):
            g, _, h, stats = self.field(s, corr)
            self.assertAlmostEqual(h, L / 4, delta=1e-12)
            self.assertEqual(stats[0], g.size)
            self.assertAlmostEqual(stats[1], g.mean(), delta=1e-9)
            self.assertLess(stats[3], 1e-6, "negative spectral weight clipped")
            mean.append(g.mean())
            var.append((g ** 2).mean())
            cx.append([np.mean(g[:, :-k] * g[:, k:]) for k in lags])
            cy.append([np.mean(g[:-k, :] * g[k:, :]) for k in lags])
        self.assertLess(abs(np.mean(mean)), 0.05)
        self.assertAlmostEqual(np.mean(var), 1.0, delta=0.05)
        target = rho(corr, np.array(lags) * L / 4)
        np.testing.assert_allclose(np.mean(cx, axis=0), target, atol=0.05)
        np.testing.assert_allclose(np.mean(cy, axis=0), target, atol=0.05)
        # different seeds give different fields
        self.assertGreater(np.std(np.array(cx)[:, 0]) + np.std(mean), 0.0)

    def test_exponential(self):
        self.check("exponential")

    def test_gaussian(self):
        self.check("gaussian")

    def test_marginals(self):
        # the multipliers at the nodes: mean 1 and the requested coefficient of variation
        for marg, cov in [("lognormal", 0.2), ("weibull", 0.15), ("normal", 0.1)]:
            m = np.concatenate([self.field(s, "exponential", cov=cov, marg=marg)[1]
                                for s in range(1, 3)])
            self.assertAlmostEqual(m.mean(), 1.0, delta=0.05 * cov * 4, msg=marg)
            self.assertAlmostEqual(m.std() / m.mean(), cov, delta=0.1 * cov, msg=marg)
            if marg != "normal":
                self.assertGreater(m.min(), 0.0)

    def test_same_seed_same_field_on_two_ranks(self):
        w1, w2 = os.path.join(self.work, "np1"), os.path.join(self.work, "np2")
        v = dict(seed=3, corr="gaussian", L=L, cov=0.2, marg="weibull")
        ct.run(FIELD_DECK, w1, variables=v)
        ct.run(FIELD_DECK, w2, np_=2, variables=v)
        a = np.loadtxt(os.path.join(w1, "field.txt"))
        b = np.loadtxt(os.path.join(w2, "field.txt"))
        np.testing.assert_array_equal(a, b)

    def test_bad_input(self):
        cases = [("seed 0 correlation exponential 0.01 cov 0.1", "seed 0"),
                 ("seed 1 correlation cosine 0.01 cov 0.1", "correlation cosine"),
                 ("seed 1 correlation exponential -1 cov 0.1", "L = -1"),
                 ("seed 1 correlation exponential 0.01 cov -0.1", "cov = -0.1"),
                 ("seed 1 correlation exponential 0.01 cov 3 marginal weibull", "cov = 3"),
                 ("seed 1 correlation exponential 0.01 cov 0.1 spacing 0.02", "spacing h = 0.02"),
                 ("seed 1 correlation exponential 0.01 cov 0.1 marginal beta", "marginal beta"),
                 ("seed 1 correlation exponential 0.01", "missing: cov"),
                 ("seed 1 correlation exponential 1e-5 cov 0.1", "FFT points")]
        for args, text in cases:
            deck = FIELD_DECK.replace(
                "seed ${seed} correlation ${corr} ${L} cov ${cov} marginal ${marg} file field.txt", args)
            err = ct.run(deck, os.path.join(self.work, "bad"), expect_error=True)
            self.assertIn(text, err, args)


# ---- bonds ---------------------------------------------------------------------------

FIELD_FIX = "fix rf all random/field seed {seed} correlation exponential {L} cov {cov}"
BOND_DUMP = """compute bl all bond/local b7
compute pl all property/local batom1 batom2
dump b all local 1 bonds.txt c_pl[1] c_pl[2] c_bl
dump_modify b format float %.17g colname 1 id1 colname 2 id2 colname 3 m
"""


def bond_multipliers(work):
    d = ct.read_dump_local(os.path.join(work, "bonds.txt"))
    key = {}
    for a, b, m in zip(d["id1"], d["id2"], d["m"]):
        key[(int(min(a, b)), int(max(a, b)))] = m
    return key


class BondMultipliers(ct.LammpsTestCase):
    def lattice(self, cov=0.3, types="*"):
        head = specimens.lattice("bpm/parallel", nx=24, ny=24, two_phase=True,
                                 style_extra=f"field rf {types}")
        return head + FIELD_FIX.format(seed=11, L=3e-3, cov=cov) + "\n"

    def test_ranks_and_types(self):
        for np_ in (1, 2):
            ct.run(self.lattice(types="1*2") + BOND_DUMP + "run 0\n",
                   os.path.join(self.work, f"np{np_}"), np_=np_)
        a = bond_multipliers(os.path.join(self.work, "np1"))
        b = bond_multipliers(os.path.join(self.work, "np2"))
        self.assertEqual(set(a), set(b))
        for k in a:
            self.assertAlmostEqual(a[k], b[k], delta=1e-12 * a[k])
        m = np.array(list(a.values()))
        # type 3 (x > centre, inside phase 2) is not multiplied: exactly 1
        self.assertGreater(np.sum(m == 1.0), 100)
        varied = m[m != 1.0]
        self.assertGreater(len(varied), 300)
        self.assertGreater(varied.std(), 0.1)
        self.assertAlmostEqual(varied.mean(), 1.0, delta=0.3)

    def test_restart_keeps_multipliers(self):
        ct.run(self.lattice() + BOND_DUMP + "run 0\nwrite_restart state.rst\n",
               os.path.join(self.work, "a"))
        rst = os.path.join(self.work, "a", "state.rst")
        # after read_restart the field fix is defined again (another seed: the bonds keep
        # the multipliers they were initialised with)
        deck = f"""
read_restart {rst}
comm_modify vel yes
pair_style granular
pair_coeff * * hooke/deform 18.3e9 1.0 0 tangential linear_history/ratio 1.77 0.5 damping velocity
{FIELD_FIX.format(seed=99, L=3e-3, cov=0.3)}
{BOND_DUMP}
run 0
"""
        ct.run(deck, os.path.join(self.work, "b"))
        a = bond_multipliers(os.path.join(self.work, "a"))
        b = bond_multipliers(os.path.join(self.work, "b"))
        self.assertEqual(a, b)
        # without the fix the run stops with a message naming it
        err = ct.run(deck.replace(FIELD_FIX.format(seed=99, L=3e-3, cov=0.3), ""),
                     os.path.join(self.work, "c"), expect_error=True)
        self.assertIn("field fix rf does not exist", err)

    def test_cov0_reproduces_deterministic_run(self):
        head, load = specimens.pull("bpm/parallel", nx=8, ny=10, v=20.0)
        out = "thermo 100\nthermo_modify format float %.15g\nrun 2000\n"
        logs = []
        for extra in ("", "field"):
            if extra:
                h = head.replace("events ev 1", "events ev 1 field rf *")
                h += FIELD_FIX.format(seed=5, L=3e-3, cov=0.0) + "\n"
            else:
                h = head
            log = ct.run(h + load + out, os.path.join(self.work, extra or "plain"))
            logs.append(ct.thermo_rows(log, 5))
        self.assertGreater(logs[0][-1, 3] + logs[0][-1, 4], 0, "no bond failed in the reference run")
        np.testing.assert_array_equal(logs[0], logs[1])

    def test_unknown_fix(self):
        deck = specimens.lattice("bpm/parallel", nx=6, ny=6, style_extra="field nofix *") + "run 0\n"
        err = ct.run(deck, self.work, expect_error=True)
        self.assertIn("field fix nofix does not exist", err)


class StrengthScaled(ct.LammpsTestCase):
    def test_parallel_tension_failure_at_scaled_strength(self):
        t = 0.1
        A, I, kn, ks = tpb.section2d(t)
        v = 1.0
        body = f"""
{FIELD_FIX.format(seed=1, L=2e-3, cov=0.3)}
compute m all bond/local b7
compute mm all reduce max c_m inputs local
fix m b move linear {v} 0 0
variable fx1 equal fx[1]
variable un equal x[2]-x[1]-{2 * R}
variable nb equal c_sumnb/2
fix p all print 1 "$(step) ${{un}} ${{fx1}} ${{nb}} $(c_mm)" file out.txt screen no title "# step un f nb m"
run 800
"""
        ct.run(tpb.deck(t=t, body=body, extra_style="field rf 1"), self.work)
        d = ct.read_table(os.path.join(self.work, "out.txt"))
        m = d["m"][0]
        self.assertGreater(abs(m - 1.0), 0.05, "this seed should give a multiplier away from 1")
        intact = d["nb"] > 0.5
        last = np.where(intact)[0][-1]
        # fails on the first step with fn / A >= m sigma_t
        self.assertLess(d["f"][last] / A, m * tpb.SIGT)
        self.assertGreaterEqual(kn * A * d["un"][last + 1] / A, m * tpb.SIGT)
        self.assertLess(last + 1, len(d["f"]) - 1, "the bond did not break")

    def test_softening_peak_at_scaled_strength(self):
        body = FIELD_FIX.format(seed=8, L=0.5, cov=0.2) + "\n" + \
            "compute m all bond/local b7\ncompute mm all reduce max c_m inputs local\n" + \
            "fix pm all print 1 \"$(step) $(c_mm)\" file m.txt screen no title \"# step m\"\n" + \
            tsb.load(1e-2, 0.0, 12000)
        ct.run(tsb.deck(body, extra_style="field rf *"), self.work)
        d = ct.read_table(os.path.join(self.work, "out.txt"))
        m = ct.read_table(os.path.join(self.work, "m.txt"))["m"][0]
        self.assertGreater(abs(m - 1.0), 0.02)
        ue = tsb.SN * m / tsb.KN
        intact = d["nbroken"] == 0
        err = np.abs(d["fn"][intact] - tsb.analytic(d["un"][intact], ue, tsb.UFN, tsb.SN * m)).max()
        self.assertLess(err, 1e-9 * tsb.SN)
        # the peak is sampled once per step: within one step's force increment kn v dt
        self.assertAlmostEqual(d["fn"].max() / (tsb.SN * m), 1.0, delta=tsb.KN * 1e-9 / (tsb.SN * m))


R = tpb.R

if __name__ == "__main__":
    unittest.main()


class DeckField(ct.LammpsTestCase):
    """The decks switch the field on with -var field_cov (styles.lmp): the Brazilian disc of
    the example tests with and without it; the field lowers or raises the splitting force
    (here: changes it by more than 1 %), the log names the field, and -var field_cov 0 is
    the deck's default (no fix, no keyword)."""

    def test_brazilian_with_field(self):
        import test_examples as te
        disc = te.generate(os.path.join(self.work, "disc"), "disc", "--diameter", "0.04",
                           "--material", "C10", "--rmin", "1e-3", "--rmax", "2e-3")
        peaks = {}
        for cov in (0, 0.3):
            out = os.path.join(self.work, "cov%g" % cov)
            log = te.run_deck("calibration/in.brazilian", self.work, data=disc, outdir=out,
                              vplaten=0.1, field_cov=cov, field_length=0.005)
            peaks[cov] = float(te.results(out)["peak_force"])
            self.assertEqual("fix random/field strength_field:" in log, cov > 0)
            with open(os.path.join(self.work, "log.lammps")) as fh:
                bond = [l for l in fh if l.startswith("bond_style bpm/parallel thickness 1")]
            self.assertEqual(bond[-1].rstrip().endswith("field strength_field *"), cov > 0, bond[-1])
        self.assertGreater(abs(peaks[0.3] / peaks[0] - 1.0), 0.01)
