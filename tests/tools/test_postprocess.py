"""Post-processing tools on synthetic input with known answers.

Run: cd tests/tools && PYTHONPATH=../../tools /usr/bin/python3 -m unittest -v test_postprocess
"""

import csv
import math
import os
import subprocess
import sys
import tempfile
import unittest

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
TOOLS = os.path.normpath(os.path.join(HERE, "..", "..", "tools"))
if TOOLS not in sys.path:
    sys.path.insert(0, TOOLS)

from cdem.post import analysis as an  # noqa: E402
from cdem.post import lammps_io as lio  # noqa: E402

# --- fixtures in the exact layout LAMMPS 4Feb2025 writes ----------------------

DUMP_CUSTOM = """\
ITEM: TIMESTEP
0
ITEM: NUMBER OF ATOMS
3
ITEM: BOX BOUNDS pp pp pp
-2.0000000000000001e-01 2.0000000000000001e-01
0.0000000000000000e+00 1.0000000000000001e-01
-5.0000000000000001e-04 5.0000000000000001e-04
ITEM: ATOMS id mol type x y z radius vx vy fx fy c_s[1] c_s[2] c_s[4]
1 0 1 -0.1 0.01 0 0.0005 0 0 0 0 -1.5e-05 2.5e-06 0
2 0 1 0 0.02 0 0.00025 1e-05 -2e-05 0.1 -0.2 3e-06 -1e-06 4e-07
3 7 3 0.1 0.03 0 0.0004 0 0 0 0 0 0 0
ITEM: TIMESTEP
5000
ITEM: NUMBER OF ATOMS
2
ITEM: BOX BOUNDS xy xz yz pp pp pp
-2.0000000000000001e-01 2.0000000000000001e-01 0.0000000000000000e+00
0.0000000000000000e+00 1.0000000000000001e-01 0.0000000000000000e+00
-5.0000000000000001e-04 5.0000000000000001e-04 0.0000000000000000e+00
ITEM: ATOMS id mol type x y z radius vx vy fx fy c_s[1] c_s[2] c_s[4]
2 0 1 0 0.0201 0 0.00025 1e-05 -2e-05 0.1 -0.2 3e-06 -1e-06 4e-07
1 0 1 -0.1 0.0101 0 0.0005 0 0 0 0 -1.5e-05 2.5e-06 0
"""

DUMP_LOCAL = """\
ITEM: TIME
0.0000000000000000
ITEM: TIMESTEP
0
ITEM: NUMBER OF ENTRIES
0
ITEM: BOX BOUNDS pp pp pp
-2.0000000000000001e-01 2.0000000000000001e-01
0.0000000000000000e+00 1.0000000000000001e-01
-5.0000000000000001e-04 5.0000000000000001e-04
ITEM: ENTRIES time id1 id2 x y z mode energy
ITEM: TIME
1.0000000000000000e-03
ITEM: TIMESTEP
1000
ITEM: NUMBER OF ENTRIES
2
ITEM: BOX BOUNDS pp pp pp
-2.0000000000000001e-01 2.0000000000000001e-01
0.0000000000000000e+00 1.0000000000000001e-01
-5.0000000000000001e-04 5.0000000000000001e-04
ITEM: ENTRIES time id1 id2 x y z mode energy
0.00095 12 13 0.0001 0.0205 0 3 0
0.00098 12 13 0.0001 0.0205 0 4 2.5e-05
ITEM: TIME
2.0000000000000000e-03
ITEM: TIMESTEP
2000
ITEM: NUMBER OF ENTRIES
1
ITEM: BOX BOUNDS pp pp pp
-2.0000000000000001e-01 2.0000000000000001e-01
0.0000000000000000e+00 1.0000000000000001e-01
-5.0000000000000001e-04 5.0000000000000001e-04
ITEM: ENTRIES time id1 id2 x y z mode energy
0.0015 40 41 -0.0003 0.0241 0 1 1.25e-06
"""

FIX_PRINT = """\
# step time disp force cmod ke
0 0 0 0 0 0
100 1e-05 2e-08 150.5 1e-09 1e-12
200 2e-05 4e-08 301 2e-09 2e-12
"""

LOG = """\
LAMMPS (4 Feb 2025)
Per MPI rank memory allocation (min/avg/max) = 5.1 | 5.1 | 5.1 Mbytes
   Step          Temp          E_pair         Press
         0   0              0              0
       100   1.5            -2.25          3e-05
WARNING: something harmless (src/x.cpp:1)
       200   1.25           -2.5           4e-05
Loop time of 0.5 on 2 procs for 200 steps with 100 atoms

Per MPI rank memory allocation (min/avg/max) = 5.1 | 5.1 | 5.1 Mbytes
   Step          Temp
       200   1.25
       300   1
Loop time of 0.2 on 2 procs for 100 steps with 100 atoms
"""


def write(path, text):
    with open(path, "w") as fh:
        fh.write(text)
    return path


