"""Specimen generation: packing, aggregates, notch, bonds -> OUT.data / .vars / .json.

    config     GeneratorConfig (every option of tools/generate), its checks
    specimen   outlines, notch slot, plates, geometry variables, gradings of the materials
    pack       radii and the stress-free packing        aggregates  grading, placement
    bonds      bonds, types, fabric, statistics         geometry    Box, Ball, Slot
    files      LAMMPS data / .vars / .json writers       plot        pictures of a specimen
    pipeline   generate(cfg) -> arrays + statistics, write_outputs, generate_files

See doc/tools/generator.md.
"""
from .config import KINDS, GeneratorConfig
from .pack import RADIUS_DISTRIBUTIONS
from .pipeline import VERSION, generate, generate_files, write_outputs
from .specimen import BEAMS

__all__ = ["GeneratorConfig", "KINDS", "BEAMS", "RADIUS_DISTRIBUTIONS", "VERSION", "generate",
           "generate_files", "write_outputs"]
