"""Specimen generator (tools/generate, tools/cdem/generate/) on small specimens.

Run: cd tests/tools && PYTHONPATH=../../tools /usr/bin/python3 -m unittest -v test_generator

Stated bounds (see doc/tools/generator.md, "Tests and bounds"):
  grading         |achieved - target| <= 0.001 of the concrete volume per class (circles);
                  particle-phase total within 0.03 of the target (discretisation)
  aggregates      no two closer than the clearance; whole circle + clearance inside the
                  outline; placed without regard to the notch (the same circles with and
                  without it), an aggregate cut by the notch loses exactly its particles in
                  the slot; --layout reproduces another specimen's circles exactly
  radii           volume-uniform draws: Kolmogorov-Smirnov distance to r^-dim below the 0.1 %
                  critical value; mean particle area/volume formula within 3 standard errors
  bonds           every bond: surface gap <= gap_tol (+1e-9 rmin for file rounding);
                  every pair within gap_tol is bonded (but plate-plate); type = phases
  packing         phi_interior in [0.82, 0.86]; mean bonded coordination (interior) >= 4.0;
                  fabric min/max eigenvalue >= 0.9; max overlap <= 1e-6 rmin;
                  radii in [rmin, rmax]
  notch           no particle disk reaches into the slot; the material starts above the tip
                  within one particle diameter and beside the slot within one diameter
"""
import json
import os
import shutil
import subprocess
import sys
import tempfile
import unittest

import numpy as np
from scipy.spatial import cKDTree

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.normpath(os.path.join(HERE, "..", ".."))
TOOLS = os.path.join(ROOT, "tools")
if TOOLS not in sys.path:
    sys.path.insert(0, TOOLS)

from cdem.generate.files import read_data  # noqa: E402
from cdem.generate.geometry import Slot  # noqa: E402


def _load_cli(path):
    """The command-line script tools/generate as a module (its run/main in-process)."""
    import importlib.machinery
    import importlib.util
    loader = importlib.machinery.SourceFileLoader("generate_cli", path)
    mod = importlib.util.module_from_spec(importlib.util.spec_from_loader(loader.name, loader))
    loader.exec_module(mod)
    return mod


gen = _load_cli(os.path.join(TOOLS, "generate"))

TMP = None
CASES = {}

# small specimens (each a few seconds at most)
SPECS = {
    # D1 beam at coarse resolution, C10 aggregates: grading, aggregates, notch, bonds
    # (seed 3: one aggregate is cut by the notch)
    "beam": ["beam", "--size", "D1", "--material", "C10", "--rmin", "1e-3", "--rmax", "2e-3",
             "--seed", "3"],
    # the same beam without its notch: the same aggregates
    "beam_unnotched": ["beam", "--size", "D1", "--material", "C10", "--rmin", "1e-3",
                       "--rmax", "2e-3", "--seed", "3", "--notch-depth-ratio", "0"],
    # another resolution and radius distribution on the beam's aggregate layout
    "beam_layout": ["beam", "--size", "D1", "--material", "C10", "--rmin", "1.2e-3",
                    "--rmax", "2.4e-3", "--radius-dist", "volume", "--seed", "9"],
    # volume-uniform radii at a requested count (below jamming: no particle deleted)
    "rect_count": ["rect", "--width", "0.02", "--height", "0.02", "--radius-dist", "volume",
                   "--count", "400", "--seed", "5"],
    # 20 x 20 mm mortar square at the default resolution: packing statistics, seeds
    "rect": ["rect", "--width", "0.02", "--height", "0.02", "--seed", "5"],
    "rect_same": ["rect", "--width", "0.02", "--height", "0.02", "--seed", "5"],
    "rect_other": ["rect", "--width", "0.02", "--height", "0.02", "--seed", "6"],
    # the same packing as "rect", bonds within 50 um (an absolute gap, 0.2 rmin here)
    "rect_gap": ["rect", "--width", "0.02", "--height", "0.02", "--seed", "5", "--gap", "5e-5"],
    # Brazilian disc, coarse, concrete16 reference grading scaled down
    "disc": ["disc", "--diameter", "0.11", "--material", "concrete16", "--rmin", "0.6e-3",
             "--rmax", "1.2e-3", "--seed", "2"],
    # direct tension with plates, coarse and scaled
    "tension": ["tension", "--scale", "0.25", "--rmin", "0.5e-3", "--rmax", "1e-3", "--seed", "4"],
    # notched 40 mm beam with an explicit notch width
    "notched40": ["notched40", "--rmin", "0.4e-3", "--rmax", "0.8e-3", "--notch-width", "3e-3",
                  "--seed", "7"],
    # 3D box of spheres
    "box3d": ["rect", "--dim", "3", "--width", "0.008", "--height", "0.008", "--thickness",
              "0.008", "--rmin", "0.5e-3", "--rmax", "1e-3", "--phi", "0.60", "--seed", "1"],
}


def read_vars(path):
    out = {}
    with open(path) as fh:
        for line in fh:
            p = line.split()
            if len(p) >= 4 and p[0] == "variable":
                out[p[1]] = p[3] if p[2] == "string" else float(p[3])
    return out


