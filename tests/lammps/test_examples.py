"""The example decks (examples/) at reduced size: each runs and writes its outputs, the
two-particle softening decks reproduce the analytic curves (doc/theory/softening_bond.md), the small notched
beam shows a peak, a descending branch and a crack from the notch tip, and the
post-processing tools read what the decks write.

Specimens are generated with tools/generate at coarse radii (1-2 mm, or 0.5-1 mm for the
small compression square), loaded faster than the decks' defaults; a few hundred to about
a thousand particles each, the whole file runs in about two minutes on 2 cores.

Environment (tests/CMakeLists.txt): CDEM_LMP, CDEM_ROOT, PYTHONPATH=<repo>/tools:<repo>/tests.
"""
import math
import os
import re
import subprocess
import sys
import unittest

import numpy as np

import cdemtest as ct
from cdem.post import derive, lammps_io

ROOT = ct.ROOT
PY = sys.executable or "/usr/bin/python3"
GEN = os.path.join(ROOT, "tools", "generate")
POST = os.path.join(ROOT, "tools", "postprocess")


def generate(prefix, *args):
    subprocess.run([PY, GEN] + list(args) + ["-q", "-o", prefix], check=True,
                   capture_output=True, text=True)
    return prefix


def small_notched_beam(name):
    """The small notched beam of the rate and resume tests: 50 mm deep, C10, radii 1-2 mm,
    seed 3 (about 1100 disks), generated once per name in the shared scratch folder."""
    return generate(os.path.join(Specimens.make(), name), "beam", "--depth", "0.05",
                    "--material", "C10", "--rmin", "1e-3", "--rmax", "2e-3", "--seed", "3")


def assert_eta_not_negative(tc, log):
    """Every progress line's ETA >= 0, the last one too (stopped below stop_frac x peak:
    the extrapolated fall is then already past it)."""
    etas = re.findall(r"^progress: step .* ETA (-?[\d.]+) s", log, re.M)
    tc.assertGreater(len(etas), 2)
    # the sign as printed: a short run's last value rounds to "-0"
    tc.assertEqual([x for x in etas if x.startswith("-")], [], "negative ETAs on progress lines")


def small_cube(name, rmin="0.5e-3", rmax="1e-3"):
    """The 20 mm M02 square of the compression tests (radii 0.5-1 mm: about 175 disks),
    generated once per name in the shared scratch folder."""
    return generate(os.path.join(Specimens.make(), name), "rect", "--width", "0.02",
                    "--height", "0.02", "--material", "M02", "--rmin", rmin, "--rmax", rmax)


def run_deck(deck, workdir, np_=1, **variables):
    """Run examples/<deck> with -var root <repo> and the given variables (cwd workdir), then,
    as the drivers do, add the derived quantities to results.txt (cdem.post.derive)."""
    v = {"root": ROOT}
    v.update(variables)
    log = ct.run("include %s\n" % os.path.join(ROOT, "examples", deck), workdir, np_=np_,
                 variables=v, timeout=600)
    if "outdir" in variables and os.path.exists(os.path.join(variables["outdir"], "results.txt")):
        derive.derive_deck(os.path.join(ROOT, "examples", deck), variables["outdir"])
    return log


def postprocess(*args):
    p = subprocess.run([PY, POST] + list(args), capture_output=True, text=True,
                       env=dict(os.environ, MPLBACKEND="Agg"))
    if p.returncode != 0:
        raise AssertionError("postprocess %s failed:\n%s" % (" ".join(args),
                                                             (p.stdout + p.stderr)[-3000:]))
    return p.stdout


def results(outdir):
    return lammps_io.read_keyvalue(os.path.join(outdir, "results.txt"))


class Specimens:
    """Shared scratch folder with the generated specimens (made once per class)."""
    base = None

    @classmethod
    def make(cls):
        if cls.base is None:
            cls.base = ct.scratch_dir("cdem_examples_")
        return cls.base