class TestReaders(unittest.TestCase):
    def setUp(self):
        self.tmp = tempfile.TemporaryDirectory()
        self.d = self.tmp.name

    def tearDown(self):
        self.tmp.cleanup()

    def test_dump_custom(self):
        p = write(os.path.join(self.d, "atoms.txt"), DUMP_CUSTOM)
        snaps = lio.read_dump_custom(p)
        self.assertEqual(len(snaps), 2)
        s0, s1 = snaps
        self.assertEqual(s0.timestep, 0)
        self.assertEqual(s0.count, 3)
        self.assertEqual(s0.columns[-3:], ["c_s[1]", "c_s[2]", "c_s[4]"])
        self.assertEqual(s0["id"].dtype.kind, "i")
        self.assertEqual(s0["mol"].tolist(), [0, 0, 7])
        self.assertEqual(s0["type"].tolist(), [1, 1, 3])
        np.testing.assert_allclose(s0["radius"], [0.0005, 0.00025, 0.0004])
        np.testing.assert_allclose(s0["c_s[1]"], [-1.5e-05, 3e-06, 0])
        np.testing.assert_allclose(s0.bounds[0], [-0.2, 0.2])
        self.assertEqual(s0.box_style, "pp pp pp")
        self.assertEqual(s1.timestep, 5000)
        self.assertEqual(s1.box.shape, (3, 3))
        self.assertTrue(s1.box_style.startswith("xy xz yz"))
        self.assertEqual(s1["id"].tolist(), [2, 1])
        sub = s0.select(s0["type"] == 1)
        self.assertEqual(sub.count, 2)
        self.assertEqual(lio.nearest_snapshot(snaps, 4000).timestep, 5000)

    def test_dump_local_and_concat(self):
        p = write(os.path.join(self.d, "events.txt"), DUMP_LOCAL)
        snaps = lio.read_dump_local(p)
        self.assertEqual([s.count for s in snaps], [0, 2, 1])
        self.assertEqual(snaps[0].label, "ENTRIES")
        self.assertEqual(snaps[0].columns, ["time", "id1", "id2", "x", "y", "z", "mode", "energy"])
        self.assertEqual(len(snaps[0]["energy"]), 0)
        self.assertAlmostEqual(snaps[1].time, 1e-3)
        self.assertEqual(snaps[1]["mode"].tolist(), [3, 4])
        ev = lio.concat_snapshots(snaps, dedupe=True)
        self.assertEqual(len(ev["time"]), 3)
        self.assertEqual(ev["timestep"].tolist(), [1000, 1000, 2000])
        # a cumulative dump (rows repeated) gives the same table
        ev2 = lio.concat_snapshots(snaps + snaps[1:2], dedupe=True)
        self.assertEqual(len(ev2["time"]), 3)

    def test_dump_pattern(self):
        body = DUMP_LOCAL.split("ITEM: TIME\n")
        write(os.path.join(self.d, "bonds.1000.txt"), "ITEM: TIME\n" + body[2])
        write(os.path.join(self.d, "bonds.200.txt"), "ITEM: TIME\n" + body[1])
        snaps = lio.read_dump_local(os.path.join(self.d, "bonds.*.txt"))
        self.assertEqual([s.timestep for s in snaps], [0, 1000])   # sorted by number

    def test_columns_log_keyvalue(self):
        c = lio.read_columns(write(os.path.join(self.d, "curve.txt"), FIX_PRINT))
        self.assertEqual(c.columns, ["step", "time", "disp", "force", "cmod", "ke"])
        self.assertEqual(c["step"].tolist(), [0, 100, 200])
        np.testing.assert_allclose(c["force"], [0, 150.5, 301])
        c2 = lio.read_columns(write(os.path.join(self.d, "c2.txt"),
                                    "# Fix print output for fix p\n1 2\n3 4\n"))
        self.assertEqual(c2.columns, ["col0", "col1"])
        runs = lio.read_thermo_log(write(os.path.join(self.d, "log.lammps"), LOG))
        self.assertEqual(len(runs), 2)
        self.assertEqual(runs[0]["Step"].tolist(), [0, 100, 200])
        np.testing.assert_allclose(runs[0]["E_pair"], [0, -2.25, -2.5])
        self.assertEqual(runs[1].columns, ["Step", "Temp"])
        kv = lio.read_keyvalue(write(os.path.join(self.d, "meta.txt"),
                                     "# beam\nD 0.1\nL 0.4\ngravity 0\nmaterial C10\n"))
        self.assertEqual(kv, {"D": 0.1, "L": 0.4, "gravity": 0, "material": "C10"})


