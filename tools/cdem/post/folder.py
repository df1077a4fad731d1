"""Reading a deck's output folder: meta.txt, curve.txt (validated), events, bond and atom
snapshots, load stages; small helpers shared by the post-processing modules."""
import csv
import glob
import math
import os

import numpy as np

from . import analysis, lammps_io
from ..errors import InputError

MM = 1e3


def log(msg):
    print("[postprocess] " + msg, flush=True)


def read_meta(outdir):
    path = os.path.join(outdir, "meta.txt")
    return lammps_io.read_keyvalue(path) if os.path.exists(path) else {}


def read_curve(outdir, force_col="force", sign=True, also=("cmod", "disp")):
    """curve.txt, validated (analysis.check_force_curve: rows present, force finite,
    no spike, with ``sign`` not mostly negative; the ``also`` columns finite)."""
    path = os.path.join(outdir, "curve.txt")
    if not os.path.exists(path):
        raise InputError("no curve.txt in %s" % outdir)
    c = lammps_io.read_columns(path)
    if not c.columns:
        raise InputError("%s: empty file (no header, no data rows)" % path)
    if force_col not in c:
        raise InputError("%s: no %s column (columns: %s)" % (
            path, force_col, " ".join(c.columns) or "none: empty file"))
    step = c.get("step")
    analysis.check_force_curve(c[force_col], step, path, force_col, sign=sign)
    for k in also:
        if k in c:
            analysis.check_finite(c[k], step, path, k)
    return c


def meta_float(meta, k, default=None, source="meta.txt"):
    """meta[k] as a float (default if absent); InputError naming a non-numeric value."""
    if k not in meta or meta[k] is None:
        return default
    try:
        return float(meta[k])
    except (TypeError, ValueError):
        raise InputError("%s: %s = %r is not a number" % (source, k, meta[k])) from None


def geometry(meta, D=None, L=None, S=None, a0=None, b=None, rho=None, gravity=None):
    """Beam geometry from meta.txt, the given values overriding; refused
    (InputError) if impossible: D, b, S, L <= 0, a0 outside [0, D), rho < 0."""
    g = {}
    for k, v in (("D", D), ("L", L), ("S", S), ("a0", a0), ("b", b), ("rho", rho)):
        g[k] = float(v) if v is not None else meta_float(meta, k)
    grav = gravity
    g["gravity"] = bool(int(grav)) if grav is not None else bool(int(meta.get("gravity", 0)))
    analysis.check_beam_geometry(g["D"], g["a0"], g["b"], g["S"], g["L"], g["rho"],
                                 source="beam geometry (meta.txt / options)")
    return g


def frame(outdir, meta, atoms=None, bonds=None):
    """(x_mid, y_bottom): mid-span abscissa and bottom-face height.

    meta.txt keys x_mid / y_bottom win; else from the first atoms snapshot
    (extent of the particle discs); else from bond midpoints; else (L/2, 0).
    """
    xm, yb = meta.get("x_mid"), meta.get("y_bottom")
    if xm is not None and yb is not None:
        return float(xm), float(yb)
    if atoms is None:
        p = atom_files(outdir)
        if p:
            it = lammps_io.iter_dump(p)
            atoms = next(it, None)
    if atoms is not None and atoms.count:
        r = atoms["radius"] if "radius" in atoms else 0.0
        x0 = float(np.min(atoms["x"] - r))
        x1 = float(np.max(atoms["x"] + r))
        y0 = float(np.min(atoms["y"] - r))
        return (float(xm) if xm is not None else 0.5 * (x0 + x1),
                float(yb) if yb is not None else y0)
    if bonds is not None and len(bonds["x"]):
        return (float(xm) if xm is not None else 0.5 * (bonds["x"].min() + bonds["x"].max()),
                float(yb) if yb is not None else float(bonds["y"].min()))
    L = float(meta.get("L", 0.0))
    return (float(xm) if xm is not None else 0.5 * L, float(yb) if yb is not None else 0.0)


def stages_from_curve(curve, smooth=1, pre=analysis.PRE_STAGES, post=analysis.POST_STAGES):
    return analysis.load_stages(curve["force"], curve.get("step"), curve.get("time"),
                                pre=pre, post=post, smooth=smooth)


def atom_files(outdir):
    """atoms.txt (one file, many snapshots) or the pattern atoms.*.txt (one file per
    snapshot, as the decks write), or None."""
    single = os.path.join(outdir, "atoms.txt")
    if os.path.exists(single):
        return single
    many = glob.glob(os.path.join(outdir, "atoms.*.txt"))
    return os.path.join(outdir, "atoms.*.txt") if many else None


def read_events(outdir):
    """events.txt as one deduplicated table, or None."""
    path = os.path.join(outdir, "events.txt")
    if not os.path.exists(path):
        return None
    return lammps_io.concat_snapshots(lammps_io.read_dump_local(path), dedupe=True)


def bond_files(outdir):
    single = os.path.join(outdir, "bonds.txt")
    if os.path.exists(single):
        return single
    many = glob.glob(os.path.join(outdir, "bonds.*.txt"))
    return os.path.join(outdir, "bonds.*.txt") if many else None


def stage_for_step(stages, step, tol):
    best, dbest = None, None
    for st in stages:
        if st["step"] is None:
            continue
        d = abs(st["step"] - step)
        if dbest is None or d < dbest:
            best, dbest = st, d
    if best is not None and dbest <= tol:
        return best["label"]
    return "step %d" % step


def fmt_mm(v):
    return "%.2f mm" % (v * MM)


def read_csv(path):
    """Rows of a CSV file as dicts; InputError if it has none."""
    with open(path, newline="") as fh:
        rows = list(csv.DictReader(fh))
    if not rows:
        raise InputError("%s: empty" % path)
    return rows


def csv_column(rows, names, scale):
    """First existing column of ``names`` (each with its SI factor)."""
    for n, f in zip(names, scale):
        if n in rows[0]:
            out = []
            for i, r in enumerate(rows):
                try:
                    v = float(r[n])
                except (TypeError, ValueError):
                    v = float("nan")
                if not math.isfinite(v):
                    raise InputError("CSV row %d: %s = %r is not a finite number"
                                     % (i + 2, n, r[n]))
                out.append(v)
            return np.array(out) * f
    raise InputError("CSV needs one of the columns %s" % ", ".join(names))
