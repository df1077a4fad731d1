"""Bad input is refused with a message naming the bad value and a non-zero exit
(never a traceback, never a silently wrong result): tools/postprocess,
tools/calibrate, examples/calibration/derive.py (issue 15).

Run: cd tests/tools && PYTHONPATH=../../tools /usr/bin/python3 -m unittest -v test_bad_input
"""

import contextlib
import io
import json
import math
import os
import re
import runpy
import subprocess
import sys
import tempfile
import traceback
import unittest
import warnings

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.normpath(os.path.join(HERE, "..", ".."))
TOOLS = os.path.join(ROOT, "tools")
if TOOLS not in sys.path:
    sys.path.insert(0, TOOLS)

from cdem.post import analysis as an  # noqa: E402
from cdem import calibrate as cal  # noqa: E402
from cdem.post import lammps_io as lio  # noqa: E402
from cdem.errors import InputError, InputWarning  # noqa: E402

PY = sys.executable
POST = os.path.join(TOOLS, "postprocess")
CALIB = os.path.join(TOOLS, "calibrate")
DERIVE = os.path.join(ROOT, "examples", "calibration", "derive.py")
ENV = dict(os.environ, MPLBACKEND="Agg", CDEM_TARGETS="")

META = "D 0.1\nL 0.35\nS 0.3\na0 0.02\nb 0.1\nrho 2400\ngravity 0\n"


def curve_text(mode="ok", n=60):
    """A force-CMOD curve (N, m) of a 6.8 kN beam; `mode` spoils it."""
    lines = ["# step time disp force cmod"]
    for i in range(n):
        F = 6800.0 * math.sin(math.pi * i / (n + 10))
        if mode == "inf" and i == 30:
            F = float("inf")
        if mode == "nan" and i == 30:
            F = float("nan")
        if mode == "spike" and i == 12:
            F = 1e30
        if mode == "flipped":
            F = -F
        lines.append("%d %g %g %s %g" % (i * 100, i * 1e-5, i * 1e-6,
                                          repr(F) if not math.isfinite(F) else "%.10g" % F,
                                          i * 2e-7))
    return "\n".join(lines) + "\n"


def write(path, text):
    os.makedirs(os.path.dirname(path), exist_ok=True)
    with open(path, "w") as fh:
        fh.write(text)
    return path


class Result:
    def __init__(self, returncode, stdout, stderr):
        self.returncode, self.stdout, self.stderr = returncode, stdout, stderr


def run(*cmd, sub=False, timeout=60):
    """Run a command-line tool (script path + arguments).  ``sub``: as a real
    subprocess; else in this interpreter with runpy (the same ``__main__`` code,
    without paying the numpy/scipy/matplotlib start-up for every case; an
    uncaught exception becomes a traceback in stderr, exit code 1)."""
    if sub:
        return subprocess.run([PY] + list(cmd), capture_output=True, text=True, env=ENV,
                              timeout=timeout)
    out, err = io.StringIO(), io.StringIO()
    argv, env = sys.argv, dict(os.environ)
    sys.argv = list(cmd)
    os.environ.update(ENV)
    code = 0
    try:
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err), \
                warnings.catch_warnings():
            try:
                runpy.run_path(cmd[0], run_name="__main__")
            except SystemExit as e:
                code = e.code if isinstance(e.code, int) else (0 if e.code is None else 1)
                if not isinstance(e.code, (int, type(None))):
                    print(e.code, file=sys.stderr)
            except Exception:  # noqa: BLE001 - what the test must not see
                traceback.print_exc()
                code = 1
    finally:
        sys.argv = argv
        os.environ.clear()
        os.environ.update(env)
    return Result(code, out.getvalue(), err.getvalue())


class Refusal(unittest.TestCase):
    def setUp(self):
        self.tmp = tempfile.TemporaryDirectory()
        self.d = self.tmp.name

    def tearDown(self):
        self.tmp.cleanup()

    def assertRefused(self, p, *needles):
        """exit code != 0, every needle in stderr, no traceback."""
        self.assertNotEqual(p.returncode, 0, p.stdout + p.stderr)
        self.assertNotIn("Traceback", p.stderr)
        self.assertIn("error:", p.stderr)
        for n in needles:
            self.assertIn(n, p.stderr)