# --------------------------------------------------------------------------- two particles
class TwoParticleSoftening(ct.LammpsTestCase):
    """potentials/two_particle.params: d 0.1 m, k_n 2e9, k_s 1e9 N/m, S_n 1 kN, S_s 0.5 kN,
    u_f 1 um, mu 0.5 (per metre thickness): u_e = 0.5 um in both modes."""

    def fd(self, test, **kw):
        out = os.path.join(self.work, test)
        run_deck("two_particle/in.two_particle", self.work, bond="softening", test=test,
                 outdir=out, **kw)
        self.assertTrue(os.path.exists(os.path.join(out, "events.txt")))
        return ct.read_table(os.path.join(out, "fd.txt")), results(out)

    @staticmethod
    def analytic(u, k, ue, uf):
        u = np.asarray(u)
        return np.where(u <= ue, k * u, k * ue * np.exp(-(u - ue) / (uf - ue)))

    def test_mode_I(self):
        d, r = self.fd("modeI")
        self.assertAlmostEqual(r["peak_fn"], 1000.0, delta=1.0)
        ipk = int(np.argmax(d["fn"]))
        self.assertAlmostEqual(d["un"][ipk], 0.5e-6, delta=2e-9)
        ref = self.analytic(d["un"], 2e9, 0.5e-6, 1e-6)
        np.testing.assert_allclose(d["fn"], ref, atol=2.0)      # N, of 1000
        self.assertLess(abs(d["fs"]).max(), 1e-6)
        self.assertEqual(d["nbond"][-1], 1)                    # 5 um: D = 1 - 1e-4 e^-9
        self.assertLess(d["fn"][-1], 0.2)

    def test_mode_II(self):
        d, r = self.fd("modeII")
        self.assertAlmostEqual(r["peak_fs"], 500.0, delta=0.5)
        ref = self.analytic(d["us"], 1e9, 0.5e-6, 1e-6)
        np.testing.assert_allclose(d["fs"], ref, atol=1.0)

    def test_tension_shear_on_the_yield_surface(self):
        d, r = self.fd("tension_shear")
        # 45 deg: both springs reach their limits together (k_n u_e^n / S_n = k_s u_e^s / S_s),
        # peak on the ellipse (F_n/S_n)^2 + (F_s/S_s)^2 = 1 with F_n/S_n = F_s/S_s = 1/sqrt 2
        self.assertAlmostEqual(r["peak_fn"], 1000 / math.sqrt(2), delta=2.0)
        self.assertAlmostEqual(r["peak_fs"], 500 / math.sqrt(2), delta=1.0)
        # while softening (0 < D < 1) the state lies on the shrunken surface: with
        # proportional loading the force ratio stays that of the elastic springs
        soft = (d["D"] > 0.01) & (d["D"] < 0.99)
        self.assertGreater(soft.sum(), 10)
        np.testing.assert_allclose(d["fn"][soft] / 1000, d["fs"][soft] / 500, rtol=1e-3)

    def test_compression_shear_ends_sliding(self):
        d, r = self.fd("compression_shear")
        self.assertAlmostEqual(d["fn"][-1], -200.0, delta=1.0)
        # S'_s = mu <-F_n> + S_s = 100 + 500 N at the peak, then sliding at mu F_n = 100 N
        self.assertAlmostEqual(r["peak_fs"], 600.0, delta=3.0)
        self.assertAlmostEqual(d["fs"][-1], 100.0, delta=1.0)
        self.assertEqual(d["nbond"][-1], 1, "the bond must not reach complete damage")
        self.assertLess(d["D"][-1], 1.0)


