"""Levenberg-Marquardt calibration driver on cheap simulators with known answers.

Run: cd tests/tools && PYTHONPATH=../../tools /usr/bin/python3 -m unittest -v test_calibrate
"""

import json
import math
import os
import subprocess
import sys
import tempfile
import unittest

HERE = os.path.dirname(os.path.abspath(__file__))
TOOLS = os.path.normpath(os.path.join(HERE, "..", "..", "tools"))
if TOOLS not in sys.path:
    sys.path.insert(0, TOOLS)

from cdem import calibrate as cal  # noqa: E402

TRUE = {"sigma_t": 8.0e6, "C": 51.3e6}


def strength_model(p):
    """Analytic stand-in for a DEM specimen: compressive and tensile strength
    as smooth, coupled functions of bond tensile strength and cohesion."""
    st, C = p["sigma_t"], p["C"]
    fc = 1.1 * C ** 0.85 * st ** 0.15 * (1.0 + 0.2 * math.tanh(st / C))
    ft = 0.42 * st * (1.0 + 0.15 * C / (C + 4.0 * st))
    return {"cube.strength": fc, "tension.strength": ft}


def targets_for(model, params):
    q = model(params)
    return [cal.Target(k, v) for k, v in sorted(q.items())]


FAKE_LMP = r'''#!/usr/bin/python3
# fake LAMMPS: parses -in/-var like lmp, evaluates the analytic model, writes results.txt
import math, os, sys
args = sys.argv[1:]
v = {}
i = 0
while i < len(args):
    if args[i] == "-var":
        v[args[i + 1]] = args[i + 2]; i += 3
    elif args[i] in ("-in", "-log", "-screen"):
        i += 2
    else:
        i += 1
st, C = float(v["sigma_t"]), float(v["C"])
scale = float(v.get("scale", 1.0))
fc = 1.1 * C ** 0.85 * st ** 0.15 * (1.0 + 0.2 * math.tanh(st / C))
ft = 0.42 * st * (1.0 + 0.15 * C / (C + 4.0 * st))
with open(os.path.join(v.get("outdir", "."), "results.txt"), "w") as fh:
    fh.write("# results of a fake run\nstrength %.12g\ntension %.12g\nmaterial M02\n"
             % (fc * scale, ft * scale))
'''

TARGETS_CSV = """material,test,quantity,unit,lab_mean,lab_sd,study_model
M02,compression_cube40,strength,MPa,64.9,1.34,66.3
M02,bending_prism40x40x160,peak_force,kN,2.40,0.05,2.37
first_mortar,direct_tension,displacement_at_peak,um,29.0,2.8,28.3
M02,compression,E,GPa,25.1,0.31,25.1
"""


class TestLattice(unittest.TestCase):
    def test_hexagonal_start(self):
        E, nu = 25.1e9, 0.2
        kn, ks, kap = cal.hexagonal_lattice_stiffness(E, nu)
        self.assertAlmostEqual(kn, E / (math.sqrt(3) * 0.8), places=0)
        self.assertAlmostEqual(ks, E * 0.4 / (math.sqrt(3) * 0.96), places=0)
        self.assertAlmostEqual(kap, (1 + nu) / (1 - 3 * nu), places=12)
        E2, nu2 = cal.lattice_elastic_constants(kn, ks)
        self.assertAlmostEqual(E2 / E, 1.0, places=12)
        self.assertAlmostEqual(nu2, nu, places=12)
        with self.assertRaises(ValueError):
            cal.hexagonal_lattice_stiffness(E, 0.34)


class TestTransforms(unittest.TestCase):
    def test_round_trip_and_bounds(self):
        for p in (cal.Parameter("a", 3.0), cal.Parameter("b", 3.0, 1.0, 10.0),
                  cal.Parameter("c", -2.0, scale="linear"),
                  cal.Parameter("d", 0.3, 0.0, 1.0, scale="linear")):
            for v in (p.initial, p.initial * 1.5 if p.upper is None else 0.5 * (p.initial + p.upper)):
                self.assertAlmostEqual(p.from_internal(p.to_internal(v)), v, places=9)
            if p.bounded:
                for u in (-50.0, 50.0, 0.0):
                    self.assertTrue(p.lower <= p.from_internal(u) <= p.upper)
            # the finite-difference step changes the parameter by ~5 %
            u = p.to_internal(p.initial)
            rel = abs(p.from_internal(u + p.internal_step(u)) / p.initial - 1.0)
            self.assertAlmostEqual(rel, 0.05, delta=0.01)
        with self.assertRaises(ValueError):
            cal.Parameter("e", 20.0, 1.0, 10.0)

    def test_expressions(self):
        out = cal.evaluate_expressions({"itz_E": "0.8*mortar_E", "x": "sqrt(itz_E)", "y": 3},
                                       {"mortar_E": 100.0})
        self.assertEqual(out, {"itz_E": 80.0, "x": math.sqrt(80.0), "y": 3})
        with self.assertRaises(Exception):
            cal.evaluate_expressions({"z": "__import__('os')"}, {})


