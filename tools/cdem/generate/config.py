"""The generator's configuration: one :class:`GeneratorConfig` per specimen.

Built once (by tools/generate from its options, or directly in Python) and passed to
:func:`cdem.generate.generate`; every field is the option of the same name
(``--gap-tol`` -> ``gap_tol``).  ``b`` is the specimen thickness (the word "thickness"
alone is the model out-of-plane thickness t of the bond styles).

    from cdem.generate import GeneratorConfig, generate_files
    generate_files(GeneratorConfig(kind="beam", size="D1", material="C10", rmin=1e-3,
                                   rmax=2e-3, out="out/D1_C10"))
"""
import math
import os
from dataclasses import dataclass, fields
from typing import Optional, Union

from ..errors import InputError

#: specimen kinds and their own options with defaults (None: not an option of the kind)
KINDS = {
    "beam": dict(size="D1", depth=None, notch_width=None, notch_depth_ratio=None),
    "notched40": dict(notch_width=None, notch_depth_ratio=None),
    "prism": {},
    "rect": dict(width=0.04, height=0.04),
    "cylinder": dict(width=0.11, height=0.22),
    "disc": dict(diameter=0.11),
    "tension": dict(width=0.11, height=0.45, plate_thickness=None),
}
PHI_MAX = {2: 0.90, 3: 0.74}     # densest random stress-free packings are below these