class TestBeam(unittest.TestCase):
    def test_peak_selfweight_sigmaN(self):
        D, L, S, a0, b, rho = 0.1, 0.4, 0.3, 0.02, 0.1, 2318.0
        t = np.linspace(0, 1, 1001)
        F = 10e3 * np.exp(-((t - 0.3) / 0.1) ** 2)
        i, P0 = an.peak(F)
        self.assertEqual(i, 300)
        self.assertAlmostEqual(P0, 10e3)
        m = rho * b * D * L
        Pm, corr = an.corrected_peak_load(P0, S, L, D, b, rho, gravity=False)
        self.assertAlmostEqual(corr, (2 * S - L) / (2 * S) * m * 9.81, places=10)
        self.assertAlmostEqual(corr, m * 9.81 / 3.0, places=10)    # S = 3D, L = 4D
        self.assertAlmostEqual(Pm, 10e3 + 9.272 * 9.81 / 3, places=9)
        Pg, cg = an.corrected_peak_load(P0, S, L, D, b, rho, gravity=True)
        self.assertEqual((Pg, cg), (P0, 0.0))
        sN = an.nominal_strength(Pm, S, b, D, a0)
        self.assertAlmostEqual(sN, 3 * Pm * S / (2 * b * 0.08 ** 2))
        self.assertAlmostEqual(an.splitting_strength(1000.0, 0.11, 1.0),
                               2000.0 / (math.pi * 0.11))

    def test_chord_modulus_and_poisson(self):
        fc, e0 = 50e6, 2e-3             # Hognestad parabola
        eps = np.linspace(0, 3e-3, 30001)
        sig = fc * (2 * eps / e0 - (eps / e0) ** 2)
        sig[eps > e0] = fc * (1 - 0.15 * (eps[eps > e0] - e0) / 1e-3)
        s1 = fc * (2 * 5e-5 / e0 - (5e-5 / e0) ** 2)
        e2 = e0 * (1 - math.sqrt(0.6))
        E_exact = (0.4 * fc - s1) / (e2 - 5e-5)
        cm = an.chord_modulus(eps, sig)
        self.assertAlmostEqual(cm["E"] / E_exact, 1.0, places=6)
        self.assertAlmostEqual(cm["peak"], fc, places=0)
        # negative (compression-negative) data give the same modulus
        self.assertAlmostEqual(an.chord_modulus(-eps, -sig)["E"] / E_exact, 1.0, places=6)
        nu = 0.2
        lat = -nu * eps - 5.0 * eps ** 2          # nonlinear lateral strain
        nu_exact = nu + 5.0 * (e2 ** 2 - 5e-5 ** 2) / (e2 - 5e-5)
        self.assertAlmostEqual(an.poisson_ratio(eps, lat, sig), nu_exact, places=6)

    def test_load_stages(self):
        t = np.linspace(0, 1, 1001)
        F = np.where(t < 0.5, t / 0.5, np.maximum(0.0, 1 - (t - 0.5) / 0.5))
        st = {s["label"]: s for s in an.load_stages(F, np.arange(1001) * 10, t)}
        self.assertEqual(st["peak"]["index"], 500)
        self.assertEqual(st["pre40"]["index"], 200)
        self.assertEqual(st["pre80"]["index"], 400)
        self.assertEqual(st["post80"]["index"], 600)
        self.assertEqual(st["post36"]["index"], 820)
        self.assertEqual(st["post36"]["step"], 8200)
        self.assertAlmostEqual(st["post60"]["time"], 0.7)
        st2 = an.load_stages(F[:600], post=(0.8, 0.5))
        self.assertIsNone([s for s in st2 if s["label"] == "post50"][0]["index"])


class TestLEFM(unittest.TestCase):
    def test_g_ratio_check_value(self):
        g = an.g_tpb(0.2, 3.0)
        dg = an.dg_tpb(0.2, 3.0)
        self.assertAlmostEqual(g / dg, 0.180, delta=0.003)
        self.assertAlmostEqual(g / dg, 0.18004, delta=5e-5)

    def test_g_normalisation_and_derivative(self):
        a0 = 0.2
        # G = sigma_N^2 D g / E with sigma_N on the ligament (D - a0)^2
        k = an.k_tpb(a0, 3.0)
        self.assertAlmostEqual(an.g_tpb(a0, 3.0), (1 - a0) ** 4 * k ** 2, places=14)
        # derivative at fixed sigma_N (alpha0 fixed) against central differences
        h = 1e-6
        fd = (an.g_tpb(a0 + h, 3.0, a0) - an.g_tpb(a0 - h, 3.0, a0)) / (2 * h)
        self.assertAlmostEqual(an.dg_tpb(a0, 3.0) / fd, 1.0, places=7)
        # limits: edge crack in pure bending, 1.1215 sqrt(pi) = 1.988
        self.assertAlmostEqual(an.k_tpb(1e-8, 1e12) / math.sqrt(1e-8), 1.989, places=3)
        # S/D = 4 within 0.5 % of the ASTM E399 (Srawley) expression for a >= 0.2
        for a in (0.2, 0.3, 0.5, 0.7):
            f = (1.99 - a * (1 - a) * (2.15 - 3.93 * a + 2.7 * a * a)) / \
                ((1 + 2 * a) * (1 - a) ** 1.5) * math.sqrt(a)
            self.assertAlmostEqual(an.k_tpb(a, 4.0) / f, 1.0, delta=0.005)


