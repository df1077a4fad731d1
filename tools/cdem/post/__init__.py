"""Post-processing of what the decks write into an output folder.

    lammps_io  readers/writers of dumps, column files, logs, name-value files
    analysis   the numerics (peaks, sigma_N, stages, FPZ, stress circles, size laws)
    plots      matplotlib figures                folder  reading one output folder
    bending    curve, events, fpz, all_outputs   laws    sizeeffect, aggsize
    brazilian  brazilian                         modulus modulus
    derive     derived calibration quantities -> results.txt (called by the drivers)
    predictions  one row of validation/predictions.csv per bending run

Each function takes an output folder (or several) and keyword options, writes its files
there and raises cdem.errors.InputError for input it refuses; tools/postprocess is the
command line.  See doc/tools/postprocessing.md.
"""
from .bending import all_outputs, curve, events, fpz
from .brazilian import brazilian
from .laws import aggsize, sizeeffect
from .modulus import modulus
from .predictions import row as prediction_row

__all__ = ["curve", "events", "fpz", "all_outputs", "sizeeffect", "aggsize", "brazilian",
           "modulus", "prediction_row"]
