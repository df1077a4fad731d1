"""3D (spheres): a generated 3D packing sits still in lmp with the project's 3D settings
(examples/common/setup.lmp with -var dim 3), and the 3D compression deck
(examples/calibration/in.compression3d) on a coarse 40 mm M02 cube (about 1 000 spheres,
radii 1.5-2.5 mm, platens at 0.1 m/s) writes a complete results.txt and gives the same
failure events on 1 and 2 MPI ranks.

Rank invariance, measured (issue 12; two packings, seeds 1 and 2, 1 046 / 1 049 spheres):
- undamped (-var damping 0): the event lists (step, bond ids, mode) of 1 and 2 ranks are
  identical over the whole run, peak and post-peak (2 232 events, seed 1), the force curves
  equal to 1e-10;
- with the deck's local damping (damping/cundall 0.7) the runs separate from round-off:
  the damping switches between x 0.3 and x 1.7 on the sign of f.v, which round-off decides
  for the many near-equilibrium components, so a 1e-16 difference becomes 1e-6 of the force
  within 1 000 steps.  Measured on the two seeds: the first 16 failures are the same bonds
  (the first one within one step), peak_force differs by 0.67 % / 0.04 %, E by 0.10 % /
  0.01 % (seed-to-seed: peak 0.4 %, E 2 %).  Asserted: the first 10 failures the same
  bonds and modes, peak within 2 %, E within 1 %.
"""
import os
import subprocess
import sys
import unittest

import numpy as np

import cdemtest as ct
from cdem.post import derive, lammps_io

GEN = os.path.join(ct.ROOT, "tools", "generate")
PY = sys.executable or "/usr/bin/python3"
DECK = os.path.join(ct.ROOT, "examples", "calibration", "in.compression3d")


def generate(prefix, *args):
    subprocess.run([PY, GEN, "rect", "--dim", "3", "--material", "M02", "--phi", "0.6"]
                   + list(args) + ["-q", "-o", prefix], check=True, capture_output=True,
                   text=True, timeout=300)
    return prefix


def natoms(prefix):
    """natoms of a generator .vars file (``variable natoms equal N``)."""
    with open(prefix + ".vars") as fh:
        return next(int(ln.split()[3]) for ln in fh if ln.split()[:2] == ["variable", "natoms"])


def events(outdir):
    """Failure events as sorted (step, id1 < id2, mode) tuples."""
    dt = float(lammps_io.read_keyvalue(os.path.join(outdir, "meta.txt"))["dt"])
    e = ct.read_dump_local(os.path.join(outdir, "events.txt"))
    if not e:
        return []
    step = np.rint(e["time"] / dt).astype(int)
    i, j = e["id1"].astype(int), e["id2"].astype(int)
    return sorted(zip(step, np.minimum(i, j), np.maximum(i, j), e["mode"].astype(int)))


class Packing3DSitsStill(ct.LammpsTestCase):
    def test_packing_sits_still(self):
        """A few hundred spheres with the deck's 3D styles (bonds + contact, dt of
        styles.lmp), no load, no damping: no kinetic energy, no displacement, no force."""
        spec = generate(os.path.join(self.work, "spec"), "--width", "0.03", "--height", "0.03",
                        "--b", "0.03", "--rmin", "2e-3", "--rmax", "3e-3", "--seed", "3")
        deck = f"""
include {ct.ROOT}/examples/common/setup.lmp
fix nve all nve/sphere
compute dsp all displace/atom
compute dmax all reduce max c_dsp[4]
variable fa atom abs(fx)+abs(fy)+abs(fz)
compute tq all property/atom tqx tqy tqz
variable ta atom abs(c_tq[1])+abs(c_tq[2])+abs(c_tq[3])
compute fmax all reduce max v_fa v_ta
compute er all erotate/sphere
compute nb all nbond/atom
compute sumnb all reduce sum c_nb
thermo_style custom step atoms ke c_er c_dmax c_fmax[1] c_fmax[2] c_sumnb
thermo_modify format float %.10g norm no
thermo 100
run 400
"""
        log = ct.run(deck, self.work, variables={"root": ct.ROOT, "data": spec, "dim": 3,
                                                 "material": "M02"})
        self.assertIn("dt_stable", log)
        rows = ct.thermo_rows(log, 8)
        self.assertEqual(len(rows), 5)
        n = natoms(spec)
        self.assertTrue(200 <= n <= 1000, n)
        self.assertTrue(np.all(rows[:, 1] == n))
        self.assertTrue(np.all(rows[:, 7] == rows[0, 7]) and rows[0, 7] > 2 * n, rows[:, 7])
        # nothing moves: the bonds take their reference length at the first evaluation and
        # the packing leaves no contact overlap
        np.testing.assert_array_equal(rows[:, 2:7], 0.0)


