"""Small bonded test specimens built by LAMMPS itself (no generator needed):
a hexagonal lattice of equal disks (2D) bonded to their touching
neighbours, for the multi-particle tests of the bond styles."""

D = 1e-3          # disk diameter (m)
RHO = 2100.0

# bond types as in the generator: 1 matrix, 2 ITZ (across phases), 3 inside an aggregate
PARALLEL = {1: "18.3e9 1.77 1.0 0.1 8e6 51.3e6 18 1.0 26.6",      # M02 mortar
            2: "14.6e9 1.4 1.0 0.1 6.4e6 41.0e6 18 1.0 26.6",      # C10 ITZ
            3: "30.1e9 1.6 1.0 0.1 45e6 288.6e6 18 1.0 26.6"}      # C10 aggregate
SOFTENING = {1: "stiffness 24.5e9 13.84e9 1800 2000 30e-6 40e-6 0.5",
             2: "stiffness 19.6e9 11.07e9 1440 1600 24e-6 32e-6 0.5",
             3: "stiffness 49.0e9 27.68e9 3600 4000 30e-6 40e-6 0.5"}


def lattice(style, nx=10, ny=10, two_phase=False, coeffs=None, pair=True, newton_bond="off",
            style_extra="", events=1, seed=1, newton_pair="on"):
    """Deck text up to (not including) the loading: atoms, bonds, styles.
    Groups: bottom, top (one row each), inner.  Bond types as in the generator:
    1 in phase 1, 2 across the phases (ITZ), 3 inside phase 2 (x > centre when two_phase)."""
    a = D
    w, h = nx * a, ny * a * 0.8660254037844386
    coeffs = coeffs or (PARALLEL if style == "bpm/parallel" else SOFTENING)
    if style == "bpm/parallel":
        special = "special_bonds lj/coul 1 1 1"
        overlay = "overlay/pair yes"
    else:
        special = "special_bonds lj 0 1 1 coul 1 1 1"
        overlay = "overlay/pair no"
    E = 18.3e9
    pair_cmd = (f"pair_style granular\npair_coeff * * hooke/deform {E} 1.0 0 tangential "
                f"linear_history/ratio 1.77 0.5 damping velocity") if pair else f"pair_style zero {2 * a}\npair_coeff * *"
    phase2 = f"region right block {w / 2} INF INF INF INF INF units box\nset region right type 2" if two_phase else ""
    bonds = "create_bonds many all all 1 {lo} {hi}".format(lo=0.99 * a, hi=1.01 * a)
    if two_phase:
        bonds = "\n".join([
            "group p1 type 1", "group p2 type 2",
            f"create_bonds many p1 p1 1 {0.99 * a} {1.01 * a}",
            f"create_bonds many p2 p2 3 {0.99 * a} {1.01 * a}",
            f"create_bonds many p1 p2 2 {0.99 * a} {1.01 * a}"])
    return f"""
units si
dimension 2
boundary f f p
newton {newton_pair} {newton_bond}
atom_style bpm/sphere
atom_modify map array
comm_modify vel yes
lattice custom {a} a1 1 0 0 a2 0 1.7320508075688772 0 a3 0 0 1 basis 0 0 0 basis 0.5 0.5 0 spacing 1 0.8660254037844386 1 origin 0.25 0.25 0
region spec block 0 {w} 0 {h} -0.5 0.5 units box
region box block {-0.2 * w} {1.2 * w} {-0.5 * h} {1.5 * h} -1e-3 1e-3 units box
create_box 2 box bond/types 3 extra/bond/per/atom 8 extra/special/per/atom 16
create_atoms 1 region spec
reset_atoms id sort yes
set group all diameter {a}
set group all density/disc {RHO}
{phase2}
{pair_cmd}
special_bonds lj/coul 0 1 1
{bonds}
{special}
bond_style {style} thickness 1.0 {overlay} events ev {events} {style_extra}
bond_coeff 1 {coeffs[1]}
bond_coeff 2 {coeffs[2]}
bond_coeff 3 {coeffs[3]}
variable ylo equal bound(all,ymin)+{0.3 * a}
variable yhi equal bound(all,ymax)-{0.3 * a}
region bot block INF INF INF ${{ylo}} INF INF units box
region tp block INF INF ${{yhi}} INF INF INF units box
group bottom region bot
group top region tp
group inner subtract all bottom top
compute nb all nbond/atom
compute sumnb all reduce sum c_nb
variable nbonds equal c_sumnb/2
compute fail all bpm/failures
thermo_style custom step ke c_sumnb c_fail[1] c_fail[2]
"""


def mass():
    import math
    return math.pi * (D / 2) ** 2 * RHO


def pull(style, nx=8, ny=10, v=20.0, damping=False, dt_factor=0.2, Emax=30.1e9, **kw):
    """Tension of a two-phase lattice: bottom row held, top row moved up at v (m/s).
    Returns (head, load) deck parts; dt = dt_factor sqrt(m / (E_max t)) (bond stiffness
    kn A = E t for equal touching disks)."""
    import math
    dt = dt_factor * math.sqrt(mass() / Emax)
    head = lattice(style, nx=nx, ny=ny, two_phase=True, **kw)
    load = f"""
timestep {dt}
velocity all set 0 0 0 units box
velocity top set 0 {v} 0 units box
fix 1 all nve/sphere disc
fix 2 all enforce2d
fix hold1 bottom setforce 0 0 0
fix hold2 top setforce 0 0 0
""" + ("fix damp all damping/cundall 0.7 0.7\n" if damping else "")
    return head, load