class TestLM(unittest.TestCase):
    def test_recovers_known_parameters(self):
        sim = cal.FunctionSimulator(strength_model)
        params = [cal.Parameter("sigma_t", 4.0e6), cal.Parameter("C", 100e6)]
        res = cal.calibrate(sim, params, targets_for(strength_model, TRUE), max_evals=40)
        self.assertTrue(res["success"], res["message"])
        for k, v in TRUE.items():
            self.assertAlmostEqual(res["params"][k] / v, 1.0, delta=1e-3)
        self.assertLessEqual(res["n_sims"], 25)
        self.assertEqual(res["n_sims"], sim.calls)       # cache: no repeated runs
        kinds = [h["kind"] for h in res["history"]]
        self.assertEqual(kinds[:3], ["point", "jacobian", "jacobian"])

    def test_bounded_start_and_tolerance_stop(self):
        sim = cal.FunctionSimulator(strength_model)
        params = [cal.Parameter("sigma_t", 3.0e6, 1e6, 2e7),
                  cal.Parameter("C", 150e6, 1e7, 3e8)]
        res = cal.calibrate(sim, params, targets_for(strength_model, TRUE), max_evals=40,
                            tol=1e-3)
        self.assertTrue(res["success"])
        self.assertTrue(res["message"].startswith("all relative residuals"))
        self.assertTrue(all(abs(r) <= 1e-3 for r in res["residuals"].values()))
        self.assertLess(res["n_sims"], 30)

    def test_bounds_hold_when_target_is_outside(self):
        sim = cal.FunctionSimulator(lambda p: {"q": p["x"] ** 2, "q2": p["x"]})
        res = cal.calibrate(sim, [cal.Parameter("x", 2.0, 1.0, 3.0)],
                            [cal.Target("q", 16.0), cal.Target("q2", 4.0)], max_evals=30)
        self.assertLessEqual(res["params"]["x"], 3.0)
        self.assertGreater(res["params"]["x"], 2.9)

    def test_fixed_derived_budget_failure(self):
        seen = []

        def model(p):
            seen.append(dict(p))
            if p["sigma_t"] > 7.9e6 and p["sigma_t"] < 7.95e6:
                raise RuntimeError("lost atoms")
            return strength_model({"sigma_t": p["sigma_t"], "C": p["itz_C"] / p["frac"]})
        sim = cal.FunctionSimulator(model)
        res = cal.calibrate(sim, [cal.Parameter("sigma_t", 4e6), cal.Parameter("mortar_C", 1e8)],
                            targets_for(strength_model, TRUE), fixed={"frac": 0.8},
                            derived={"itz_C": "frac*mortar_C"}, max_evals=5)
        self.assertEqual(res["n_sims"], 5)
        self.assertIn("budget", res["message"])
        self.assertAlmostEqual(seen[0]["itz_C"], 0.8e8)
        self.assertEqual(seen[0]["frac"], 0.8)