class TestSizeEffect(unittest.TestCase):
    def test_bazant_fit_recovers_parameters(self):
        Bft, D0, E, ft = 4.0e6, 0.25, 30e9, 3.5e6
        D = np.array([0.1, 0.2, 0.4])
        sig = an.size_effect_law(D, Bft, D0)
        fit = an.size_effect_fit(D, sig, E=E, alpha0=0.2, span_ratio=3.0, ft=ft)
        self.assertTrue(fit["valid"])
        self.assertAlmostEqual(fit["Bft"] / Bft, 1.0, places=9)
        self.assertAlmostEqual(fit["D0"] / D0, 1.0, places=9)
        g0, dg0 = an.g_tpb(0.2), an.dg_tpb(0.2)
        A = 1.0 / (Bft ** 2 * D0)
        Gf = g0 / (A * E)
        self.assertAlmostEqual(fit["Gf"] / Gf, 1.0, places=9)
        self.assertAlmostEqual(fit["cf"] / (D0 * g0 / dg0), 1.0, places=9)
        self.assertAlmostEqual(fit["KIC"] / math.sqrt(E * Gf), 1.0, places=9)
        self.assertAlmostEqual(fit["lch"] / (E * Gf / ft ** 2), 1.0, places=9)
        np.testing.assert_allclose(fit["beta"], D / D0, rtol=1e-9)
        # LEFM consistency: sigma_N of a large beam -> K_IC / sqrt(D g0) ... (via cf)
        Dbig = 100.0
        s_lefm = math.sqrt(E * fit["Gf"] / (g0 * Dbig + dg0 * fit["cf"]))
        self.assertAlmostEqual(s_lefm / an.size_effect_law(Dbig, Bft, D0), 1.0, places=9)

    def test_bazant_fit_with_noise(self):
        rng = np.random.default_rng(1)
        D = np.repeat([0.1, 0.2, 0.4], 3)
        sig = an.size_effect_law(D, 4e6, 0.25) * (1 + 0.01 * rng.standard_normal(D.size))
        fit = an.size_effect_fit(D, sig)
        self.assertAlmostEqual(fit["Bft"] / 4e6, 1.0, delta=0.03)
        self.assertAlmostEqual(fit["D0"] / 0.25, 1.0, delta=0.3)
        self.assertIsNone(fit["Gf"])

    def test_aggregate_size_law(self):
        a0, Bft, n = 0.02, 3.8e6, 6.5
        d = np.array([0.002, 0.00525, 0.0105, 0.021])
        sig = an.aggregate_size_law(a0, d, Bft, n)
        fit = an.aggregate_size_fit(a0, d, sig)
        self.assertAlmostEqual(fit["n"] / n, 1.0, places=9)
        self.assertAlmostEqual(fit["Bft"] / Bft, 1.0, places=9)

    def test_brazilian_size_law(self):
        d = np.array([0.002, 0.00525, 0.0105, 0.021])
        sig = an.brazilian_size_law(d, 4.5e6, 0.003)
        fit = an.brazilian_size_fit(d, sig)
        self.assertAlmostEqual(fit["Bft"] / 4.5e6, 1.0, places=6)
        self.assertAlmostEqual(fit["d0"] / 0.003, 1.0, places=5)


class TestHondros(unittest.TestCase):
    def test_centre_closed_form(self):
        F, R, l = 1000.0, 0.055, 1.0
        a = math.radians(7.5)
        sxx, syy = an.hondros(0.0, F, R, l, a)
        q = F / (math.pi * R * l * a)
        self.assertAlmostEqual(float(sxx) / (q * (math.sin(2 * a) - a)), 1.0, places=12)
        self.assertAlmostEqual(float(syy) / (-q * (math.sin(2 * a) + a)), 1.0, places=12)
        hx, hy = an.hondros_horizontal(0.0, F, R, l, a)
        self.assertAlmostEqual(float(hx), float(sxx), places=6)
        self.assertAlmostEqual(float(hy), float(syy), places=6)

    def test_point_load_limit(self):
        F, R, l = 1000.0, 0.055, 0.1
        sxx, syy = an.hondros(0.0, F, R, l, 1e-5)
        self.assertAlmostEqual(float(sxx) / (2 * F / (math.pi * 2 * R * l)), 1.0, places=6)
        self.assertAlmostEqual(float(syy) / (-6 * F / (math.pi * 2 * R * l)), 1.0, places=6)
        rho = np.array([0.3, 0.6, 0.9])
        hx, hy = an.hondros_horizontal(rho, F, R, l, 1e-5)
        p = F / (math.pi * R * l)
        np.testing.assert_allclose(hx, p * ((1 - rho ** 2) / (1 + rho ** 2)) ** 2, rtol=1e-6)
        np.testing.assert_allclose(hy, -p * (4 / (1 + rho ** 2) ** 2 - 1), rtol=1e-6)
        # free rim of the horizontal diameter; finite at the loaded rim
        self.assertAlmostEqual(float(an.hondros_horizontal(1.0, F, R, l, 0.1)[0]), 0.0)
        self.assertTrue(np.all(np.isfinite(an.hondros(1.0, F, R, l, 0.1))))