@dataclass
class GeneratorConfig:
    kind: str = "rect"
    out: Optional[str] = None            # output prefix (OUT.data, OUT.vars, OUT.json)
    # particles and packing
    seed: int = 1
    rmin: float = 0.25e-3
    rmax: float = 0.5e-3
    radius_dist: str = "number"
    count: Optional[int] = None
    phi: float = 0.83
    gap_tol: float = 0.1
    gap: Optional[float] = None          # bond gap as a length (m); overrides gap_tol
    ovl_tol: float = 1e-2
    max_iter: int = 20000
    density: float = 2100.0
    scale: float = 1.0
    dim: int = 2
    b: Optional[float] = None            # specimen thickness (m); None: the kind's default
    keep_floaters: bool = False
    # material and aggregates
    material: str = "mortar"
    aggregates: str = "auto"
    grading: Optional[str] = None
    grading_set: Optional[str] = None
    dmax: Optional[float] = None
    agg_fraction: Optional[float] = None
    layout: Optional[str] = None
    aggregates_avoid_notch: bool = False
    agg_clearance: Optional[float] = None
    # multi-resolution beams (multires.py): fine radii rmin-rmax in an x-band of width `band`
    # around the notch ("auto": multires.default_band_width), coarse_rmin-coarse_rmax outside
    # (default 4x the fine radii), radii graded linearly over band_transition (default
    # 10 (coarse_rmax - rmax))
    band: Optional[Union[str, float]] = None
    band_transition: Optional[float] = None
    # "nested": the fine strip is cut from the uniform fine packing of the same seed (and the
    # aggregates are the same), the rest packed around it; "independent": one packing of the
    # graded radii (the first version: its band holds another layout than the uniform one)
    band_fill: str = "nested"
    coarse_rmin: Optional[float] = None
    coarse_rmax: Optional[float] = None
    # specimen kind options (KINDS; None where the kind has no such option)
    size: Optional[str] = None
    depth: Optional[float] = None
    notch_width: Optional[float] = None
    notch_depth_ratio: Optional[float] = None
    width: Optional[float] = None
    height: Optional[float] = None
    diameter: Optional[float] = None
    plate_thickness: Optional[float] = None
    #: the command line that made it (tools/generate), for the .vars/.json headers
    command: Optional[str] = None

    def __post_init__(self):
        if self.kind not in KINDS:
            raise InputError(f"unknown specimen kind {self.kind!r}: use one of "
                             f"{', '.join(KINDS)}")
        for k, v in KINDS[self.kind].items():
            if getattr(self, k) is None:
                setattr(self, k, v)

    @classmethod
    def from_options(cls, options):
        """A configuration from the "options" of an OUT.json (older files: "thickness" for
        b; keys that are no configuration field, e.g. argv, quiet, are left out)."""
        opts = dict(options)
        if "thickness" in opts:
            opts.setdefault("b", opts.pop("thickness"))
        if isinstance(opts.get("argv"), list):
            opts.setdefault("command", " ".join(opts["argv"]))
        names = {f.name for f in fields(cls)}
        return cls(**{k: v for k, v in opts.items() if k in names})

    def command_line(self):
        """The command that made this configuration, or an equivalent tools/generate line."""
        if self.command:
            return self.command
        words = ["generate", self.kind]
        for f in fields(self):
            v = getattr(self, f.name)
            if f.name in ("kind", "command") or v == f.default or \
                    v == KINDS[self.kind].get(f.name, f.default):
                continue
            opt = "-o" if f.name == "out" else "--" + f.name.replace("_", "-")
            words += [opt] if v is True else [opt, str(v)]
        return " ".join(words)

    def bond_gap(self, rmin):
        """The bond gap (m) at local radius scale rmin: --gap if set, else gap_tol x rmin."""
        return self.gap if self.gap is not None else self.gap_tol * rmin

    def check(self):
        """Refuse inconsistent options before any work (InputError naming the value)."""
        for k in ("rmin", "rmax", "density", "scale", "ovl_tol"):
            v = getattr(self, k)
            if not (math.isfinite(v) and v > 0):
                raise InputError(f"--{k.replace('_', '-')} {v:g}: must be a finite number > 0")
        if not self.rmin <= self.rmax:
            raise InputError(f"--rmin {self.rmin:g} > --rmax {self.rmax:g}")
        if not (math.isfinite(self.gap_tol) and self.gap_tol >= 0):
            raise InputError(f"--gap-tol {self.gap_tol:g}: must be >= 0")
        if self.gap is not None and not (math.isfinite(self.gap) and 0 <= self.gap < self.rmax):
            raise InputError(f"--gap {self.gap:g}: must be a length (m) >= 0 and below --rmax "
                             f"{self.rmax:g}")
        if self.b is not None and not self.b > 0:
            raise InputError(f"--b {self.b:g}: must be > 0")
        if self.dim not in PHI_MAX:
            raise InputError(f"--dim {self.dim}: must be 2 or 3")
        if self.count is None and not (0 < self.phi <= PHI_MAX[self.dim]):
            raise InputError(f"--phi {self.phi:g}: a stress-free packing of "
                             f"{'disks' if self.dim == 2 else 'spheres'} needs 0 < phi <= "
                             f"{PHI_MAX[self.dim]} (jamming is near 0.84 in 2D, 0.64 in 3D)")
        if self.count is not None and self.count < 1:
            raise InputError(f"--count {self.count}: need a positive number of particles")
        if self.max_iter < 1:
            raise InputError(f"--max-iter {self.max_iter}: must be >= 1")
        for k in ("width", "height", "diameter", "depth", "notch_width", "plate_thickness"):
            v = getattr(self, k)
            if v is not None and not v > 0:
                raise InputError(f"--{k.replace('_', '-')} {v:g}: must be > 0")
        if self.layout and not os.path.isfile(self.layout):
            raise InputError(f"--layout {self.layout}: no such file")
        if isinstance(self.band, str) and self.band not in ("auto", "off"):
            try:
                self.band = float(self.band)
            except ValueError:
                raise InputError(f"--band {self.band}: a width in m, 'auto' or 'off'") from None
        if self.band == "off":
            self.band = None
        if self.band is not None:
            if self.band != "auto" and not (math.isfinite(self.band) and self.band > 0):
                raise InputError(f"--band {self.band:g}: must be > 0 (m), 'auto' or 'off'")
            if self.count is not None:
                raise InputError("--band and --count: a multi-resolution specimen fills --phi")
            if self.band_fill not in ("nested", "independent"):
                raise InputError(f"--band-fill {self.band_fill}: nested or independent")
        elif any(v is not None for v in (self.band_transition, self.coarse_rmin, self.coarse_rmax)):
            raise InputError("--band-transition/--coarse-rmin/--coarse-rmax need --band")
        for k in ("coarse_rmin", "coarse_rmax"):
            v = getattr(self, k)
            if v is not None and not (math.isfinite(v) and v > 0):
                raise InputError(f"--{k.replace('_', '-')} {v:g}: must be a finite number > 0")
        r = self.notch_depth_ratio
        if r is not None and not 0 <= r < 1:
            raise InputError(f"--notch-depth-ratio {r:g}: must be in [0, 1)")