class TwoParticleParallel(ct.LammpsTestCase):
    """M02 parallel bond on two 0.1 m disks: A = 2 R t = 0.1 m^2 (t = 1 m)."""

    def run_test(self, test):
        out = os.path.join(self.work, test)
        run_deck("two_particle/in.two_particle", self.work, bond="parallel", test=test,
                 outdir=out, umax="6e-4", du="2e-8")
        return ct.read_table(os.path.join(out, "fd.txt")), results(out)

    def test_modes(self):
        d, r = self.run_test("modeI")
        self.assertAlmostEqual(r["peak_fn"] / (8.0e6 * 0.1), 1.0, delta=2e-3)  # sigma_t A
        self.assertEqual(d["nbond"][-1], 0)
        self.assertEqual(d["ntension"][-1], 1)
        d, r = self.run_test("modeII")
        self.assertAlmostEqual(r["peak_fs"] / (51.3e6 * 0.1), 1.0, delta=2e-3)  # C A
        self.assertEqual(d["nshear"][-1], 1)


# ------------------------------------------------------------------------- calibration decks
# Measured references (issue 15): results.txt of each calibration deck on exactly the small
# specimens and settings of CalibrationDecks below (generator defaults incl. its seed,
# 1 rank), measured on the 4Feb2025 build.  Not analytic: the specimens are random
# packings, so E, nu and the strengths are properties of these particular packings.
# The runs are deterministic (two runs: identical results.txt).  Tolerance 3 %: the same
# runs on 2 ranks (another summation order, i.e. a round-off perturbation of the kind a
# different compiler or library gives) moved the values by at most 0.5 % (Brazilian
# peak 0.51 %, Poisson's ratio 0.46 %, moduli <= 0.06 %, other peaks <= 0.22 %), but
# another round-off perturbation moved the compression cube by more (issue 11: the
# planar form of the bond kinematics, equal to the general form to 1e-14 in
# tests/unit/test_contact_law.cpp, gave peak +2.1 %, Poisson +1.8 %, E +0.29 %; the
# general form with the closed-form frame rotation gave peak -0.01 %, Poisson -0.8 %):
# bond failures from the first steps of this fast (0.1 m/s) test amplify round-off.  A
# wrong stiffness or strength law moves them by far more.  The event counts are not
# pinned (they moved by 8-27 % on 2 ranks).
CALIBRATION_REF = {
    "comp": {"peak_force": 1674550.046, "strength": 83727502.3, "E": 19276614140.0,
             "poisson": 0.1558204445, "E_platen": 17123833440.0},
    "tens": {"peak_force": 86760.56094, "strength": 2892018.698, "disp_at_peak": 1.041385016e-05,
             "E": 16464410130.0},
    "braz": {"peak_force": 533533.411, "strength": 8491447.967},
    "prism": {"peak_force": 1892.345697},
    "n40": {"peak_force": 282.1812377},
}
CALIBRATION_RTOL = 0.03