# --------------------------------------------------------------------------- postprocess

class TestPostprocessCurve(Refusal):
    def beam(self, mode="ok", meta=META, curve=None):
        o = os.path.join(self.d, mode)
        write(os.path.join(o, "meta.txt"), meta)
        write(os.path.join(o, "curve.txt"), curve if curve is not None else curve_text(mode))
        return o

    def test_good_curve_passes(self):
        o = self.beam("ok")
        p = run(POST, "curve", o)
        self.assertEqual(p.returncode, 0, p.stderr)
        s = lio.read_keyvalue(os.path.join(o, "summary.txt"))
        self.assertAlmostEqual(float(s["P0_max"]), 6800.0, delta=1.0)

    def test_inf_force(self):
        p = run(POST, "curve", self.beam("inf"), sub=True)
        self.assertRefused(p, "non-finite force inf", "data row 31", "step 3000")

    def test_nan_force(self):
        p = run(POST, "curve", self.beam("nan"))
        self.assertRefused(p, "non-finite force nan", "step 3000")

    def test_spike(self):
        o = self.beam("spike")
        p = run(POST, "curve", o, sub=True)
        self.assertRefused(p, "spike 1e+30", "step 1200", "100 x the median")
        self.assertFalse(os.path.exists(os.path.join(o, "summary.txt")))

    def test_flipped_sign(self):
        o = self.beam("flipped")
        p = run(POST, "curve", o, sub=True)
        self.assertRefused(p, "mostly negative", "min -6800", "+ in the loading sense")
        self.assertFalse(os.path.exists(os.path.join(o, "summary.txt")))

    def test_flipped_sign_brazilian(self):
        o = self.beam("flipped")
        p = run(POST, "brazilian", o, "--no-hondros")
        self.assertRefused(p, "mostly negative")

    def test_notch_deeper_than_beam(self):
        p = run(POST, "curve", self.beam("ok", META.replace("a0 0.02", "a0 0.1")), sub=True)
        self.assertRefused(p, "a0 = 0.1", "D = 0.1")
        p = run(POST, "curve", self.beam("ok"), "--a0", "0.15")
        self.assertRefused(p, "a0 = 0.15")

    def test_zero_thickness_and_depth(self):
        o = self.beam("ok")
        self.assertRefused(run(POST, "curve", o, "--b", "0"), "b = 0 must be > 0")
        self.assertRefused(run(POST, "curve", o, "--b", "-0.1"), "b = -0.1")
        self.assertRefused(run(POST, "curve", o, "--D", "-0.1"), "D = -0.1 must be > 0")
        self.assertRefused(run(POST, "curve", self.beam("ok", META.replace("D 0.1", "D 0"))),
                           "D = 0")

    def test_non_numeric_meta(self):
        p = run(POST, "curve", self.beam("ok", META.replace("b 0.1", "b thick")))
        self.assertRefused(p, "b = 'thick'")

    def test_header_only_and_empty_curve(self):
        p = run(POST, "curve", self.beam("hdr", curve="# step time disp force cmod\n"), sub=True)
        self.assertRefused(p, "no data rows")
        p = run(POST, "curve", self.beam("empty", curve=""))
        self.assertRefused(p, "empty file")
        p = run(POST, "curve", self.beam("noforce", curve="# step time disp\n0 0 0\n"))
        self.assertRefused(p, "no force column")
        p = run(POST, "curve", os.path.join(self.d, "missing"))
        self.assertRefused(p, "no curve.txt")

    def test_modulus_missing_column(self):
        o = self.beam("ok")
        p = run(POST, "modulus", o, "--height", "0.04", "--width", "0.04", "--b", "0.04",
                "--disp-col", "dsp")
        self.assertRefused(p, "no dsp column")
        p = run(POST, "modulus", o, "--height", "-0.04", "--width", "0.04", "--b", "0.04")
        self.assertRefused(p, "height = -0.04")

    def test_sizeeffect_csv(self):
        csv = write(os.path.join(self.d, "s.csv"), "D_mm,sigma_N_MPa\n100,4.1\n200,x\n400,3\n")
        self.assertRefused(run(POST, "sizeeffect", "--csv", csv), "row 3", "'x'")
        csv = write(os.path.join(self.d, "s2.csv"), "D_mm,sigma_N_MPa\n100,4.1\n200,-3.5\n")
        self.assertRefused(run(POST, "sizeeffect", "--csv", csv), "sigma_N[1]")

    def test_library_raises_input_error(self):
        with self.assertRaises(InputError):
            an.check_force_curve([1.0, 2.0, float("inf")])
        with self.assertRaises(InputError):
            an.check_force_curve([])
        with self.assertRaises(InputError):
            an.nominal_strength(1e3, 0.3, 0.1, 0.1, 0.1)
        with self.assertRaises(InputError):
            an.peak([])

    def test_spike_rule_spares_real_curves(self):
        # quiet start (exact zeros, a tiny blip), a sharp but real peak, noisy softening
        rng = np.random.default_rng(3)
        F = np.concatenate([np.zeros(10), [1e-6], np.zeros(5), np.linspace(0, 7e3, 30),
                            7e3 * np.exp(-np.linspace(0, 3, 60))])
        F += 5.0 * rng.standard_normal(F.size)
        self.assertEqual(an.find_spikes(F).size, 0)
        an.check_force_curve(F)
        G = F.copy()
        G[40] = 1e9
        self.assertEqual(an.find_spikes(G).tolist(), [40])