def setUpModule():
    global TMP
    TMP = tempfile.mkdtemp(prefix="tmp_gen_", dir=HERE if os.access(HERE, os.W_OK) else None)
    for name, argv in SPECS.items():
        prefix = os.path.join(TMP, name)
        if name == "beam_layout":
            argv = argv + ["--layout", os.path.join(TMP, "beam.json")]
        gen.run(argv + ["-q", "-o", prefix])
        d = read_data(prefix + ".data")
        with open(prefix + ".json") as fh:
            js = json.load(fh)
        CASES[name] = dict(prefix=prefix, data=d, json=js, vars=read_vars(prefix + ".vars"),
                           argv=argv)


def tearDownModule():
    if TMP and os.path.isdir(TMP):
        shutil.rmtree(TMP)


def atoms(c):
    a = c["data"]["atoms"]
    return dict(id=a[:, 0].astype(int), mol=a[:, 1].astype(int), type=a[:, 2].astype(int),
                r=0.5 * a[:, 3], x=a[:, 5:8])


def dim_of(c):
    return int(c["vars"]["dimension"])


class TestFormat(unittest.TestCase):
    def test_header_and_columns(self):
        for name, c in CASES.items():
            d = c["data"]
            self.assertEqual(d["natomtypes"], 3, name)
            self.assertEqual(d["nbondtypes"], 3, name)
            self.assertEqual(d["atoms"].shape, (d["natoms"], 8), name)
            self.assertEqual(d["bonds"].shape, (d["nbonds"], 4), name)
            a = atoms(c)
            np.testing.assert_array_equal(a["id"], np.arange(1, d["natoms"] + 1))
            np.testing.assert_allclose(d["atoms"][:, 4], 2100.0)
            b = d["bonds"]
            np.testing.assert_array_equal(b[:, 0], np.arange(1, d["nbonds"] + 1))
            self.assertTrue(np.all((b[:, 2] >= 1) & (b[:, 3] <= d["natoms"]) & (b[:, 2] < b[:, 3])))
            self.assertEqual(c["vars"]["natoms"], d["natoms"])
            self.assertEqual(c["vars"]["nbonds"], d["nbonds"])
            for t in (1, 2, 3):
                self.assertEqual(c["vars"][f"nbonds_{t}"], int((b[:, 1] == t).sum()), name)
                self.assertEqual(c["vars"][f"natoms_{t}"], int((a["type"] == t).sum()), name)
            if dim_of(c) == 2:
                self.assertTrue(np.all(a["x"][:, 2] == 0.0), name)
                zlo, zhi = d["box"][2]
                self.assertAlmostEqual(zlo, -zhi)
                self.assertLess(zlo, 0.0)

    def test_box_margins(self):
        for name, c in CASES.items():
            a, v, box = atoms(c), c["vars"], c["data"]["box"]
            H = v["y_top"] - v["y_bottom"]
            self.assertLessEqual(box[1][0], v["y_bottom"] - 0.19 * H, name)
            self.assertGreaterEqual(box[1][1], v["y_top"] + 0.19 * H, name)
            self.assertLess(box[0][0], v["x_left"], name)
            self.assertGreater(box[0][1], v["x_right"], name)
            lo = a["x"] - a["r"][:, None]
            hi = a["x"] + a["r"][:, None]
            self.assertGreaterEqual(lo[:, 0].min(), v["x_left"] - 1e-12, name)
            self.assertLessEqual(hi[:, 0].max(), v["x_right"] + 1e-12, name)
            self.assertGreaterEqual(lo[:, 1].min(), v["y_bottom"] - 1e-12, name)
            self.assertLessEqual(hi[:, 1].max(), v["y_top"] + 1e-12, name)

    def test_vars_beam(self):
        v = CASES["beam"]["vars"]
        self.assertEqual(v["spec_kind"], "beam")
        for k, ref in dict(D=0.1, L=0.4, S=0.3, a0=0.02, b=0.1, x_mid=0.2, x_support_left=0.05,
                           x_support_right=0.35, y_bottom=0.0, y_top=0.1, rmin=1e-3,
                           rmax=2e-3, notch_w=2e-3).items():
            self.assertAlmostEqual(v[k], ref, places=12, msg=k)

    def test_cli_entry_point(self):
        exe = os.path.join(ROOT, "tools", "generate")
        with open(exe) as fh:
            self.assertEqual(fh.readline().strip(), "#!/usr/bin/python3")
        p = subprocess.run([exe, "--help"], capture_output=True, text=True, timeout=60)
        self.assertEqual(p.returncode, 0)
        for kind in ("beam", "rect", "disc", "tension", "prism", "notched40", "cylinder"):
            self.assertIn(kind, p.stdout)