class TestBondsAndEvents(unittest.TestCase):
    def bonds(self):
        # ligament at x = 0.2, notch tip at y = 0.02; crack (broken) 0.02-0.035,
        # softening 0.035-0.055; intact above; decoys: softening outside the band,
        # an isolated softening bond under the platen (y = 0.095) and a broken
        # bond far above the crack tip (y = 0.08).
        y_cr = np.arange(0.0205, 0.0351, 0.0005)
        y_so = np.arange(0.0355, 0.05501, 0.0005)
        y_in = np.arange(0.0555, 0.1, 0.0005)
        x = np.concatenate([np.full(y_cr.size, 0.2001), np.full(y_so.size, 0.1999),
                            np.full(y_in.size, 0.2), [0.26, 0.2, 0.2]])
        y = np.concatenate([y_cr, y_so, y_in, [0.06, 0.095, 0.08]])
        D = np.concatenate([np.ones(y_cr.size), np.linspace(0.9, 0.05, y_so.size),
                            np.zeros(y_in.size), [0.5, 0.3, 1.0]])
        status = np.where(D >= 1, 2, np.where(D > 0, 1, 0))
        fn = np.concatenate([np.zeros(y_cr.size), np.full(y_so.size, 50.0),
                             np.linspace(100.0, -100.0, y_in.size), [10.0, -50.0, 0.0]])
        return {"id1": np.arange(x.size), "id2": np.arange(x.size) + 1, "x": x, "y": y,
                "D": D, "fn": fn, "fs": np.zeros(x.size), "status": status}

    def test_fpz_rule(self):
        r = an.fpz_length(self.bonds(), 0.2, 0.01, y_notch_tip=0.02, max_gap=0.0025)
        self.assertAlmostEqual(r["y_tip"], 0.035, places=9)
        self.assertAlmostEqual(r["y_end"], 0.055, places=9)
        self.assertAlmostEqual(r["L_fpz"], 0.020, places=9)
        # pre-peak: no crack yet -> FPZ measured from the notch tip
        b = self.bonds()
        b["D"][b["D"] >= 1] = 0.5
        b["status"][:] = np.where(b["D"] > 0, 1, 0)
        r2 = an.fpz_length(b, 0.2, 0.01, y_notch_tip=0.02, max_gap=0.0025)
        self.assertAlmostEqual(r2["y_tip"], 0.02)
        self.assertAlmostEqual(r2["L_fpz"], 0.035, places=9)
        # a narrower band that excludes nothing relevant, wider gap that bridges
        r3 = an.fpz_length(self.bonds(), 0.2, 0.01, 0.02, max_gap=0.05)
        self.assertAlmostEqual(r3["y_tip"], 0.08)      # the decoy is now reachable

    def test_tension_bonds_and_path(self):
        b = self.bonds()
        fmax, masks = an.tension_bonds(b)
        self.assertAlmostEqual(fmax, 100.0)
        self.assertTrue(np.all(b["fn"][masks[0.3]] > 30.0))
        self.assertEqual(int(masks[0.3].sum()), int(np.sum((b["fn"] > 30) & (b["status"] != 2))))
        crack, _ = an.bond_states(b)
        yc, xc, cnt = an.crack_path(b["x"][crack], b["y"][crack], 0.005, (0.02, 0.04))
        np.testing.assert_allclose(xc, 0.2001)
        self.assertEqual(int(cnt.sum()), int(np.sum(crack & (b["y"] < 0.04))))

    def test_energy_classes(self):
        E = np.array([0.0, 1e-6, 1e-5, 1e-4, 1e-3, 1e-2, 1e-5 * 1.0001])
        cls, edges = an.classify_energy(E, 4)
        np.testing.assert_allclose(edges, [1e-6, 1e-5, 1e-4, 1e-3, 1e-2])
        self.assertEqual(cls.tolist(), [0, 1, 2, 3, 4, 4, 2])
        cls2, _ = an.classify_energy(E, edges=[0, 1e-4, 1])
        self.assertEqual(cls2.tolist(), [0, 1, 1, 2, 2, 2, 1])


class TestMeasurement(unittest.TestCase):
    def test_disk_overlap(self):
        r = 1.0
        lens = 2 * r * r * math.acos(0.5) - 0.5 * math.sqrt(3) * r * r
        v = an.disk_overlap_area(np.array([1.0, 0.0, 3.0, 0.5]), np.array([1, 1, 1, 0.2]),
                                 np.array([1, 2, 1, 1]))
        np.testing.assert_allclose(v, [lens, math.pi, 0.0, math.pi * 0.04])

    def test_circle_stress_uniform_field(self):
        # hexagonal packing of touching discs, each carrying solid stress sigma_s
        r, n = 0.5e-3, 60
        ii, jj = np.meshgrid(np.arange(n), np.arange(n))
        x = (2 * r * (ii + 0.5 * (jj % 2))).ravel()
        y = (math.sqrt(3) * r * jj).ravel()
        rad = np.full(x.size, r)
        V = math.pi * r * r
        sig = {"xx": 2e6 * V * np.ones(x.size), "yy": -1e6 * V * np.ones(x.size),
               "xy": np.zeros(x.size)}
        cen = np.array([[0.03, 0.025], [0.031, 0.0262]])
        phi = math.pi / (2 * math.sqrt(3))
        res = an.circle_stress(x, y, rad, sig, cen, 10 * r, 1.0, "corrected")
        np.testing.assert_allclose(res["xx"], phi * 2e6, rtol=0.02)
        np.testing.assert_allclose(res["yy"], -phi * 1e6, rtol=0.02)
        np.testing.assert_allclose(1 - res["porosity"], phi, rtol=0.02)
        sol = an.circle_stress(x, y, rad, sig, cen, 10 * r, 1.0, "solid")
        np.testing.assert_allclose(sol["xx"], 2e6, rtol=1e-12)
        # per-particle stress divides by pi r^2 t
        np.testing.assert_allclose(an.particle_stress(sig["xx"], rad, 1.0), 2e6)
        yk, prof = an.ligament_profile(x, y, rad, sig, 0.03, 0.005, 0.045, 5 * r)
        self.assertTrue(np.all(np.abs(prof["xx"] / (phi * 2e6) - 1) < 0.06))
        self.assertAlmostEqual(yk[0], 0.005 + 5 * r)

    def test_velocity_gradient(self):
        rng = np.random.default_rng(0)
        pos = rng.uniform(-1, 1, (200, 2))
        L = np.array([[1e-3, 2e-4], [-5e-4, -3e-3]])
        vel = pos @ L.T + np.array([0.1, -0.2])
        res = an.velocity_gradient(pos, vel, centre=(0.0, 0.0), radius=0.8)
        np.testing.assert_allclose(res["L"], L, atol=1e-12)
        np.testing.assert_allclose(res["strain_rate"], 0.5 * (L + L.T), atol=1e-12)
        np.testing.assert_allclose(res["v0"], [0.1, -0.2], atol=1e-12)


