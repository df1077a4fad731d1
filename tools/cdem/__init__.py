"""concrete-dem Python tools: specimen generation, running LAMMPS, post-processing, calibration.

    cdem.generate   GeneratorConfig -> packing, aggregates, notch, bonds -> OUT.data/.vars/.json
    cdem.run        find the project's lmp, run a deck under mpirun, follow its progress
    cdem.post       read a run's output folder: curves, events, FPZ, size laws, derived results
    cdem.calibrate  Levenberg-Marquardt calibration of micro-parameters over deck runs
    cdem.beam       the notched-beam driver (generate, run in.beam, post-process, resume)
    cdem.errors     InputError / RunError; only the command-line shims in tools/ exit

The command lines (tools/generate, tools/postprocess, tools/calibrate, tools/run_beam.py)
are thin shims over these.
"""