class CalibrationDecks(ct.LammpsTestCase):
    """Each calibration deck at reduced size writes curve.txt and a complete results.txt,
    and the post-processing reads its outputs."""

    @classmethod
    def setUpClass(cls):
        b = Specimens.make()
        cls.spec = {
            "cube": small_cube("cube"),
            "tension": generate(os.path.join(b, "tension"), "tension", "--width", "0.03",
                                "--height", "0.09", "--material", "modified_mortar",
                                "--rmin", "1e-3", "--rmax", "2e-3"),
            "disc": generate(os.path.join(b, "disc"), "disc", "--diameter", "0.04", "--material",
                             "C10", "--rmin", "1e-3", "--rmax", "2e-3"),
            "prism": generate(os.path.join(b, "prism"), "prism", "--scale", "0.5", "--material",
                              "M02", "--rmin", "1e-3", "--rmax", "2e-3"),
            "notched40": generate(os.path.join(b, "notched40"), "notched40", "--scale", "0.5",
                                  "--material", "parametric_mortar", "--rmin", "0.75e-3",
                                  "--rmax", "1.5e-3"),
        }

    def check_results(self, out, keys):
        r = results(out)
        for k in keys:
            self.assertIn(k, r, "results.txt lacks %s" % k)
            self.assertTrue(np.isfinite(float(r[k])) and float(r[k]) > 0, "%s = %s" % (k, r[k]))
        c = lammps_io.read_columns(os.path.join(out, "curve.txt"))
        self.assertGreater(len(c["force"]), 20)
        return r, c

    def check_reference(self, name, r):
        """results.txt against the measured references (CALIBRATION_REF, 3 %)."""
        for k, ref in CALIBRATION_REF[name].items():
            self.assertAlmostEqual(float(r[k]) / ref, 1.0, delta=CALIBRATION_RTOL,
                                   msg="%s %s = %s, reference %s" % (name, k, r[k], ref))

    def test_compression(self):
        out = os.path.join(self.work, "comp")
        log = run_deck("calibration/in.compression", self.work, data=self.spec["cube"],
                       outdir=out, specimen="cube20", vplaten=0.1)
        r, c = self.check_results(out, ["peak_force", "strength", "E", "poisson", "E_platen"])
        assert_eta_not_negative(self, log)
        self.assertAlmostEqual(r["strength"], r["peak_force"] / (0.02 * 1.0), delta=0.03 * r["strength"])
        self.assertTrue(5e9 < r["E"] < 6e10, r["E"])           # order of the mortar's 25 GPa
        self.assertTrue(0.0 < r["poisson"] < 0.5, r["poisson"])
        self.assertLess(c["force"][-1], 0.8 * r["peak_force"])  # stopped after the peak
        self.check_reference("comp", r)
        postprocess("modulus", out, "--height", str(float(lammps_io.read_keyvalue(
            os.path.join(out, "meta.txt"))["H"])), "--width", "0.02", "--b", "1", "--lat-col", "lat")
        self.assertTrue(os.path.exists(os.path.join(out, "stress_strain.png")))

    def test_tension(self):
        out = os.path.join(self.work, "tens")
        run_deck("calibration/in.tension", self.work, data=self.spec["tension"], outdir=out,
                 vplaten=0.05)
        r, c = self.check_results(out, ["peak_force", "strength", "disp_at_peak", "E"])
        self.assertTrue(3e5 < r["strength"] < 3e7, r["strength"])   # MPa range
        self.check_reference("tens", r)
        ev = lammps_io.concat_snapshots(lammps_io.read_dump_local(os.path.join(out, "events.txt")))
        self.assertGreater(len(ev["mode"]), 0)

    def test_brazilian(self):
        out = os.path.join(self.work, "braz")
        run_deck("calibration/in.brazilian", self.work, data=self.spec["disc"], outdir=out,
                 vplaten=0.1)
        r, c = self.check_results(out, ["peak_force", "strength"])
        self.assertAlmostEqual(r["strength"], 2 * r["peak_force"] / (math.pi * 0.04 * 1.0),
                               delta=1e-6 * r["strength"])
        self.check_reference("braz", r)
        txt = postprocess("brazilian", out)
        self.assertIn("splitting strength", txt)
        self.assertTrue(os.path.exists(os.path.join(out, "hondros.png")))

    def test_brazilian_stops_a_travel_past_the_peak(self):
        # -var stop_travel T: once past the peak (below postfrac x peak after it), the run
        # stops at a check where the platens have travelled T x their travel at the peak
        # beyond it. The study's C10 discs otherwise carried 0.6-0.9 x
        # the peak on their wedged halves for hours. The rule acts after the peak only, so
        # the strength is the reference one's.
        out = os.path.join(self.work, "braz_travel")
        T = 0.2
        log = run_deck("calibration/in.brazilian", self.work, data=self.spec["disc"], outdir=out,
                       vplaten=0.1, stop_travel=T)
        r, c = self.check_results(out, ["peak_force", "strength"])
        self.assertEqual(r["stop_reason"], "travel_0.2_x_peak_travel_past_the_peak")
        # past the peak the ETA's end step is not beyond the travel stop (one check of slack)
        post = log[log.index("past the peak"):]
        ends = [int(e) for e in re.findall(r"^progress: step \d+ .* end_step (\d+)", post, re.M)]
        self.assertGreater(len(ends), 0)
        self.assertLessEqual(max(ends), int(r["steps"]) + 500)
        self.assertAlmostEqual(r["peak_force"] / CALIBRATION_REF["braz"]["peak_force"], 1.0,
                               delta=CALIBRATION_RTOL)
        m = lammps_io.read_keyvalue(os.path.join(out, "meta.txt"))
        self.assertEqual(float(m["stop_travel"]), T)
        dpk, dend = float(r["disp_peak"]), float(r["final_disp"])
        self.assertGreater(dend - dpk, T * dpk)
        self.assertGreater(float(r["final_force"]), 0.5 * r["peak_force"])   # not the force rule
        # the same disc with the rule off runs on to the force rule: the same peak, later
        ref = os.path.join(self.work, "braz_travel_off")
        run_deck("calibration/in.brazilian", self.work, data=self.spec["disc"], outdir=ref,
                 vplaten=0.1, stop_travel=0)
        r0 = results(ref)
        self.assertEqual(r0["stop_reason"], "force_below_0.5_x_peak")
        self.assertEqual(r0["peak_force"], r["peak_force"])
        self.assertLess(r["steps"], r0["steps"])
        # a negative travel is refused, naming the value
        err = ct.run("include %s\n" % os.path.join(ROOT, "examples", "calibration", "in.brazilian"),
                     os.path.join(self.work, "braz_travel_bad"), expect_error=True,
                     variables={"root": ROOT, "data": self.spec["disc"], "stop_travel": -1,
                                "outdir": os.path.join(self.work, "braz_travel_bad")})
        self.assertIn("stop_travel -1", err)

    def test_brazilian_jaws(self):
        # the same disc between curved jaws (radius 1.5 R): the load spreads over an arc,
        # the splitting strength stays of the order of the flat platens' (measured on the
        # study's discs: +4 to +19 %; here a loose band, 0.8-1.5 x the flat reference)
        out = os.path.join(self.work, "braz_jaw")
        run_deck("calibration/in.brazilian", self.work, data=self.spec["disc"], outdir=out,
                 vplaten=0.1, platen="jaw")
        r, c = self.check_results(out, ["peak_force", "strength"])
        # the jaws are placed so that no particle starts in contact beyond touching: over
        # the first curve row (nout steps) neither jaw carries 0.1 % of the peak (a jaw
        # through the rim particles started at 4-12 % of the peak)
        self.assertLess(abs(c["force"][1]), 1e-3 * r["peak_force"])
        self.assertLess(abs(c["force2"][1]), 1e-3 * r["peak_force"])
        self.assertAlmostEqual(r["strength"], 2 * r["peak_force"] / (math.pi * 0.04 * 1.0),
                               delta=1e-6 * r["strength"])
        ratio = r["strength"] / CALIBRATION_REF["braz"]["strength"]
        self.assertTrue(0.8 < ratio < 1.5, ratio)
        # a jaw not wider than the disc is refused, naming the value
        err = ct.run("include %s\n" % os.path.join(ROOT, "examples", "calibration", "in.brazilian"),
                     os.path.join(self.work, "braz_jaw_bad"), expect_error=True,
                     variables={"root": ROOT, "data": self.spec["disc"], "platen": "jaw",
                                "rjaw": 0.015, "outdir": os.path.join(self.work, "braz_jaw_bad")})
        self.assertIn("-var rjaw 0.015", err)

    def test_prism_bending(self):
        out = os.path.join(self.work, "prism")
        run_deck("calibration/in.prism_bending", self.work, data=self.spec["prism"], outdir=out,
                 vplaten=0.05)
        r, _ = self.check_results(out, ["peak_force"])
        self.check_reference("prism", r)
        meta = lammps_io.read_keyvalue(os.path.join(out, "meta.txt"))
        self.assertAlmostEqual(float(meta["b"]), 0.04)

    def test_notched40_softening(self):
        out = os.path.join(self.work, "n40")
        run_deck("calibration/in.notched40", self.work, data=self.spec["notched40"], outdir=out,
                 vplaten=0.05)
        r, c = self.check_results(out, ["peak_force"])
        self.assertGreater(r["n_softening_started"], 0)
        self.check_reference("n40", r)
        self.assertGreater(c["cmod"].max(), 0)
        postprocess("all", out)
        self.assertTrue(os.path.exists(os.path.join(out, "fpz.csv")))