# --- command-line tool on a synthetic beam folder ------------------------------

def make_beam_folder(d):
    D, L, S, a0, b, rho = 0.1, 0.4, 0.3, 0.02, 0.1, 2318.0
    with open(os.path.join(d, "meta.txt"), "w") as fh:
        fh.write("D %g\nL %g\nS %g\na0 %g\nb %g\nrho %g\ngravity 0\nE 3.03e10\n"
                 "material C10\nsize D1\n" % (D, L, S, a0, b, rho))
    n = 401
    step = np.arange(n) * 100
    time = step * 1e-7
    cmod = np.linspace(0, 4e-4, n)
    force = 3000.0 * (cmod / 4e-5) * np.exp(1 - cmod / 4e-5)   # peak at cmod = 40 um
    disp = cmod * 0.6
    with open(os.path.join(d, "curve.txt"), "w") as fh:
        fh.write("# step time disp force cmod ke\n")
        for row in zip(step, time, disp, force, cmod, np.zeros(n)):
            fh.write("%d %.10g %.10g %.10g %.10g %g\n" % row)
    # events: crack growing from the notch tip (x = 0, y = 0.02) upwards in time
    hdr = ("ITEM: TIMESTEP\n%d\nITEM: NUMBER OF ENTRIES\n%d\nITEM: BOX BOUNDS pp pp pp\n"
           "-2.0000000000000001e-01 2.0000000000000001e-01\n"
           "0.0000000000000000e+00 1.0000000000000001e-01\n"
           "-5.0000000000000001e-04 5.0000000000000001e-04\n"
           "ITEM: ENTRIES time id1 id2 x y z mode energy\n")
    rng = np.random.default_rng(3)
    with open(os.path.join(d, "events.txt"), "w") as fh:
        for k in range(1, 9):
            rows = []
            for j in range(20):
                t = (k - 1 + j / 20.0) * 5e-4
                rows.append("%.8g %d %d %.6g %.6g 0 %d %.6g\n" % (
                    t, k * 100 + j, k * 100 + j + 1, 0.002 * rng.standard_normal(),
                    0.02 + 0.07 * t / 4e-3, 1 + (j % 4), 10 ** rng.uniform(-8, -5)))
            fh.write(hdr % (k * 5000, len(rows)) + "".join(rows))
    # bonds at the peak (cmod 40 um -> index 40 -> step 4000) and later
    with open(os.path.join(d, "bonds.txt"), "w") as fh:
        for stp, ytip in ((4000, 0.03), (20000, 0.05)):
            ys = np.arange(0.0002, 0.1, 0.0005)
            Dm = np.where(ys < 0.02, 0.0, np.where(ys <= ytip, 1.0,
                          np.where(ys <= ytip + 0.015, 0.5, 0.0)))
            st = np.where(Dm >= 1, 2, np.where(Dm > 0, 1, 0))
            fn = np.where(st == 2, 0.0, 100.0 * np.exp(-(ys - ytip) / 0.01))
            rows = ["%d %d %.6g %.6g %.4g %.6g 0 %d\n" % (i, i + 1, 0.0, yy, dd, ff, s)
                    for i, (yy, dd, ff, s) in enumerate(zip(ys, Dm, fn, st))]
            fh.write(hdr.replace("ENTRIES time id1 id2 x y z mode energy",
                                 "ENTRIES id1 id2 x y D fn fs status") % (stp, len(rows))
                     + "".join(rows))
    # particles: square lattice over the beam, uniform sigma_xx = 1 MPa
    r = 0.001
    xs, ys = np.meshgrid(np.arange(-0.2 + r, 0.2, 2 * r), np.arange(r, 0.1, 2 * r))
    xs, ys = xs.ravel(), ys.ravel()
    V = math.pi * r * r
    with open(os.path.join(d, "atoms.txt"), "w") as fh:
        fh.write("ITEM: TIMESTEP\n10000\nITEM: NUMBER OF ATOMS\n%d\nITEM: BOX BOUNDS pp pp pp\n"
                 "-2.0000000000000001e-01 2.0000000000000001e-01\n"
                 "0.0000000000000000e+00 1.0000000000000001e-01\n"
                 "-5.0000000000000001e-04 5.0000000000000001e-04\n"
                 "ITEM: ATOMS id mol type x y z radius vx vy fx fy c_s[1] c_s[2] c_s[4]\n"
                 % xs.size)
        for i, (xx, yy) in enumerate(zip(xs, ys)):
            fh.write("%d 0 1 %.6g %.6g 0 %g 0 0 0 0 %.6g 0 0\n" % (i + 1, xx, yy, r, 1e6 * V))
    return {"D": D, "L": L, "S": S, "a0": a0, "b": b, "rho": rho, "P0": 3000.0}