DUMP_HEAD = ("ITEM: TIMESTEP\n%d\nITEM: NUMBER OF ENTRIES\n%d\nITEM: BOX BOUNDS pp pp pp\n"
             "-0.2 0.2\n0 0.1\n-0.0005 0.0005\nITEM: ENTRIES time id1 id2 x y z mode energy\n")


def events_dump(cut=None):
    """Two complete snapshots and a third one; `cut` truncates the file: 'row' in
    the middle of a row, 'rows' one row short, 'header' inside the box bounds."""
    rows1 = ["0.001 1 2 0.0 0.02 0 1 1e-06\n", "0.0011 3 4 0.0 0.021 0 1 2e-06\n"]
    rows2 = ["0.0021 5 6 0.0 0.03 0 1 3e-06\n"]
    rows3 = ["0.0031 7 8 0.0 0.04 0 1 4e-06\n", "0.0032 9 10 0.0 0.041 0 1 5e-06\n"]
    text = DUMP_HEAD % (1000, 2) + "".join(rows1) + DUMP_HEAD % (2000, 1) + "".join(rows2)
    last = DUMP_HEAD % (3000, 2) + "".join(rows3)
    if cut == "row":
        last = last[:-12]
    elif cut == "rows":
        last = DUMP_HEAD % (3000, 2) + rows3[0]
    elif cut == "header":
        last = last[:last.index("0 0.1") + 3]
    return text + last


class TestTruncatedDump(Refusal):
    def test_reader_skips_incomplete_last_snapshot(self):
        for cut in ("row", "rows", "header"):
            p = write(os.path.join(self.d, "ev_%s.txt" % cut), events_dump(cut))
            with warnings.catch_warnings(record=True) as w:
                warnings.simplefilter("always")
                snaps = lio.read_dump_local(p)
            self.assertEqual([s.timestep for s in snaps], [1000, 2000], cut)
            self.assertTrue(any(issubclass(x.category, InputWarning)
                                and "timestep 3000" in str(x.message) for x in w), cut)
        p = write(os.path.join(self.d, "ev_full.txt"), events_dump())
        with warnings.catch_warnings():
            warnings.simplefilter("error")
            self.assertEqual(len(lio.read_dump_local(p)), 3)

    def test_corrupt_middle_is_an_error(self):
        text = events_dump().replace("0.0021 5 6 0.0 0.03 0 1 3e-06\n", "0.0021 5 6 0.0\n")
        p = write(os.path.join(self.d, "bad.txt"), text)
        with self.assertRaises(InputError) as cm:
            lio.read_dump_local(p)
        self.assertIn("timestep 2000", str(cm.exception))

    def test_postprocess_events_processes_the_rest(self):
        o = os.path.join(self.d, "run")
        write(os.path.join(o, "meta.txt"), META)
        write(os.path.join(o, "curve.txt"), curve_text())
        write(os.path.join(o, "events.txt"), events_dump("row"))
        p = run(POST, "events", o, sub=True)
        self.assertEqual(p.returncode, 0, p.stderr)
        self.assertNotIn("Traceback", p.stderr)
        self.assertIn("warning:", p.stderr)
        self.assertIn("timestep 3000", p.stderr)
        self.assertIn("incomplete", p.stderr)
        ev = np.genfromtxt(os.path.join(o, "events_classified.csv"), delimiter=",", names=True)
        self.assertEqual(len(np.atleast_1d(ev["time_s"])), 3)

    def test_curve_last_line_cut(self):
        o = os.path.join(self.d, "run")
        write(os.path.join(o, "meta.txt"), META)
        write(os.path.join(o, "curve.txt"), curve_text() + "6000 0.0006 6e-06 12")
        p = run(POST, "curve", o)
        self.assertEqual(p.returncode, 0, p.stderr)
        self.assertIn("no end of line", p.stderr)