class TestGrading(unittest.TestCase):
    def test_scaled_grading_classes(self):
        from cdem.generate import aggregates as ga
        g = ga.scaled_grading(10.5e-3)
        lo = min(c[0] for c in g.classes)
        self.assertAlmostEqual(lo / 10.5e-3, 0.381, places=9)
        self.assertAlmostEqual(g.dmax, 10.5e-3, places=12)
        self.assertAlmostEqual(g.total, 0.35, places=12)
        ref = ga.reference_grading()
        self.assertAlmostEqual(ref.total, 0.37, places=12)
        # proportions of the classes kept
        np.testing.assert_allclose([c[2] / g.total for c in g.classes],
                                   [c[2] / ref.total for c in ref.classes])

    def test_grading_per_class(self):
        for name in ("beam", "disc"):
            ag = CASES[name]["json"]["stats"]["aggregates"]
            for cl in ag["classes"]:
                self.assertEqual(cl["failed"], 0, (name, cl))
                self.assertLessEqual(abs(cl["achieved_fraction"] - cl["target_fraction"]), 1e-3,
                                     (name, cl))
            self.assertLessEqual(abs(ag["achieved_total_particles"] - ag["target_total"]), 0.03,
                                 name)
            # recompute from the aggregate list
            js = CASES[name]["json"]
            rows = np.array(js["aggregates"]["rows"])
            area = np.pi * rows[:, 2] ** 2
            vnet = ag["reference_volume"]     # the outline's (notch included: cut afterwards)
            for k, cl in enumerate(ag["classes"]):
                self.assertAlmostEqual(area[rows[:, 3] == k].sum() / vnet, cl["achieved_fraction"],
                                       places=9)
                sel = rows[:, 3] == k
                if sel.any():   # diameters inside their class
                    self.assertTrue(np.all(2 * rows[sel, 2] >= cl["d_lo"] * (1 - 1e-9)))
                    self.assertTrue(np.all(2 * rows[sel, 2] <= cl["d_hi"] * (1 + 1e-9)))

    def test_grading_file(self):
        path = os.path.join(TMP, "grading.csv")
        with open(path, "w") as fh:
            fh.write("concrete,d_lo_mm,d_hi_mm,volume_fraction_of_concrete,source\n"
                     "x,8,10,0.10,a\nx,10,12.5,0.15,b\ny,1,2,0.5,c\n")
        prefix = os.path.join(TMP, "gfile")
        gen.run(["rect", "--width", "0.1", "--height", "0.1", "--rmin", "1e-3", "--rmax",
                 "2e-3", "--grading", path, "--grading-set", "x", "-q", "-o", prefix])
        with open(prefix + ".json") as fh:
            ag = json.load(fh)["stats"]["aggregates"]
        self.assertAlmostEqual(ag["target_total"], 0.25)
        got = sorted((c["d_lo"], c["achieved_fraction"]) for c in ag["classes"])
        self.assertAlmostEqual(got[0][0], 8e-3)
        self.assertAlmostEqual(got[0][1], 0.10, delta=1e-3)
        self.assertAlmostEqual(got[1][1], 0.15, delta=1e-3)


class TestAggregates(unittest.TestCase):
    def test_no_overlap_inside_clear_of_notch(self):
        for name in ("beam", "disc"):
            js = CASES[name]["json"]
            rows = np.array(js["aggregates"]["rows"])
            c, R = rows[:, :2], rows[:, 2]
            clr = js["stats"]["aggregates"]["clearance"]
            self.assertGreater(len(R), 10)
            tree = cKDTree(c)
            pairs = tree.query_pairs(2 * R.max() + clr, output_type="ndarray")
            d = np.linalg.norm(c[pairs[:, 0]] - c[pairs[:, 1]], axis=1)
            self.assertTrue(np.all(d >= R[pairs[:, 0]] + R[pairs[:, 1]] + clr - 1e-12), name)
            v = CASES[name]["vars"]
            if name == "disc":
                rho = np.linalg.norm(c - [v["x_centre"], v["y_centre"]], axis=1)
                self.assertTrue(np.all(rho + R + clr <= v["R"] + 1e-12))
            else:
                self.assertTrue(np.all(c[:, 0] - R - clr >= v["x_left"] - 1e-12))
                self.assertTrue(np.all(c[:, 0] + R + clr <= v["x_right"] + 1e-12))
                self.assertTrue(np.all(c[:, 1] - R - clr >= v["y_bottom"] - 1e-12))
                self.assertTrue(np.all(c[:, 1] + R + clr <= v["y_top"] + 1e-12))

    def test_notch_cut_after_aggregates(self):
        """The study places the aggregates first and cuts the notch afterwards: the notched
        beam has exactly the aggregates of the same beam without notch, one of them (seed 3)
        is cut by the notch, and the notch deletes exactly the particles reaching into it."""
        c, u = CASES["beam"], CASES["beam_unnotched"]
        rows = np.array(c["json"]["aggregates"]["rows"])
        np.testing.assert_array_equal(rows, np.array(u["json"]["aggregates"]["rows"]))
        v = c["vars"]
        slot = Slot(v["x_mid"], v["notch_w"], v["a0"], v["y_bottom"])
        cut = slot.intersects(rows[:, :2], rows[:, 2])
        self.assertGreaterEqual(int(cut.sum()), 1)
        self.assertEqual(c["json"]["stats"]["aggregates_cut_by_notch"], int(cut.sum()))
        # particles: the un-notched beam minus those whose disk reaches into the slot
        # (floaters aside, both have the same packing and the same phases)
        an, au = atoms(c), atoms(u)
        keep = ~slot.intersects(au["x"][:, :2], au["r"])
        key = lambda a, m: set(map(tuple, np.round(a["x"][m][:, :2] * 1e9).astype(np.int64).tolist()))
        left_u = key(au, keep)
        have = key(an, np.ones(an["r"].size, bool))
        self.assertLessEqual(len(left_u ^ have), 5)   # at most a few floaters differ
        # aggregate particles of the cut aggregate survive outside the slot
        k = int(np.flatnonzero(cut)[0])
        self.assertTrue(np.any(an["mol"] == k + 1))

    def test_layout_reused(self):
        """--layout: the same aggregate circles at another resolution and radius law."""
        a = np.array(CASES["beam"]["json"]["aggregates"]["rows"])
        b = np.array(CASES["beam_layout"]["json"]["aggregates"]["rows"])
        np.testing.assert_array_equal(a, b)
        self.assertEqual(CASES["beam_layout"]["json"]["options"]["radius_dist"], "volume")

    def test_particle_phases(self):
        """Type 2 / molecule k exactly for the particles whose centres lie in aggregate k."""
        for name in ("beam", "disc"):
            c = CASES[name]
            a = atoms(c)
            rows = np.array(c["json"]["aggregates"]["rows"])
            tree = cKDTree(rows[:, :2])
            dist, k = tree.query(a["x"][:, :2], k=min(8, len(rows)))
            inside = dist < rows[k, 2]
            owner = np.where(inside.any(axis=1), k[np.arange(len(k)), np.argmax(inside, axis=1)], -1)
            self.assertTrue(np.all(inside.sum(axis=1) <= 1))
            np.testing.assert_array_equal(a["mol"], owner + 1)
            np.testing.assert_array_equal(a["type"], np.where(owner >= 0, 2, 1))


