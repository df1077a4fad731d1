"""Writers: LAMMPS data file (atom_style bpm/sphere), LAMMPS variables include, JSON stats."""
import json
import re

import numpy as np


def write_data(path, title, box, ids, mol, typ, diam, dens, x, bonds, btype,
               n_atom_types=3, n_bond_types=3):
    """LAMMPS data file for atom_style bpm/sphere.

    Atoms columns: id molecule type diameter density x y z.
    Bonds columns: id type atom1 atom2.
    """
    n, dim = x.shape
    z = x[:, 2] if dim == 3 else np.zeros(n)
    with open(path, "w") as fh:
        fh.write(f"LAMMPS data file: {title}\n\n")
        fh.write(f"{n} atoms\n{bonds.shape[0]} bonds\n")
        fh.write(f"{n_atom_types} atom types\n{n_bond_types} bond types\n\n")
        for k, name in enumerate(("x", "y", "z")):
            fh.write(f"{box[k][0]:.12g} {box[k][1]:.12g} {name}lo {name}hi\n")
        fh.write("\nAtoms # bpm/sphere\n\n")
        fmt = "%d %d %d %.12g %.8g %.12g %.12g %.12g\n"
        chunk = 200000
        for s in range(0, n, chunk):
            e = min(n, s + chunk)
            fh.write("".join(map(fmt.__mod__, zip(
                ids[s:e].tolist(), mol[s:e].tolist(), typ[s:e].tolist(), diam[s:e].tolist(),
                dens[s:e].tolist(), x[s:e, 0].tolist(), x[s:e, 1].tolist(), z[s:e].tolist()))))
        if bonds.shape[0]:
            fh.write("\nBonds\n\n")
            fmt = "%d %d %d %d\n"
            nb = bonds.shape[0]
            bid = np.arange(1, nb + 1)
            for s in range(0, nb, chunk):
                e = min(nb, s + chunk)
                fh.write("".join(map(fmt.__mod__, zip(
                    bid[s:e].tolist(), btype[s:e].tolist(),
                    bonds[s:e, 0].tolist(), bonds[s:e, 1].tolist()))))


def read_data(path):
    """Minimal reader for files written by write_data (used by tests and plots).

    Returns dict with header counts, box, and arrays: atoms (N, 8) float
    [id mol type diameter density x y z] and bonds (M, 4) int [id type a1 a2].
    """
    out = {"box": [None, None, None]}
    with open(path) as fh:
        lines = fh.read().split("\n")
    k = 1
    while k < len(lines):
        s = lines[k].strip()
        if s.startswith("Atoms"):
            break
        p = s.split()
        if s.endswith("atoms"):
            out["natoms"] = int(p[0])
        elif s.endswith(" bonds"):
            out["nbonds"] = int(p[0])
        elif s.endswith("atom types"):
            out["natomtypes"] = int(p[0])
        elif s.endswith("bond types"):
            out["nbondtypes"] = int(p[0])
        for ax, nm in enumerate("xyz"):
            if s.endswith(f"{nm}lo {nm}hi"):
                out["box"][ax] = (float(p[0]), float(p[1]))
        k += 1
    n = out["natoms"]
    k += 2
    out["atoms"] = np.loadtxt(lines[k:k + n], ndmin=2) if n else np.zeros((0, 8))
    k += n
    nb = out.get("nbonds", 0)
    if nb:
        while not lines[k].strip().startswith("Bonds"):
            k += 1
        k += 2
        out["bonds"] = np.loadtxt(lines[k:k + nb], dtype=np.int64, ndmin=2)
    else:
        out["bonds"] = np.zeros((0, 4), dtype=np.int64)
    return out


def write_vars(path, header, numeric, strings):
    """LAMMPS include file: `variable NAME equal VALUE` (numbers), `variable NAME string S`."""
    with open(path, "w") as fh:
        for line in header:
            fh.write(f"# {line}\n")
        for name, val in strings.items():
            fh.write(f"variable {name} string {val}\n")
        for name, val in numeric.items():
            if isinstance(val, (int, np.integer)):
                fh.write(f"variable {name} equal {int(val)}\n")
            else:
                fh.write(f"variable {name} equal {float(val):.12g}\n")


def _jsonable(o):
    if isinstance(o, dict):
        return {k: _jsonable(v) for k, v in o.items()}
    if isinstance(o, (list, tuple)):
        return [_jsonable(v) for v in o]
    if isinstance(o, np.ndarray):
        return _jsonable(o.tolist())
    if isinstance(o, np.integer):
        return int(o)
    if isinstance(o, np.floating):
        return float(o)
    return o


def write_json(path, stats):
    txt = json.dumps(_jsonable(stats), indent=1, sort_keys=False)
    # put innermost lists of numbers on one line
    txt = re.sub(r"\[\s+([-+0-9.eE,\s]+?)\s+\]", lambda m: "[" + " ".join(m.group(1).split()) + "]",
                 txt)
    with open(path, "w") as fh:
        fh.write(txt + "\n")