class TestDeckSimulator(unittest.TestCase):
    def setUp(self):
        self.tmp = tempfile.TemporaryDirectory()
        self.d = self.tmp.name
        self.lmp = os.path.join(self.d, "fake_lmp")
        with open(self.lmp, "w") as fh:
            fh.write(FAKE_LMP)
        os.chmod(self.lmp, 0o755)
        self.deck = os.path.join(self.d, "in.test")
        with open(self.deck, "w") as fh:
            fh.write("# a deck\n")

    def tearDown(self):
        self.tmp.cleanup()

    def test_command_line(self):
        s = cal.DeckSimulator(self.deck, lmp="/opt/lmp -sf omp", np=4, vars={"size": "D1"},
                              workdir=os.path.join(self.d, "w"), name="cube",
                              var_map={"sigma_t": "st"})
        cmd = s.command({"sigma_t": 8e6, "C": 5.13e7}, "/x/run")
        self.assertEqual(cmd[:6], ["mpirun", "-np", "4", "/opt/lmp", "-sf", "omp"])
        self.assertEqual(cmd[6:8], ["-in", os.path.abspath(self.deck)])
        joined = " ".join(cmd)
        for part in ("-var size D1", "-var st 8000000", "-var C 51300000",
                     "-var outdir /x/run", "-log log.lammps", "-screen none"):
            self.assertIn(part, joined)

    def test_runs_and_reads_results(self):
        s = cal.DeckSimulator(self.deck, lmp=self.lmp, mpirun=None,
                              workdir=os.path.join(self.d, "w"), name="cube",
                              vars={"scale": 2.0})
        q = s({"sigma_t": 8e6, "C": 5.13e7})
        ref = strength_model({"sigma_t": 8e6, "C": 5.13e7})
        self.assertAlmostEqual(q["cube.strength"] / (2 * ref["cube.strength"]), 1, places=9)
        self.assertNotIn("cube.material", q)                 # non-numeric dropped
        self.assertTrue(os.path.exists(os.path.join(self.d, "w", "cube_0001", "command.txt")))
        with self.assertRaises(cal.SimulationError):
            cal.DeckSimulator(self.deck, lmp="/bin/false", mpirun=None,
                              workdir=os.path.join(self.d, "w"), name="bad")({})

    def test_config_driver_end_to_end(self):
        with open(os.path.join(self.d, "targets.csv"), "w") as fh:
            fh.write(TARGETS_CSV)
        q = strength_model(TRUE)
        cfg = {
            "root": ".", "lmp": self.lmp, "mpirun": "", "workdir": "runs",
            "targets_csv": "targets.csv", "max_evals": 30,
            "resolution": {"r_min_m": 2.5e-4, "r_max_m": 5e-4},
            "phases": [{
                "name": "mortar",
                "start": {"E": "target:cube.E", "nu": 0.2},
                "parameters": [{"name": "sigma_t", "initial": 4e6, "lower": 1e6, "upper": 1e8},
                               {"name": "C", "initial": "2*sigma_t_guess", "scale": "log"}],
                "fixed": {"sigma_t_guess": 5e7, "material": "M02"},
                "derived": {},
                "decks": [{"name": "cube", "deck": "in.test"}],
                "targets": [
                    {"key": "cube.strength", "value": q["cube.strength"]},
                    {"key": "cube.tension", "value": q["tension.strength"]},
                    {"key": "cube.E", "material": "M02", "test": "compression",
                     "quantity": "E", "weight": 0.0}]
            }]}
        cpath = os.path.join(self.d, "cfg.json")
        with open(cpath, "w") as fh:
            json.dump(cfg, fh)
        # dry run through the command-line tool: nothing is run
        p = subprocess.run([sys.executable, os.path.join(TOOLS, "calibrate"), cpath,
                            "--dry-run"], capture_output=True, text=True, timeout=60)
        self.assertEqual(p.returncode, 0, p.stderr)
        self.assertIn("k_n = 1.81144e+10", p.stdout)
        self.assertIn("-var sigma_t 4000000", p.stdout)
        self.assertIn("2.51e+10", p.stdout)                  # GPa -> Pa from the CSV
        self.assertFalse(os.path.exists(os.path.join(self.d, "runs")))
        # real run (fake lmp): recovers the parameters
        res = cal.run_config(cpath, verbose=False, out=lambda *a: None)
        ph = res["phases"][0]
        self.assertTrue(ph["success"], ph["message"])
        self.assertAlmostEqual(ph["params"]["sigma_t"] / TRUE["sigma_t"], 1, delta=2e-3)
        self.assertAlmostEqual(ph["params"]["C"] / TRUE["C"], 1, delta=2e-3)
        with open(os.path.join(self.d, "runs", "calibrated.json")) as fh:
            saved = json.load(fh)
        self.assertEqual(saved["resolution"]["r_max_m"], 5e-4)
        self.assertTrue(os.path.exists(os.path.join(self.d, "runs", "mortar", "evaluations.csv")))

    def test_targets_csv_units(self):
        path = os.path.join(self.d, "t.csv")
        with open(path, "w") as fh:
            fh.write(TARGETS_CSV)
        t = cal.load_targets_csv(path)
        self.assertAlmostEqual(t[("M02", "compression_cube40", "strength")]["value"], 64.9e6)
        self.assertAlmostEqual(t[("M02", "bending_prism40x40x160", "peak_force")]["value"], 2400)
        self.assertAlmostEqual(t[("first_mortar", "direct_tension",
                                  "displacement_at_peak")]["value"], 29e-6)
        self.assertAlmostEqual(t[("M02", "compression", "E")]["sd"], 0.31e9)


class TestDefaultConfig(unittest.TestCase):
    def test_dry_run_default(self):
        # the project's own copy of the targets: the default configuration needs nothing else
        self.assertTrue(os.path.exists(os.path.join(TOOLS, "..", "potentials",
                                                    "calibration_targets.csv")))
        p = subprocess.run([sys.executable, os.path.join(TOOLS, "calibrate"), "--dry-run"],
                           capture_output=True, text=True, timeout=60)
        self.assertEqual(p.returncode, 0, p.stderr)
        for phase in ("mortar", "aggregate", "itz_C05", "itz_C20"):
            self.assertIn("== phase " + phase, p.stdout)
        self.assertIn("itz_E = itz_fraction*mortar_E", p.stdout)


if __name__ == "__main__":
    unittest.main()
