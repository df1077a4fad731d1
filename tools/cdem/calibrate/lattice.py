"""Starting stiffnesses: the elasticity of a regular 2D hexagonal lattice."""
import math

from ..errors import InputError


# ----------------------------------------------------------------------------
# starting values
# ----------------------------------------------------------------------------


def hexagonal_lattice_stiffness(E, nu, thickness=1.0):
    """Contact stiffnesses of a regular 2D hexagonal lattice with modulus E, nu.

    k_n = E t / (sqrt(3) (1 - nu)),  k_s = E t (1 - 3 nu) / (sqrt(3) (1 - nu^2))
    (doc/theory/parameters.md#calibration-method; plane stress, t = model thickness, 1 m by default so k in N/m
    per metre of thickness).  k_s < 0 for nu > 1/3: a hexagonal lattice
    cannot have a larger Poisson's ratio.  Returns (k_n, k_s, k_n/k_s).
    """
    if not -1.0 < nu < 1.0 / 3.0:
        raise InputError("hexagonal lattice needs -1 < nu < 1/3 (got %g)" % nu)
    kn = E * thickness / (math.sqrt(3.0) * (1.0 - nu))
    ks = E * thickness * (1.0 - 3.0 * nu) / (math.sqrt(3.0) * (1.0 - nu ** 2))
    return kn, ks, kn / ks


def lattice_elastic_constants(kn, ks, thickness=1.0):
    """Inverse of :func:`hexagonal_lattice_stiffness`: (E, nu).

    nu = (k_n - k_s) / (3 k_n + k_s),  E = sqrt(3) k_n (1 - nu) / t.
    """
    nu = (kn - ks) / (3.0 * kn + ks)
    return math.sqrt(3.0) * kn * (1.0 - nu) / thickness, nu