# --------------------------------------------------------------------------- derive.py

class TestDerive(Refusal):
    def test_flipped_curve_writes_nothing(self):
        o = os.path.join(self.d, "prism")
        write(os.path.join(o, "meta.txt"), META)
        write(os.path.join(o, "curve.txt"), curve_text("flipped"))
        write(os.path.join(o, "results.txt"), "steps 100\n")
        p = run(DERIVE, "bending", o, sub=True)
        self.assertRefused(p, "mostly negative")
        self.assertEqual(lio.read_keyvalue(os.path.join(o, "results.txt")), {"steps": 100})
        self.assertRefused(run(DERIVE, "bendin", o), "unknown kind 'bendin'")

    def test_unfinished_run_writes_nothing(self):
        # a run paused at its checkpoint (-var wall_limit) has no results.txt yet
        o = os.path.join(self.d, "paused")
        write(os.path.join(o, "meta.txt"), META)
        write(os.path.join(o, "curve.txt"), curve_text("ok"))
        self.assertRefused(run(DERIVE, "bending", o, sub=True), "the run has not finished")
        self.assertFalse(os.path.exists(os.path.join(o, "results.txt")))

    def test_declared_keys_match_what_is_written(self):
        """derive.py's DECK_RESULTS (used by calibrate's config check) lists what the
        prints of uniaxial.lmp / tpb_results.lmp and derive.py itself write."""
        from cdem.post import derive      # the library behind DERIVE

        def printed(name):
            with open(os.path.join(ROOT, "examples", "common", name)) as fh:
                text = fh.read()
            keys = set()
            for m in re.finditer(r'print """(.*?)"""([^\n]*)', text, re.S):
                if "results.txt" in m.group(2):
                    keys |= {ln.split()[0] for ln in m.group(1).splitlines()
                             if ln.strip() and not ln.startswith("#")}
            return keys
        self.assertEqual(set(derive.UNIAXIAL_KEYS) | set(derive.TEXT_KEYS),
                         printed("uniaxial.lmp"))
        self.assertEqual(set(derive.TPB_KEYS) | set(derive.TEXT_KEYS),
                         printed("tpb_results.lmp"))
        with open(derive.__file__) as fh:
            src = fh.read()
        written = set(re.findall(r'out\["(\w+)"\]\s*=', src))
        self.assertEqual(written, set().union(*derive.DERIVED_KEYS.values()))
        for deck, (kind, keys) in derive.DECK_RESULTS.items():
            path = os.path.join(os.path.dirname(DERIVE), deck)
            with open(path) as fh:
                text = fh.read()
            called = re.findall(r"derive\.py (\w+)", text)
            if not called:         # bending: called from tpb_results.lmp
                called = ["bending"]
            self.assertEqual(called, [kind], deck)


# --------------------------------------------------------------------------- calibrate

FAKE_LMP = r'''#!/usr/bin/python3
import os, sys
a = sys.argv[1:]
v = {a[i + 1]: a[i + 2] for i in range(len(a) - 2) if a[i] == "-var"}
with open(os.path.join(v.get("outdir", "."), "results.txt"), "w") as fh:
    fh.write("strength %s\n" % v.get("strength_out", "3e6"))
    if v.get("write_E", "1") == "1":
        fh.write("E %g\n" % (1e4 * float(v["x"])))
'''