# ---------------------------------------------------------------------------------- the beam
class NotchedBeam(ct.LammpsTestCase):
    """A 50 mm deep C10 beam (L = 4D, S = 3D, a0 = 0.2D) at radii 1-2 mm (about 1100
    disks), mpirun -np 2, platen 0.05 m/s, stopped at 30 % of the peak."""

    @classmethod
    def setUpClass(cls):
        b = Specimens.make()
        # the specimen of generator 1.0 (notch 4 rmax wide, aggregates clear of it): its
        # post-peak branch passes 80 % of the peak at a check (the stage dumps below)
        cls.data = generate(os.path.join(b, "beam"), "beam", "--depth", "0.05", "--material",
                            "C10", "--rmin", "1e-3", "--rmax", "2e-3", "--seed", "3",
                            "--notch-width", "8e-3", "--aggregates-avoid-notch")
        cls.out = os.path.join(b, "beam_run")
        cls.log = run_deck("beam/in.beam", b, np_=2, data=cls.data, outdir=cls.out,
                           vplaten=0.05, ncheck=500)

    def setUp(self):
        super().setUp()
        self.meta = lammps_io.read_keyvalue(os.path.join(self.out, "meta.txt"))
        self.curve = lammps_io.read_columns(os.path.join(self.out, "curve.txt"))

    def test_outputs(self):
        for f in ("curve.txt", "events.txt", "meta.txt", "results.txt", "dumps.txt"):
            self.assertTrue(os.path.exists(os.path.join(self.out, f)), f)
        for k in ("D", "L", "S", "a0", "b", "rho", "gravity", "E", "material", "size", "x_mid",
                  "y_bottom"):
            self.assertIn(k, self.meta)
        self.assertEqual(self.meta["material"], "C10")
        self.assertAlmostEqual(float(self.meta["b"]), 0.1)
        self.assertEqual(self.curve.columns[:5], ["step", "time", "disp", "force", "cmod"])
        self.assertIn("ke_ratio", self.curve.columns)
        self.assertIn("progress: step", self.log)

    def test_peak_and_descending_branch(self):
        F = self.curve["force"]
        ipk = int(np.argmax(F))
        self.assertGreater(ipk, 0.2 * len(F), "peak too early")
        self.assertLess(ipk, len(F) - 5, "no branch after the peak")
        self.assertLess(F[-1], 0.4 * F[ipk], "the run did not follow the softening branch")
        self.assertGreater(self.curve["cmod"][-1], self.curve["cmod"][ipk])
        r = results(self.out)
        self.assertIn("force_below", r["stop_reason"])
        assert_eta_not_negative(self, self.log)

    def test_crack_from_the_notch_tip(self):
        ev = lammps_io.concat_snapshots(lammps_io.read_dump_local(
            os.path.join(self.out, "events.txt")), dedupe=True)
        self.assertGreater(len(ev["mode"]), 5)
        D, a0, xm = (float(self.meta[k]) for k in ("D", "a0", "x_mid"))
        rmax = float(self.meta["rmax"])
        order = np.argsort(ev["time"])
        x, y = ev["x"][order], ev["y"][order]
        # the first failures: just above the notch tip, at mid-span
        first = slice(0, 3)
        self.assertTrue(np.all(np.abs(x[first] - xm) < 0.1 * D + 2 * rmax), x[first])
        self.assertTrue(np.all((y[first] > a0 - rmax) & (y[first] < a0 + 0.25 * D)), y[first])
        # the crack stays in a band around mid-span and climbs
        band = np.abs(x - xm) < 0.2 * D
        self.assertGreater(band.mean(), 0.8)
        self.assertGreater(y[band].max(), a0 + 0.4 * D)

    def test_dumps_and_postprocess(self):
        atoms = lammps_io.read_dump_custom(os.path.join(self.out, "atoms.*.txt"))
        bonds = lammps_io.read_dump_local(os.path.join(self.out, "bonds.*.txt"))
        self.assertGreaterEqual(len(atoms), 3)
        self.assertEqual([a.timestep for a in atoms], [b.timestep for b in bonds])
        for k in ("id", "x", "y", "radius", "c_s[1]", "c_s[2]", "c_s[4]"):
            self.assertIn(k, atoms[0])
        for k in ("id1", "id2", "fn", "fs", "status"):
            self.assertIn(k, bonds[0])
        self.assertIsNotNone(atoms[0].time)
        full = lammps_io.complete_bond_snapshots(bonds, atoms)
        self.assertFalse(np.isnan(full[-1]["x"]).any())
        # the last snapshot: fewer bonds than the first (broken ones are deleted)
        self.assertLess(bonds[-1].count, bonds[0].count)
        # a stage snapshot after the peak exists
        with open(os.path.join(self.out, "dumps.txt")) as fh:
            reasons = fh.read()
        self.assertIn(" peak", reasons)
        self.assertIn("post80", reasons)
        postprocess("all", self.out)
        for f in ("force_cmod.csv", "force_cmod.png", "summary.txt", "events_map_mode.png",
                  "fpz.csv", "crack_path.csv", "stress_profile.csv"):
            self.assertTrue(os.path.exists(os.path.join(self.out, f)), f)
        s = lammps_io.read_keyvalue(os.path.join(self.out, "summary.txt"))
        P0 = float(s["P0_max"])
        self.assertAlmostEqual(P0, float(results(self.out)["peak_force"]), delta=1e-6 * P0)
        # RILEM self-weight term with rho, b, D, L from meta.txt: m g (2S - L)/(2S)
        m = float(self.meta["rho"]) * 0.1 * float(self.meta["D"]) * float(self.meta["L"])
        self.assertAlmostEqual(float(s["P_max"]) - P0, m * 9.81 / 3, delta=1e-6 * P0)
        # the crack path climbs from the notch along mid-span
        cp = np.genfromtxt(os.path.join(self.out, "crack_path.csv"), delimiter=",", names=True)
        self.assertGreater(len(np.atleast_1d(cp["y_m"])), 3)