class TestBonds(unittest.TestCase):
    def _check(self, name):
        c = CASES[name]
        a = atoms(c)
        b = c["data"]["bonds"]
        tol = c["vars"]["bond_gap_tol"]
        rmin = c["vars"]["rmin"]
        i, j = b[:, 2] - 1, b[:, 3] - 1
        x, r = a["x"], a["r"]
        gap = np.linalg.norm(x[i] - x[j], axis=1) - r[i] - r[j]
        self.assertTrue(np.all(gap <= tol + 1e-9 * rmin), name)
        self.assertTrue(np.all(gap >= -1e-6 * rmin), name)
        # completeness: every pair within the tolerance is bonded (except inside a plate)
        tree = cKDTree(x)
        p = tree.query_pairs(2 * r.max() + tol, output_type="ndarray")
        g2 = np.linalg.norm(x[p[:, 0]] - x[p[:, 1]], axis=1) - r[p[:, 0]] - r[p[:, 1]]
        p = p[g2 <= tol - 1e-9 * rmin]
        plate = (a["type"][p[:, 0]] == 3) & (a["type"][p[:, 1]] == 3)
        p = np.sort(p[~plate], axis=1)
        have = set(map(tuple, np.sort(np.stack([i, j], 1), axis=1).tolist()))
        missing = [q for q in map(tuple, p.tolist()) if q not in have]
        self.assertEqual(missing, [], name)
        # types from phases: mol 0 = matrix (plates count as matrix)
        mi, mj = a["mol"][i], a["mol"][j]
        want = np.where((mi == 0) & (mj == 0), 1, np.where((mi > 0) & (mi == mj), 3, 2))
        np.testing.assert_array_equal(b[:, 1], want, name)
        # no bond inside a plate
        self.assertFalse(np.any((a["type"][i] == 3) & (a["type"][j] == 3)), name)

    def test_bonds_touching_and_typed(self):
        for name in CASES:
            self._check(name)

    def test_absolute_gap(self):
        """--gap G: the packing of the same seed, bonds = its pairs within G (not G x rmin)."""
        a, g = CASES["rect"], CASES["rect_gap"]
        self.assertEqual(g["vars"]["bond_gap_tol"], 5e-5)
        self.assertAlmostEqual(a["vars"]["bond_gap_tol"], 0.1 * a["vars"]["rmin"], delta=1e-15)
        np.testing.assert_array_equal(a["data"]["atoms"][:, 3:8], g["data"]["atoms"][:, 3:8])
        pairs = lambda c: set(map(tuple, np.sort(c["data"]["bonds"][:, 2:4], axis=1).tolist()))
        pa, pg = pairs(a), pairs(g)
        self.assertTrue(pa < pg)            # every 25 um bond, and more
        self.assertGreater(len(pg), 1.03 * len(pa))
        self.assertEqual(g["json"]["options"]["gap"], 5e-5)

    def test_all_three_types_in_concrete(self):
        v = CASES["beam"]["vars"]
        for t in (1, 2, 3):
            self.assertGreater(v[f"nbonds_{t}"], 0)


class TestReproducible(unittest.TestCase):
    def test_same_seed_same_file(self):
        for ext in (".data", ".vars"):
            with open(CASES["rect"]["prefix"] + ext, "rb") as f1, \
                    open(CASES["rect_same"]["prefix"] + ext, "rb") as f2:
                t1, t2 = f1.read(), f2.read()
            if ext == ".vars":   # comments name the output prefix, which differs
                t1 = b"\n".join(l for l in t1.split(b"\n") if not l.startswith(b"#"))
                t2 = b"\n".join(l for l in t2.split(b"\n") if not l.startswith(b"#"))
            self.assertEqual(t1, t2, ext)

    def test_other_seed_other_file(self):
        with open(CASES["rect"]["prefix"] + ".data", "rb") as f1, \
                open(CASES["rect_other"]["prefix"] + ".data", "rb") as f2:
            self.assertNotEqual(f1.read(), f2.read())
        x1 = atoms(CASES["rect"])["x"]
        x2 = atoms(CASES["rect_other"])["x"]
        n = min(len(x1), len(x2))
        self.assertGreater(np.abs(x1[:n] - x2[:n]).max(), 1e-3)


