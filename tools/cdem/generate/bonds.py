"""Bonds between touching particles, their types, and packing statistics."""
import numpy as np

# bond types (fixed, see potentials/*.params)
BOND_MATRIX, BOND_ITZ, BOND_AGGREGATE = 1, 2, 3
# atom types
ATOM_MATRIX, ATOM_AGGREGATE, ATOM_PLATE = 1, 2, 3


def candidate_pairs(tree, x, r, extra, split=None):
    """Pairs (N, 2) that include every pair with d < r_i + r_j + extra: one cKDTree search with
    cut-off 2 max(r) + extra, or (split given and radii above it: a multi-resolution specimen)
    the radius-grouped search of pack.grouped_pairs."""
    if split is not None and r.max() > split * (1.0 + 1e-12):
        from .pack import grouped_pairs
        i, j = grouped_pairs(x, r, extra, split)
        return np.stack([i, j], axis=1)
    return tree.query_pairs(2.0 * r.max() + extra, output_type="ndarray")


def find_bonds(tree, x, r, gap_tol, split=None):
    """Pairs (i < j) whose surface gap d - r_i - r_j is <= gap_tol (absolute length; or one
    tolerance per particle, an array: the pair's is the mean of its two)."""
    tol = np.asarray(gap_tol, dtype=float)
    pairs = candidate_pairs(tree, x, r, float(tol.max()), split)
    if pairs.size == 0:
        return np.zeros((0, 2), dtype=np.int64), np.zeros(0)
    i, j = pairs[:, 0], pairs[:, 1]
    gap = np.linalg.norm(x[j] - x[i], axis=1) - r[i] - r[j]
    keep = gap <= (gap_tol if tol.ndim == 0 else 0.5 * (tol[i] + tol[j]))
    b = np.stack([np.minimum(i, j), np.maximum(i, j)], axis=1)[keep]
    return b, gap[keep]


def bond_types(bonds, owner):
    """Type per bond from the phases of its two particles.

    owner: aggregate index per particle, -1 for matrix (plates count as matrix).
    1 = matrix-matrix, 2 = matrix-aggregate or two different aggregates (ITZ),
    3 = both in the same aggregate.
    """
    oi, oj = owner[bonds[:, 0]], owner[bonds[:, 1]]
    t = np.full(bonds.shape[0], BOND_ITZ, dtype=np.int64)
    t[(oi < 0) & (oj < 0)] = BOND_MATRIX
    t[(oi >= 0) & (oi == oj)] = BOND_AGGREGATE
    return t


def fabric(x, bonds):
    """Fabric tensor (1/Nc) sum n n^T over bond normals; returns (tensor, min/max eigenvalue)."""
    if bonds.shape[0] == 0:
        return np.zeros((x.shape[1], x.shape[1])), float("nan")
    n = x[bonds[:, 1]] - x[bonds[:, 0]]
    n /= np.linalg.norm(n, axis=1)[:, None]
    F = n.T @ n / n.shape[0]
    ev = np.linalg.eigvalsh(F)
    return F, float(ev[0] / ev[-1])


def max_overlap(tree, x, r, split=None):
    """Largest pair overlap r_i + r_j - d (<= 0 means none), over all pairs."""
    pairs = candidate_pairs(tree, x, r, 0.0, split)
    if pairs.size == 0:
        return 0.0
    ov = r[pairs[:, 0]] + r[pairs[:, 1]] - np.linalg.norm(x[pairs[:, 1]] - x[pairs[:, 0]], axis=1)
    return float(ov.max())


def coordination_stats(n_atoms, bonds, mask=None):
    """Bonds per particle over the particles selected by mask (all by default)."""
    deg = np.bincount(bonds.ravel(), minlength=n_atoms) if bonds.size else np.zeros(n_atoms, int)
    d = deg if mask is None else deg[mask]
    return {
        "mean": float(d.mean()) if d.size else 0.0,
        "min": int(d.min()) if d.size else 0,
        "max": int(d.max()) if d.size else 0,
        "n_zero": int((d == 0).sum()),
        "n_one": int((d == 1).sum()),
        "histogram": np.bincount(d).tolist(),
    }, deg


def _overlapping_pairs(tree, x, r, split=None):
    pairs = candidate_pairs(tree, x, r, 0.0, split)
    if pairs.size == 0:
        return pairs.reshape(0, 2), np.zeros(0), np.zeros(0)
    d = np.linalg.norm(x[pairs[:, 1]] - x[pairs[:, 0]], axis=1)
    ov = r[pairs[:, 0]] + r[pairs[:, 1]] - d
    k = ov > 0
    return pairs[k], ov[k], d[k]


def contact_stats(tree, x, r, mask=None, split=None):
    """Overlapping pairs (contacts that carry a force in LAMMPS at step 0): count, contacts
    per particle (over mask), largest and mean overlap."""
    pairs, ov, _ = _overlapping_pairs(tree, x, r, split)
    n = x.shape[0]
    deg = np.bincount(pairs.ravel(), minlength=n) if pairs.size else np.zeros(n, int)
    d = deg if mask is None else deg[mask]
    return {"count": int(ov.size), "per_particle": float(d.mean()) if d.size else 0.0,
            "max_overlap": float(ov.max()) if ov.size else 0.0,
            "mean_overlap": float(ov.mean()) if ov.size else 0.0}


def locked_in_mean_stress(tree, x, r, volume, dim, split=None):
    """Mean stress p = (1 / (dim V)) sum_c F_c d_c of the contact forces locked in the packing
    by its overlaps, divided by the contact modulus E* (k_n = E* A_c / (R_i + R_j), A_c = 2 r_min
    per unit thickness in 2D, pi r_min^2 in 3D); compression positive.  V: specimen area
    (2D, unit thickness) or volume (3D)."""
    pairs, ov, d = _overlapping_pairs(tree, x, r, split)
    if ov.size == 0:
        return 0.0
    ri, rj = r[pairs[:, 0]], r[pairs[:, 1]]
    rc = np.minimum(ri, rj)
    ac = 2.0 * rc if dim == 2 else np.pi * rc ** 2
    f = ac / (ri + rj) * ov                      # force / E*
    return float((f * d).sum() / (dim * volume))