def repo_config(**phase_changes):
    """A one-phase configuration on the repository's decks (dry run only)."""
    ph = {
        "name": "mortar",
        "parameters": [{"name": "mortar_E", "initial": 18e9, "lower": 2e9, "upper": 2e11}],
        "fixed": {"material": "M02"},
        "derived": {"pb_Eb_1": "mortar_E", "ct_E_1": "mortar_E"},
        "decks": [{"name": "cube40", "deck": "examples/calibration/in.compression",
                   "vars": {"root": "{root}", "specimen": "cube40"}}],
        "targets": [{"key": "cube40.strength", "value": 64.9e6},
                    {"key": "cube40.E", "value": 25.1e9, "weight": 0.5}]}
    ph.update(phase_changes)
    return {"root": ROOT, "lmp": "lmp", "workdir": "runs", "phases": [ph]}


class TestCalibrateConfig(Refusal):
    def dry(self, cfg, raw=None, sub=False):
        path = os.path.join(self.d, "cfg.json")
        write(path, raw if raw is not None else json.dumps(cfg))
        return run(CALIB, path, "--dry-run", sub=sub)

    def test_good_config_passes(self):
        p = self.dry(repo_config())
        self.assertEqual(p.returncode, 0, p.stderr)
        self.assertIn("-var pb_Eb_1 18000000000", p.stdout)

    def test_empty_and_broken_files(self):
        self.assertRefused(self.dry(None, "", sub=True), "is empty")
        self.assertRefused(self.dry(None, "{\"phases\": [}"), "not valid JSON", "line 1")
        self.assertRefused(self.dry(None, "[1, 2]"), "expected a JSON object")
        self.assertRefused(self.dry({}), "'phases' missing")
        self.assertRefused(run(CALIB, os.path.join(self.d, "nope.json"), "--dry-run"),
                           "nope.json")

    def test_misspelt_keys(self):
        cfg = repo_config()
        cfg["phase"] = cfg.pop("phases")
        self.assertRefused(self.dry(cfg, sub=True), "unknown key 'phase'",
                           "did you mean 'phases'")
        cfg = repo_config()
        cfg["phases"][0]["parameter"] = cfg["phases"][0].pop("parameters")
        self.assertRefused(self.dry(cfg), "unknown key 'parameter'")
        cfg = repo_config()
        del cfg["phases"][0]["parameters"][0]["initial"]
        self.assertRefused(self.dry(cfg), "'initial' missing")

    def test_unknown_material_variable(self):
        p = self.dry(repo_config(derived={"pb_Eb1": "mortar_E"}))
        self.assertRefused(p, "'pb_Eb1'", "potentials/*.params", "did you mean 'pb_Eb_1'")
        p = self.dry(repo_config(fixed={"material": "M2"}))
        self.assertRefused(p, "material 'M2'", "M02")

    def test_unknown_name_in_expression(self):
        p = self.dry(repo_config(derived={"pb_Eb_1": "mortar_e"}))
        self.assertRefused(p, "'mortar_e'", "did you mean 'mortar_E'")

    def test_target_not_written_by_the_deck(self):
        p = self.dry(repo_config(targets=[{"key": "cube40.strenght", "value": 64.9e6}]), sub=True)
        self.assertRefused(p, "'strenght'", "in.compression", "did you mean 'strength'")
        p = self.dry(repo_config(targets=[{"key": "cube.strength", "value": 64.9e6}]))
        self.assertRefused(p, "no deck 'cube'", "cube40")
        p = self.dry(repo_config(targets=[{"key": "strength", "value": 64.9e6}]))
        self.assertRefused(p, "'strength'", "<deck name>.<quantity>")

    def test_weights(self):
        for w, needle in ((-1, "weight = -1"), ("heavy", "weight = 'heavy'"),
                          (float("nan"), "weight = nan")):
            t = [{"key": "cube40.strength", "value": 64.9e6, "weight": w}]
            self.assertRefused(self.dry(repo_config(targets=t)), needle)
        t = [{"key": "cube40.strength", "value": 64.9e6, "weight": 0}]
        self.assertRefused(self.dry(repo_config(targets=t)), "weight 0")

    def test_missing_deck_file(self):
        d = [{"name": "cube40", "deck": "examples/calibration/in.compresion"}]
        self.assertRefused(self.dry(repo_config(decks=d)), "in.compresion not found")

    def test_bad_numbers(self):
        cfg = repo_config()
        cfg["np"] = 0
        self.assertRefused(self.dry(cfg), "np = 0")
        p = self.dry(repo_config(parameters=[{"name": "mortar_E", "initial": 1e12,
                                              "lower": 2e9, "upper": 2e11}]))
        self.assertRefused(p, "initial 1e+12 outside")
        cfg = repo_config()
        cfg["phases"][0]["start"] = {"E": "target:cube40.e"}
        self.assertRefused(self.dry(cfg), "target:cube40.e", "no such target")

    def test_targets_csv_missing_row(self):
        csv = write(os.path.join(self.d, "t.csv"),
                    "material,test,quantity,unit,lab_mean,lab_sd,study_model\n"
                    "M02,compression,E,GPa,25.1,0.31,25.1\n")
        cfg = repo_config(targets=[{"key": "cube40.strength", "material": "M02",
                                    "test": "compression_cube40", "quantity": "strength"}])
        cfg["targets_csv"] = csv
        self.assertRefused(self.dry(cfg), "no row M02,compression_cube40,strength")