class TestPacking(unittest.TestCase):
    def test_statistics_within_bounds(self):
        for name in ("rect", "beam", "disc", "notched40", "tension"):
            st = CASES[name]["json"]["stats"]
            self.assertGreaterEqual(st["packing_fraction_interior"], 0.82, name)
            self.assertLessEqual(st["packing_fraction_interior"], 0.86, name)
            self.assertGreaterEqual(st["packing_fraction"], 0.79, name)
            self.assertGreaterEqual(st["coordination_interior_mean"], 4.0, name)
            self.assertGreaterEqual(st["coordination"]["mean"], 3.8, name)
            self.assertGreaterEqual(st["fabric_eig_ratio"], 0.9, name)
            self.assertLessEqual(st["max_overlap_over_rmin"], 1e-6, name)
            self.assertEqual(st["coordination"]["n_zero"], 0, name)

    def test_recomputed_from_file(self):
        """Packing fraction, overlap and fabric recomputed from the data file of the square."""
        c = CASES["rect"]
        a = atoms(c)
        x, r = a["x"][:, :2], a["r"]
        v = c["vars"]
        rmin, rmax = v["rmin"], v["rmax"]
        self.assertGreaterEqual(r.min(), rmin * (1 - 1e-9))
        self.assertLessEqual(r.max(), rmax * (1 + 1e-9))
        # radii roughly uniform: mean and quartiles
        self.assertAlmostEqual(r.mean(), 0.5 * (rmin + rmax), delta=0.03 * rmax)
        phi = np.pi * (r ** 2).sum() / (v["width"] * v["height"])
        self.assertGreater(phi, 0.79)
        self.assertLess(phi, 0.86)
        tree = cKDTree(x)
        p = tree.query_pairs(2 * rmax, output_type="ndarray")
        ov = r[p[:, 0]] + r[p[:, 1]] - np.linalg.norm(x[p[:, 0]] - x[p[:, 1]], axis=1)
        self.assertLessEqual(ov.max(), 1e-6 * rmin)
        b = c["data"]["bonds"]
        n = x[b[:, 3] - 1] - x[b[:, 2] - 1]
        n /= np.linalg.norm(n, axis=1)[:, None]
        ev = np.linalg.eigvalsh(n.T @ n / len(n))
        self.assertGreater(ev[0] / ev[1], 0.9)

    def test_equal_radii(self):
        """rmin = rmax: every disk has that radius (to 1e-8), none overlaps another or the
        outline, and the touching pairs are bonded (an equal-disk square below jamming)."""
        prefix = os.path.join(TMP, "equal")
        gen.run(["rect", "--width", "0.02", "--height", "0.02", "--rmin", "0.5e-3",
                 "--rmax", "0.5e-3", "--phi", "0.8", "--seed", "2", "-q", "-o", prefix])
        d = read_data(prefix + ".data")
        a = dict(r=0.5 * d["atoms"][:, 3], x=d["atoms"][:, 5:7])
        r, x = a["r"], a["x"]
        self.assertGreaterEqual(r.min(), 0.5e-3 * (1 - 1e-8))
        self.assertLessEqual(r.max(), 0.5e-3)
        phi = np.pi * (r ** 2).sum() / 0.02 ** 2
        self.assertGreater(phi, 0.79)
        p = cKDTree(x).query_pairs(2.2 * 0.5e-3, output_type="ndarray")
        ov = r[p[:, 0]] + r[p[:, 1]] - np.linalg.norm(x[p[:, 0]] - x[p[:, 1]], axis=1)
        self.assertLessEqual(ov.max(), 1e-6 * 0.5e-3)
        self.assertGreaterEqual((x - r[:, None]).min(), -1e-9)
        self.assertLessEqual((x + r[:, None]).max(), 0.02 + 1e-9)
        self.assertGreater(len(d["bonds"]), 1.5 * len(r))

    def test_disc_packed_in_circle(self):
        c = CASES["disc"]
        a = atoms(c)
        v = c["vars"]
        rho = np.linalg.norm(a["x"][:, :2] - [v["x_centre"], v["y_centre"]], axis=1)
        self.assertLessEqual((rho + a["r"]).max(), v["R"] * (1 + 1e-9))
        # the rim is smooth: particles touch the circle all around (no trimmed square)
        rim = rho + a["r"] > v["R"] - 0.05 * v["rmin"]
        ang = np.arctan2(a["x"][rim, 1] - v["y_centre"], a["x"][rim, 0] - v["x_centre"])
        hist, _ = np.histogram(ang, bins=36, range=(-np.pi, np.pi))
        self.assertGreater(hist.min(), 0)

    def test_3d(self):
        c = CASES["box3d"]
        a = atoms(c)
        self.assertGreater(np.abs(a["x"][:, 2]).max(), 0)
        st = c["json"]["stats"]
        self.assertLessEqual(st["max_overlap_over_rmin"], 1e-6)
        self.assertGreater(st["packing_fraction"], 0.45)   # 8 mm box: walls dominate
        self.assertGreater(st["coordination"]["mean"], 4.0)