def run_tool(*args):
    env = dict(os.environ, MPLBACKEND="Agg")
    p = subprocess.run([sys.executable, os.path.join(TOOLS, "postprocess")] + list(args),
                       capture_output=True, text=True, env=env, timeout=120)
    if p.returncode != 0:
        raise AssertionError("postprocess %s failed:\n%s\n%s" % (args, p.stdout, p.stderr))
    return p.stdout


class TestCommandLine(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.tmp = tempfile.TemporaryDirectory()
        cls.d = cls.tmp.name
        cls.g = make_beam_folder(cls.d)
        cls.out = run_tool("all", cls.d)

    @classmethod
    def tearDownClass(cls):
        cls.tmp.cleanup()

    def test_curve_outputs(self):
        g = self.g
        for f in ("force_cmod.csv", "force_cmod.png", "summary.txt", "stages.csv"):
            self.assertTrue(os.path.getsize(os.path.join(self.d, f)) > 0, f)
        s = lio.read_keyvalue(os.path.join(self.d, "summary.txt"))
        m = g["rho"] * g["b"] * g["D"] * g["L"]
        P = g["P0"] + (2 * g["S"] - g["L"]) / (2 * g["S"]) * m * 9.81
        self.assertAlmostEqual(s["P0_max"], g["P0"], places=3)
        self.assertAlmostEqual(s["P_max"], P, places=3)
        self.assertAlmostEqual(s["sigma_N"] / (3 * P * g["S"] / (2 * g["b"] * 0.08 ** 2)), 1,
                               places=9)
        self.assertAlmostEqual(s["CMOD_peak"], 4e-5, places=12)
        csv = np.loadtxt(os.path.join(self.d, "force_cmod.csv"), delimiter=",", skiprows=1)
        self.assertEqual(csv.shape, (401, 6))
        with open(os.path.join(self.d, "force_cmod.csv")) as fh:
            self.assertEqual(fh.readline().strip(), "step,time_s,disp_m,force_N,cmod_m,ke")

    def test_prediction_row(self):
        d = self.d
        with open(os.path.join(d, "results.txt"), "w") as fh:
            fh.write("n_tension 12\nn_shear 3\nwall_s 42.5\nnatoms 1234\n")
        with open(os.path.join(d, "meta.txt"), "a") as fh:
            fh.write("x_mid 0\ny_bottom 0\nrmax 0.0005\n")
        path = os.path.join(d, "pred.csv")
        args = ["row", d, "--csv", path, "--material", "C10", "--size", "D1", "--bond",
                "parallel", "--params", "study", "--resolution", "r1-2", "--protocol",
                "v0.01", "--command", "lmp -in x"]
        run_tool(*args, "--seed", "1")
        run_tool(*args, "--seed", "2")
        run_tool(*args, "--seed", "1")    # replaces its row
        with open(path) as fh:
            rows = list(csv.DictReader(fh))
        self.assertEqual([r["seed"] for r in rows], ["2", "1"])
        r = rows[-1]
        self.assertEqual(r["failures"], "15")
        self.assertEqual(r["wall_s"], "42")
        self.assertEqual(r["particles"], "1234")
        self.assertAlmostEqual(float(r["CMOD_peak_mm"]), 0.04, places=5)
        # events rise from the notch tip (y = a0 = 20 mm) at 0.07 m per 4 ms; the peak is
        # at t = 0.4 ms: 7 mm, less up to one event spacing (0.44 mm)
        self.assertAlmostEqual(float(r["FPZ_mm"]), 7.0, delta=0.5)
        s = lio.read_keyvalue(os.path.join(d, "summary.txt"))
        self.assertAlmostEqual(float(r["P_max_kN"]), s["P_max"] * 1e-3, places=4)

    def test_events_and_fpz_outputs(self):
        for f in ("events_map_mode.png", "events_map_energy.png", "events_classified.csv",
                  "events_summary.csv", "fpz.csv", "fpz.png", "fpz_map.png",
                  "crack_path.csv", "stress_profile.csv", "stress_profile.png"):
            self.assertTrue(os.path.getsize(os.path.join(self.d, f)) > 0, f)
        with open(os.path.join(self.d, "fpz.csv")) as fh:
            rows = [ln.strip().split(",") for ln in fh][1:]
        self.assertEqual(rows[0][1], "peak")
        self.assertAlmostEqual(float(rows[0][2]), 0.015, delta=0.0006)
        self.assertAlmostEqual(float(rows[1][2]), 0.015, delta=0.0006)
        self.assertAlmostEqual(float(rows[1][5]), 0.05, delta=0.0006)
        prof = np.genfromtxt(os.path.join(self.d, "stress_profile.csv"), delimiter=",",
                             skip_header=1, usecols=(2, 3, 4))
        # square packing, uniform solid stress 1 MPa: continuum stress = pi/4 MPa
        np.testing.assert_allclose(prof[:, 1], 1e6 * math.pi / 4, rtol=0.03)

    def test_modulus_and_brazilian(self):
        d = os.path.join(self.d, "cube")
        os.makedirs(d)
        fc, e0, H = 50e6, 2e-3, 0.04
        eps = np.linspace(0, 2.5e-3, 2001)
        sig = np.where(eps <= e0, fc * (2 * eps / e0 - (eps / e0) ** 2),
                       fc * (1 - 0.15 * (eps - e0) / 1e-3))
        with open(os.path.join(d, "curve.txt"), "w") as fh:
            fh.write("# step time disp force lat\n")
            for i, (e, s_) in enumerate(zip(eps, sig)):
                fh.write("%d %g %.12g %.12g %.12g\n" % (i, i * 1e-6, e * H, s_ * H * 1.0,
                                                       0.2 * e * H))
        with open(os.path.join(d, "meta.txt"), "w") as fh:
            fh.write("H 0.04\nW 0.04\nb 1\n")
        run_tool("modulus", d, "--lat-col", "lat")
        m = lio.read_keyvalue(os.path.join(d, "modulus.txt"))
        s1 = fc * (2 * 5e-5 / e0 - (5e-5 / e0) ** 2)
        e2 = e0 * (1 - math.sqrt(0.6))
        self.assertAlmostEqual(m["E"] / ((0.4 * fc - s1) / (e2 - 5e-5)), 1, places=4)
        self.assertAlmostEqual(m["poisson"], 0.2, places=9)
        self.assertAlmostEqual(m["peak_stress"] / fc, 1, places=6)
        # Brazilian disc: splitting strength and the Hondros plot from a dump
        b = os.path.join(self.d, "disc")
        os.makedirs(b)
        with open(os.path.join(b, "meta.txt"), "w") as fh:
            fh.write("D 0.11\nb 0.1\n")
        with open(os.path.join(b, "curve.txt"), "w") as fh:
            fh.write("# step time disp force\n")
            for i in range(101):
                fh.write("%d %g %g %g\n" % (i * 10, i * 1e-6, i * 1e-7,
                                             50e3 * math.sin(math.pi * i / 120)))
        r, R = 1e-3, 0.055
        ii, jj = np.meshgrid(np.arange(-60, 61), np.arange(-40, 41))
        x = (2 * r * (ii + 0.5 * (jj % 2))).ravel()
        y = (math.sqrt(3) * r * jj).ravel()
        keep = np.hypot(x, y) <= R - r
        x, y = x[keep], y[keep]
        V = math.pi * r * r
        with open(os.path.join(b, "atoms.txt"), "w") as fh:
            fh.write("ITEM: TIMESTEP\n500\nITEM: NUMBER OF ATOMS\n%d\n"
                     "ITEM: BOX BOUNDS pp pp pp\n-0.06 0.06\n-0.06 0.06\n-0.0005 0.0005\n"
                     "ITEM: ATOMS id mol type x y z radius c_s[1] c_s[2] c_s[4]\n" % x.size)
            for k, (xx, yy) in enumerate(zip(x, y)):
                fh.write("%d 0 1 %.6g %.6g 0 %g %.6g %.6g 0\n" % (k + 1, xx, yy, r, 1e6 * V,
                                                                -3e6 * V))
        out = run_tool("brazilian", b)
        res = lio.read_keyvalue(os.path.join(b, "brazilian.txt"))
        self.assertAlmostEqual(res["splitting_strength"], 2 * 50e3 / (math.pi * 0.11 * 0.1),
                               places=3)
        self.assertIn("Hondros comparison at step 500", out)
        self.assertTrue(os.path.getsize(os.path.join(b, "hondros.png")) > 0)
        h = np.genfromtxt(os.path.join(b, "hondros.csv"), delimiter=",", names=True)
        phi = math.pi / (2 * math.sqrt(3))
        np.testing.assert_allclose(h["v_sxx_Pa"], phi * 1e6, rtol=0.05)

    def test_sizeeffect_csv(self):
        D = np.array([100.0, 200.0, 400.0])
        sig = an.size_effect_law(D * 1e-3, 4e6, 0.25) * 1e-6
        p = os.path.join(self.d, "se.csv")
        with open(p, "w") as fh:
            fh.write("D_mm,sigma_N_MPa\n")
            for a, b in zip(D, sig):
                fh.write("%g,%.12g\n" % (a, b))
        run_tool("sizeeffect", "--csv", p, "--E", "3e10", "--out", self.d)
        import json
        with open(os.path.join(self.d, "sizeeffect.json")) as fh:
            fit = json.load(fh)
        self.assertAlmostEqual(fit["Bft"] / 4e6, 1, places=8)
        self.assertAlmostEqual(fit["D0"] / 0.25, 1, places=8)
        self.assertTrue(os.path.getsize(os.path.join(self.d, "sizeeffect.png")) > 0)


if __name__ == "__main__":
    unittest.main()