class BeamGeneratesSpecimen(ct.LammpsTestCase):
    """in.beam without an existing data file: rank 0 runs tools/generate for the asked size,
    material and radii, the deck then reads it; a size the generator refuses stops the
    deck with an error naming the missing file."""

    def test_generates_missing_specimen(self):
        prefix = os.path.join(self.work, "gen", "D1_C10")
        out = os.path.join(self.work, "run")
        log = run_deck("beam/in.beam", self.work, np_=2, data=prefix, size="D1",
                       material="C10", gen_rmin="2e-3", gen_rmax="4e-3", gen_seed=2,
                       outdir=out, maxsteps=200)
        self.assertIn("not found: generating it", log)
        self.assertTrue(os.path.exists(prefix + ".data"))
        meta = lammps_io.read_keyvalue(os.path.join(out, "meta.txt"))
        self.assertEqual(meta["size"], "D1")
        self.assertAlmostEqual(float(meta["D"]), 0.1)
        self.assertAlmostEqual(float(meta["rmax"]), 4e-3)
        self.assertIn("step_cap", results(out)["stop_reason"])

    def test_refused_size_is_an_error(self):
        prefix = os.path.join(self.work, "gen", "D9")
        err = ct.run("include %s\n" % os.path.join(ROOT, "examples", "beam", "in.beam"),
                     self.work, variables={"root": ROOT, "data": prefix, "size": "D9"},
                     expect_error=True)
        self.assertIn("could not be generated", err)
        self.assertIn(prefix, err)


if __name__ == "__main__":
    unittest.main()