class TestNotch(unittest.TestCase):
    def _check(self, name, width):
        c = CASES[name]
        a = atoms(c)
        v = c["vars"]
        self.assertAlmostEqual(v["notch_w"], width, places=12)
        self.assertAlmostEqual(v["a0"], 0.2 * v["D"], places=12)
        slot = Slot(v["x_mid"], v["notch_w"], v["a0"], v["y_bottom"])
        x, r = a["x"], a["r"]
        self.assertTrue(np.all(slot.distance(x) >= r - 1e-12), name)   # no disk in the slot
        dmax = 2 * v["rmax"]
        # depth: the column above the slot is filled from the tip to within one diameter
        col = np.abs(x[:, 0] - v["x_mid"]) < 0.5 * v["notch_w"]
        self.assertTrue(np.any(col))
        self.assertLessEqual((x[col, 1] - r[col]).min(), v["a0"] + dmax, name)
        self.assertGreaterEqual((x[col, 1] - r[col]).min(), v["a0"] - 1e-12, name)
        # width: on each side, material reaches the slot face within one diameter
        low = (x[:, 1] < 0.5 * v["a0"])
        left = low & (x[:, 0] < v["x_mid"])
        right = low & (x[:, 0] > v["x_mid"])
        self.assertGreaterEqual(v["x_mid"] - 0.5 * v["notch_w"] - (x[left, 0] + r[left]).max(), -1e-12)
        self.assertLessEqual(v["x_mid"] - 0.5 * v["notch_w"] - (x[left, 0] + r[left]).max(), dmax)
        self.assertGreaterEqual((x[right, 0] - r[right]).min() - (v["x_mid"] + 0.5 * v["notch_w"]), -1e-12)
        self.assertLessEqual((x[right, 0] - r[right]).min() - (v["x_mid"] + 0.5 * v["notch_w"]), dmax)
        # CMOD gauge particles: bottom face, either side of the notch mouth
        i1, i2 = int(v["cmod_id1"]) - 1, int(v["cmod_id2"]) - 1
        self.assertLess(x[i1, 0], v["x_mid"] - 0.5 * v["notch_w"])
        self.assertGreater(x[i2, 0], v["x_mid"] + 0.5 * v["notch_w"])
        for i in (i1, i2):
            self.assertLessEqual(x[i, 1] - r[i], v["y_bottom"] + 0.5 * v["rmin"])
            self.assertLess(abs(x[i, 0] - v["x_mid"]), 0.5 * v["notch_w"] + 3 * dmax)

    def test_beam_notch_default_width(self):
        self._check("beam", 2e-3)     # 2 mm whatever the radii

    def test_notched40_given_width(self):
        self._check("notched40", 3e-3)
        v = CASES["notched40"]["vars"]
        self.assertAlmostEqual(v["S"], 0.1)
        self.assertAlmostEqual(v["D"], 0.04)


class TestTension(unittest.TestCase):
    def test_plates(self):
        c = CASES["tension"]
        a = atoms(c)
        v = c["vars"]
        typ, y = a["type"], a["x"][:, 1]
        nb1 = int(v["id_plate_bottom_hi"])
        lo2 = int(v["id_plate_top_lo"])
        self.assertEqual(int(v["id_plate_bottom_lo"]), 1)
        self.assertEqual(int(v["id_plate_top_hi"]), len(typ))
        np.testing.assert_array_equal(typ[:nb1], 3)
        np.testing.assert_array_equal(typ[lo2 - 1:], 3)
        self.assertFalse(np.any(typ[nb1:lo2 - 1] == 3))
        self.assertTrue(np.all(y[:nb1] < v["y_plate_bottom"]))
        self.assertTrue(np.all(y[lo2 - 1:] > v["y_plate_top"]))
        self.assertTrue(np.all((y[nb1:lo2 - 1] >= v["y_plate_bottom"]) & (y[nb1:lo2 - 1] <= v["y_plate_top"])))
        self.assertAlmostEqual(v["width"], 0.11 * 0.25)
        self.assertAlmostEqual(v["height"], 0.45 * 0.25)
        # plates are bonded to the specimen (type 1) so the pull is transmitted
        b = c["data"]["bonds"]
        pb = (typ[b[:, 2] - 1] == 3) | (typ[b[:, 3] - 1] == 3)
        self.assertGreater(pb.sum(), 0)
        np.testing.assert_array_equal(b[pb, 1], 1)


