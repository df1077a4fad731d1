"""Inverse calibration of micro-parameters by Levenberg-Marquardt (doc/theory/parameters.md#calibration-method).

The vector of micro-parameters x is adjusted so that simulated macroscopic
quantities (strength, modulus, Poisson's ratio, splitting strength, bending
force, ...) match targets.  Residuals are relative, r_i = w_i (sim_i -
target_i) / target_i, and are minimised with
``scipy.optimize.least_squares(method='lm')`` (MINPACK lmder: damped
Gauss-Newton).  The Jacobian is a forward finite difference in which each
column is one simulation run with one parameter changed by a relative step
(default 5 %), supplied to least_squares as a callable so the step is
controlled here (DEM results are noisy: MINPACK's default step ~1e-8 would
measure noise).

'lm' has no bounds; parameters are optimised in transformed coordinates u:

* ``scale='log'``: u = ln(p / p_start) (positive parameters), or, with
  bounds, ln p = ln lo + (ln hi - ln lo) / (1 + exp(-u)) (logistic);
* ``scale='linear'``: u = (p - p_start) / |p_start|, or, with bounds,
  p = lo + (hi - lo) / (1 + exp(-u)).

A :class:`Simulator` is any callable ``params dict -> dict of quantities``;
:class:`DeckSimulator` runs a LAMMPS deck through ``mpirun -np N <lmp> -in
<deck> -var name value ...`` in a fresh scratch folder and reads the
``results.txt`` (``name value`` lines) the deck writes.

Starting stiffnesses come from the elasticity of a regular 2D hexagonal
lattice (:func:`hexagonal_lattice_stiffness`).  Phases (mortar, aggregate
with ITZ tied to the mortar, ITZ of other concretes) are described in a JSON
driver configuration, see ``doc/tools/calibration.md`` and
``tools/cdem/calibrate/calibration_default.json``.
"""
# modules: lattice (starting stiffnesses), model (parameters, targets, expressions,
# Simulator), simulators (DeckSimulator, MultiSimulator), lm (the LM driver), config
# (driver configurations, run_config)
import os

from .config import declared_results, load_config, material_variables, run_config, validate_config
from .lattice import hexagonal_lattice_stiffness, lattice_elastic_constants
from .lm import calibrate
from .model import (UNIT_FACTORS, FunctionSimulator, Parameter, SimulationError, Simulator, Target,
                    evaluate_expressions, load_targets_csv, read_results)
from .simulators import DeckSimulator, MultiSimulator

#: the default driver configuration (tools/calibrate without a CONFIG)
DEFAULT_CONFIG = os.path.join(os.path.dirname(os.path.abspath(__file__)), "calibration_default.json")

__all__ = ["hexagonal_lattice_stiffness", "lattice_elastic_constants", "Parameter",
           "Target", "Simulator", "FunctionSimulator", "DeckSimulator", "SimulationError",
           "MultiSimulator", "calibrate", "load_targets_csv", "UNIT_FACTORS",
           "read_results", "evaluate_expressions", "load_config", "validate_config",
           "declared_results", "material_variables", "run_config", "DEFAULT_CONFIG"]