class Cube3D(ct.LammpsTestCase):
    """The coarse cube through in.compression3d; runs shared by the tests of the class."""
    spec = None
    _runs = {}

    @classmethod
    def setUpClass(cls):
        cls.base = ct.scratch_dir("cdem_3d_")
        cls.spec = generate(os.path.join(cls.base, "cube40_3d"), "--width", "0.04", "--height",
                            "0.04", "--b", "0.04", "--rmin", "1.5e-3", "--rmax", "2.5e-3",
                            "--seed", "1")

    def run_cube(self, np_, damping="0.7", dumps=0):
        key = (np_, damping, dumps)
        if key not in Cube3D._runs:
            out = os.path.join(self.base, "np%d_d%s_%d" % (np_, damping, dumps))
            log = ct.run("include %s\n" % DECK, out, np_=np_, timeout=900,
                         variables={"root": ct.ROOT, "data": self.spec, "outdir": out,
                                    "material": "M02", "vplaten": 0.1, "damping": damping,
                                    "dumps": dumps})
            derive.derive_deck(DECK, out)
            Cube3D._runs[key] = (out, log)
        return Cube3D._runs[key][0]

    def results(self, out):
        return lammps_io.read_keyvalue(os.path.join(out, "results.txt"))

    def test_results(self):
        out = self.run_cube(1, dumps=1)
        r = self.results(out)
        for k in ("peak_force", "strength", "E", "poisson", "E_platen", "strain_at_peak"):
            self.assertIn(k, r, "results.txt lacks %s" % k)
            self.assertTrue(np.isfinite(float(r[k])) and float(r[k]) > 0, "%s = %s" % (k, r[k]))
        self.assertEqual(int(r["nprocs"]), 1)
        self.assertTrue(900 < int(r["natoms"]) < 1200, r["natoms"])
        self.assertAlmostEqual(r["strength"] / (r["peak_force"] / 0.04 ** 2), 1.0, places=9)
        self.assertTrue(5e9 < r["E"] < 6e10, r["E"])              # order of the mortar's 25 GPa
        self.assertTrue(20e6 < r["strength"] < 200e6, r["strength"])
        self.assertTrue(0.0 < r["poisson"] < 0.5, r["poisson"])
        self.assertTrue(r["stop_reason"].startswith("force_below"), r["stop_reason"])
        self.assertGreater(r["n_tension"] + r["n_shear"], 100)
        meta = lammps_io.read_keyvalue(os.path.join(out, "meta.txt"))
        self.assertEqual(int(meta["dimension"]), 3)
        self.assertAlmostEqual(float(meta["D"]), 0.04)
        # real 3D masses: rho_bulk = packing fraction x 2100 kg/m^3
        self.assertTrue(0.5 * 2100 < float(meta["rho"]) < 0.7 * 2100, meta["rho"])
        c = lammps_io.read_columns(os.path.join(out, "curve.txt"))
        self.assertGreater(len(c["force"]), 50)
        # lat is the mean of the x and z widening (W = D here); both widen under compression
        ipk = int(np.argmax(c["force"]))
        np.testing.assert_allclose(c["lat"], 0.5 * (c["lat_x"] + c["lat_z"]), rtol=1e-6, atol=1e-12)
        self.assertGreater(c["lat_x"][ipk], 0)
        self.assertGreater(c["lat_z"][ipk], 0)
        # the two platens carry the same force before the peak (quasi-static enough)
        pre = slice(len(c["force"]) // 4, ipk)
        self.assertLess(np.abs(c["imbalance"][pre] / c["force"][pre]).max(), 0.05)
        dumps = [f for f in os.listdir(out) if f.startswith("atoms.")]
        self.assertTrue(dumps)
        with open(os.path.join(out, dumps[0])) as fh:
            self.assertIn(" vz ", fh.read())

    def test_ranks_undamped_identical_events(self):
        """damping 0: the same events, step by step, on 1 and 2 ranks (whole run)."""
        o1, o2 = self.run_cube(1, "0"), self.run_cube(2, "0")
        e1, e2 = events(o1), events(o2)
        self.assertGreater(len(e1), 500)
        self.assertEqual(len(e1), len(set(e1)), "an event recorded twice")
        self.assertEqual(e1, e2)
        r1, r2 = self.results(o1), self.results(o2)
        self.assertEqual(int(r2["nprocs"]), 2)
        for k in ("n_tension", "n_shear", "step_peak", "steps"):
            self.assertEqual(r1[k], r2[k], k)
        self.assertAlmostEqual(r1["peak_force"] / r2["peak_force"], 1.0, places=9)
        self.assertLess(int(r1["step_peak"]), int(r1["steps"]))    # events past the peak too

    def test_ranks_damped(self):
        """Deck defaults (local damping 0.7): the first failures the same bonds, peak and E
        close (the tolerances: module docstring)."""
        o1, o2 = self.run_cube(1, dumps=1), self.run_cube(2)
        e1, e2 = events(o1), events(o2)
        self.assertGreater(len(e1), 100)
        first = lambda e: set((i, j, m) for _, i, j, m in e[:10])   # noqa: E731
        self.assertEqual(first(e1), first(e2))
        self.assertLessEqual(abs(e1[0][0] - e2[0][0]), 2)            # first failure's step
        r1, r2 = self.results(o1), self.results(o2)
        self.assertAlmostEqual(r2["peak_force"] / r1["peak_force"], 1.0, delta=0.02)
        self.assertAlmostEqual(r2["E"] / r1["E"], 1.0, delta=0.01)

    def test_guards(self):
        """in.compression3d refuses a 2D specimen and the softening bond."""
        d2 = os.path.join(self.base, "square2d")
        subprocess.run([PY, GEN, "rect", "--width", "0.02", "--height", "0.02", "--rmin", "1e-3",
                        "--rmax", "2e-3", "--material", "M02", "-q", "-o", d2], check=True,
                       capture_output=True, text=True, timeout=300)
        err = ct.run("include %s\n" % DECK, os.path.join(self.work, "g1"), expect_error=True,
                     variables={"root": ct.ROOT, "data": d2, "outdir": "o"})
        self.assertIn("2D specimen, the system is 3D", err)
        err = ct.run("include %s\n" % DECK, os.path.join(self.work, "g2"), expect_error=True,
                     variables={"root": ct.ROOT, "data": self.spec, "outdir": "o",
                                "bond": "softening"})
        self.assertIn("dim 3 needs bond parallel", err)
        # ... and the 2D deck a 3D specimen, with our message before read_data (whose own
        # error, "z coord is non-zero", does not say what to use instead)
        err = ct.run("include %s\n" % os.path.join(ct.ROOT, "examples", "calibration",
                                                    "in.compression"),
                     os.path.join(self.work, "g3"), expect_error=True,
                     variables={"root": ct.ROOT, "data": self.spec, "outdir": "o",
                                "material": "M02"})
        self.assertIn("3D specimen, the system is 2D", err)
        self.assertIn("in.compression3d", err)
        self.assertNotIn("non-zero", err)


if __name__ == "__main__":
    unittest.main()