class TestMaterialFiles(unittest.TestCase):
    """potentials/*.params: only index variables, every name the decks need, sane values."""

    PB = ["Eb", "kappab", "lambda", "beta", "sigmat", "C", "phi", "a", "phir"]
    SB = ["kn", "ks", "Sn", "Ss", "ufn", "ufs", "mu"]
    SETS = ["classic_mortar", "modified_mortar", "concrete16", "M02", "C05", "C10", "C20",
            "two_particle", "parametric_mortar", "calibrated_mortar", "softening_C10"]

    @staticmethod
    def parse(path):
        vals = {}
        with open(path) as fh:
            for line in fh:
                s = line.split("#", 1)[0].strip()
                if not s:
                    continue
                p = s.split()
                assert len(p) == 4 and p[0] == "variable" and p[2] == "index", line
                v = p[3]
                if v.startswith("${"):
                    v = vals[v[2:-1]]
                vals[p[1]] = v
        return vals

    def test_sets(self):
        for name in self.SETS:
            path = os.path.join(ROOT, "potentials", name + ".params")
            self.assertTrue(os.path.isfile(path), path)
            v = self.parse(path)
            self.assertEqual(v["mat_name"], name)
            self.assertEqual(float(v["mat_rho"]), 2100.0)
            self.assertLessEqual(float(v["mat_rmin"]), float(v["mat_rmax"]))
            for k in ("ct_E_1", "ct_kappa_1", "ct_E_2", "ct_kappa_2", "ct_E_12", "ct_kappa_12",
                      "ct_mu"):
                self.assertGreater(float(v[k]), 0, (name, k))
            if v["mat_bond"] == "parallel":
                for t in (1, 2, 3):
                    for k in self.PB:
                        self.assertIn(f"pb_{k}_{t}", v, name)
                    self.assertGreater(float(v[f"pb_Eb_{t}"]), 1e9)       # Pa, not GPa
                    self.assertGreater(float(v[f"pb_sigmat_{t}"]), 1e5)   # Pa, not MPa
                    self.assertTrue(0 <= float(v[f"pb_beta_{t}"]) <= 1)
            else:
                self.assertEqual(v["mat_bond"], "softening")
                for t in (1, 2, 3):
                    for k in self.SB:
                        self.assertIn(f"sb_{k}_{t}", v, name)
                    # elastic limits below the softening parameters (doc/theory/softening_bond.md)
                    self.assertLess(float(v[f"sb_Sn_{t}"]) / float(v[f"sb_kn_{t}"]),
                                    float(v[f"sb_ufn_{t}"]))
                    self.assertLess(float(v[f"sb_Ss_{t}"]) / float(v[f"sb_ks_{t}"]),
                                    float(v[f"sb_ufs_{t}"]))
        c10 = self.parse(os.path.join(ROOT, "potentials", "C10.params"))
        self.assertEqual([float(c10[f"pb_Eb_{t}"]) for t in (1, 2, 3)], [18.3e9, 14.6e9, 30.1e9])
        self.assertEqual([float(c10[f"pb_C_{t}"]) for t in (1, 2, 3)], [51.3e6, 41.0e6, 288.6e6])


LMP = os.environ.get("CDEM_LMP", "")


@unittest.skipUnless(LMP and os.access(LMP, os.X_OK), "CDEM_LMP (our lmp) not available")
class TestLoadsInLammps(unittest.TestCase):
    def test_read_data(self):
        for name in ("beam", "tension", "disc"):
            c = CASES[name]
            deck = ("units si\ndimension 2\nboundary f f p\natom_style bpm/sphere\n"
                    "special_bonds lj/coul 1 1 1\n"
                    f"read_data {c['prefix']}.data\ninclude {c['prefix']}.vars\n"
                    f"include {ROOT}/potentials/C10.params\n"
                    "group plates type 3\n"
                    'print "LOADED ${natoms} ${nbonds}"\n')
            p = subprocess.run([LMP, "-nocite", "-log", "none", "-echo", "none"], input=deck,
                               capture_output=True, text=True, timeout=120, cwd=TMP)
            self.assertEqual(p.returncode, 0, p.stdout[-2000:] + p.stderr[-2000:])
            self.assertNotIn("ERROR", p.stdout)
            d = c["data"]
            self.assertIn(f"LOADED {d['natoms']} {d['nbonds']}", p.stdout)
            self.assertIn(f"{d['natoms']} atoms", p.stdout)
            self.assertIn(f"{d['nbonds']} bonds", p.stdout)


if __name__ == "__main__":
    unittest.main()


class TestRadiusDistribution(unittest.TestCase):
    def test_volume_uniform_draws(self):
        from cdem.generate.pack import mean_particle_volume, sample_radii
        rng = np.random.default_rng(11)
        n = 200000
        for dim in (2, 3):
            lo, hi = 0.25e-3, 0.5e-3
            r = np.sort(sample_radii(rng, n, dim, lo, hi, "volume"))
            self.assertGreaterEqual(r.min(), lo)
            self.assertLessEqual(r.max(), hi)
            cdf = (lo ** (1 - dim) - r ** (1 - dim)) / (lo ** (1 - dim) - hi ** (1 - dim))
            ks = np.max(np.abs(cdf - (np.arange(1, n + 1) - 0.5) / n))
            self.assertLess(ks, 1.95 / np.sqrt(n), dim)          # 0.1 % critical value
            # equal solid volume per radius interval: the volume in the lower and upper
            # half of [lo, hi] is the same
            v = r ** dim
            mid = 0.5 * (lo + hi)
            self.assertAlmostEqual(v[r < mid].sum() / v.sum(), 0.5, delta=0.01)
            pref = np.pi if dim == 2 else 4.0 / 3.0 * np.pi
            mc = pref * v
            self.assertLess(abs(mc.mean() - mean_particle_volume(dim, lo, hi, "volume")),
                            3 * mc.std() / np.sqrt(n), dim)
            rn = sample_radii(rng, n, dim, lo, hi, "number")
            mn = pref * rn ** dim
            self.assertLess(abs(mn.mean() - mean_particle_volume(dim, lo, hi, "number")),
                            3 * mn.std() / np.sqrt(n), dim)
        with self.assertRaises(ValueError):
            sample_radii(rng, 3, 2, lo, hi, "mass")

    def test_count_and_report(self):
        c = CASES["rect_count"]
        st = c["json"]["stats"]
        pk = st["pack"]
        self.assertEqual(pk["N"], 400)
        self.assertEqual(pk["deleted"], 0)
        self.assertEqual(st["natoms"] + st["floaters_deleted"], 400)
        # more small particles than a number-uniform draw: mean radius below the midpoint
        r = atoms(c)["r"]
        self.assertLess(r.mean(), 0.5 * (0.25e-3 + 0.5e-3))
        # stress-free: no contact overlaps, nothing locked in
        self.assertEqual(st["contacts"]["count"], 0)
        self.assertEqual(st["locked_in_mean_stress_over_Estar"], 0.0)

    def test_locked_in_stress_formula(self):
        """Two overlapping disks: p = F d / (2 V), F = E* 2 r_min ov / (R_i + R_j)."""
        from cdem.generate import bonds as gb
        x = np.array([[0.0, 0.0], [1.9e-3, 0.0]])
        r = np.array([1e-3, 1e-3])
        tree = cKDTree(x)
        p = gb.locked_in_mean_stress(tree, x, r, 1e-4, 2)
        f = 2e-3 * 0.1e-3 / 2e-3
        self.assertAlmostEqual(p, f * 1.9e-3 / (2 * 1e-4), delta=1e-15)
        cs = gb.contact_stats(tree, x, r)
        self.assertEqual(cs["count"], 1)
        self.assertAlmostEqual(cs["max_overlap"], 0.1e-3, delta=1e-15)