class TestCalibrateMissingValue(Refusal):
    """A NaN or missing simulated quantity fails the phase, naming it."""

    def config(self, **deck_vars):
        lmp = write(os.path.join(self.d, "fake_lmp"), FAKE_LMP)
        os.chmod(lmp, 0o755)
        write(os.path.join(self.d, "in.test"), "# a deck\n")
        cfg = {"root": ".", "lmp": lmp, "mpirun": "", "workdir": "runs", "max_evals": 10,
               "phases": [{
                   "name": "p1",
                   "parameters": [{"name": "x", "initial": 2.0e6}],
                   "decks": [{"name": "cube", "deck": "in.test", "vars": deck_vars}],
                   "targets": [{"key": "cube.strength", "value": 3e6},
                               {"key": "cube.E", "value": 3e10}]}]}
        path = os.path.join(self.d, "cfg.json")
        write(path, json.dumps(cfg))
        return path

    def test_nan_value_fails_the_phase(self):
        p = run(CALIB, self.config(strength_out="nan"), "--quiet", sub=True)
        self.assertEqual(p.returncode, 1, p.stdout + p.stderr)
        self.assertNotIn("Traceback", p.stderr)
        self.assertIn("cube.strength (nan)", p.stderr)
        self.assertIn("phase p1 failed", p.stderr)
        with open(os.path.join(self.d, "runs", "calibrated.json")) as fh:
            ph = json.load(fh)["phases"][0]
        self.assertFalse(ph["success"])
        self.assertEqual(ph["n_sims"], 1)              # stopped at the start point
        self.assertNotIn("gtol", ph["message"])

    def test_missing_value_fails_the_phase(self):
        p = run(CALIB, self.config(write_E=0), "--quiet")
        self.assertEqual(p.returncode, 1, p.stdout + p.stderr)
        self.assertNotIn("Traceback", p.stderr)
        self.assertIn("cube.E (missing)", p.stderr)

    def test_good_values_still_converge(self):
        # sanity: the same setup with all values converges (E = 1e4 x -> x = 3e6)
        cfg = self.config()
        res = cal.run_config(cfg, verbose=False, out=lambda *a: None)
        self.assertIsNone(res["phases"][0]["failure"])

    def test_in_process_calibrate_reports_failure(self):
        sim = cal.FunctionSimulator(lambda p: {"q": p["x"], "r": float("nan")})
        res = cal.calibrate(sim, [cal.Parameter("x", 2.0)],
                            [cal.Target("q", 3.0), cal.Target("r", 1.0)], max_evals=10)
        self.assertFalse(res["success"])
        self.assertIn("r (nan)", res["failure"])


if __name__ == "__main__":
    unittest.main()