class TestBadInput(unittest.TestCase):
    """Refused input: exit code 2, a message naming the value, no traceback."""

    def _refused(self, args, word):
        """gen.main in-process (the CLI's own entry point; one subprocess case below)."""
        import contextlib
        import io
        err = io.StringIO()
        with contextlib.redirect_stderr(err):
            rc = gen.main(args + ["-q", "-o", os.path.join(TMP, "bad")])
        self.assertEqual(rc, 2, (args, err.getvalue()))
        self.assertIn("generate: error:", err.getvalue())
        self.assertIn(word, err.getvalue())
        self.assertFalse(os.path.exists(os.path.join(TMP, "bad.data")))

    def test_cli_exit_code(self):
        p = subprocess.run([sys.executable, os.path.join(ROOT, "tools", "generate"), "rect",
                            "--phi", "1.2", "-q", "-o", os.path.join(TMP, "bad")],
                           capture_output=True, text=True)
        self.assertEqual(p.returncode, 2)
        self.assertIn("generate: error: --phi 1.2", p.stderr)
        self.assertNotIn("Traceback", p.stderr)

    def test_gap_and_gap_tol_exclusive(self):
        p = subprocess.run([sys.executable, os.path.join(ROOT, "tools", "generate"), "rect",
                            "--gap", "5e-5", "--gap-tol", "0.2", "-q", "-o",
                            os.path.join(TMP, "bad")], capture_output=True, text=True)
        self.assertEqual(p.returncode, 2)
        self.assertIn("--gap", p.stderr)
        self.assertIn("not allowed with", p.stderr)
        self.assertFalse(os.path.exists(os.path.join(TMP, "bad.data")))

    def test_cases(self):
        sq = ["rect", "--width", "0.02", "--height", "0.02"]
        self._refused(sq + ["--phi", "1.2"], "--phi 1.2")
        self._refused(sq + ["--phi", "0"], "--phi 0")
        self._refused(sq + ["--dim", "3", "--thickness", "0.02", "--phi", "0.8"], "--phi 0.8")
        self._refused(sq + ["--rmin", "2e-3", "--rmax", "1e-3"], "--rmin 0.002")
        self._refused(sq + ["--rmin=-1e-3"], "--rmin -0.001")
        self._refused(sq + ["--dim", "3", "--thickness=-0.01"], "--thickness -0.01")
        self._refused(sq + ["--count", "0"], "--count 0")
        self._refused(sq + ["--gap=-1e-5"], "--gap -1e-05")
        self._refused(sq + ["--gap", "1e-3"], "--gap 0.001")      # >= rmax 0.5 mm
        # non-convergence: the final shrink would take radii below rmin
        self._refused(sq + ["--rmin", "0.5e-3", "--rmax", "1e-3", "--max-iter", "20"],
                      "did not converge")
        beam = ["beam", "--depth", "0.05", "--rmin", "1e-3", "--rmax", "2e-3"]
        self._refused(beam + ["--notch-width", "0.3"], "--notch-width 0.3")
        self._refused(beam + ["--notch-depth-ratio", "1.0"], "--notch-depth-ratio 1")
        self._refused(["disc", "--diameter", "0.004", "--rmin", "1e-3", "--rmax", "2e-3"],
                      "0.004 m across")
        self._refused(beam + ["--material", "C10", "--layout", os.path.join(TMP, "none.json")],
                      "none.json")
        self._refused(beam + ["--layout", CASES["beam"]["prefix"] + ".json"], "no aggregates")
        self._refused(["tension", "--scale", "0.1", "--rmin", "0.5e-3", "--rmax", "1e-3",
                       "--plate-thickness", "0.03"], "plates thicker")
