#!/usr/bin/python3
"""Generate, run and post-process one notched three-point-bending beam (examples/beam/in.beam).

    tools/run_beam.py --size D1 --material C10 --rmin 1e-3 --rmax 2e-3 --vplaten 0.01 --out out/beams/D1
    tools/run_beam.py --data out/beams/D1/specimen/D1_C10 --vplaten 0.005 --out out/beams/D1_v0005
    tools/run_beam.py ... --var gravity 1 --var damping 0.7      # any deck variable
    tools/run_beam.py ... --restart-every 20000     # checkpoint every 20000 steps
    tools/run_beam.py ... --restart-every 20000 --resume    # continue after a kill

Writes into OUT: specimen/<size>_<material>.{data,vars,json} (unless --data is given), the
deck's outputs (curve.txt, events.txt, atoms/bonds.<step>.txt, meta.txt, results.txt,
log.lammps), tools/postprocess curve (+ events) outputs, and run.json: particle and bond
counts, steps, time step, LAMMPS wall time, peak load, sigma_N, CMOD at peak and the
number of quasi-static warnings.  Progress lines of the deck are echoed while it runs.
Used by tools/run-main.sh's documentation, bench/quasistatic/*.py and by hand.
The library behind it: tools/cdem/beam.py.

Resumable runs (doc/examples.md, "Resumable runs"): --restart-every K makes the deck write a
checkpoint every K steps (-var restart_every K: OUT/checkpoint.{1,2}.restart, alternating,
and OUT/checkpoint.state); --resume continues from the last one (-var resume 1): give the
same command again plus --resume.  The logs of the earlier process are kept as
log.lammps.1, stdout.txt.1, command.txt.1 (then .2, ...).  The deck calls
``run_beam.py --out OUT --trim-to-checkpoint`` itself to cut curve.txt, events.txt,
dumps.txt and the snapshots back to the checkpoint's step before it appends to them.
"""
import argparse
import json
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

from cdem import beam  # noqa: E402
from cdem.errors import InputError, RunError, cli_error  # noqa: E402


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--out", required=True, help="output folder")
    p.add_argument("--data", help="existing generator prefix (skip generation)")
    p.add_argument("--size", default="D1", help="D1 | D2 | D3 or a depth in m (default D1)")
    p.add_argument("--material", default="C10")
    p.add_argument("--bond", default="parallel", choices=("parallel", "softening"))
    p.add_argument("--rmin", type=float, default=0.75e-3)
    p.add_argument("--rmax", type=float, default=1.5e-3)
    p.add_argument("--seed", type=int, default=1)
    p.add_argument("--vplaten", type=float, default=0.005)
    p.add_argument("--np", type=int, default=2)
    p.add_argument("--var", nargs=2, action="append", default=[], metavar=("NAME", "VALUE"),
                   help="extra deck variable (repeatable)")
    p.add_argument("--restart-every", type=int, default=0, metavar="K",
                   help="write a checkpoint every K steps (a multiple of the deck's ncheck, "
                        "500 by default; 0 = none)")
    p.add_argument("--resume", action="store_true",
                   help="continue from the last checkpoint in OUT (same options otherwise)")
    p.add_argument("--trim-to-checkpoint", action="store_true",
                   help="(called by the deck on resume) cut the outputs in OUT back to "
                        "OUT/checkpoint.state's step and exit")
    p.add_argument("--no-post", action="store_true", help="skip tools/postprocess")
    p.add_argument("--quiet", action="store_true")
    a = p.parse_args(argv)
    try:
        if a.trim_to_checkpoint:
            step = beam.trim_to_checkpoint(a.out)
            print("run_beam: outputs in %s cut back to step %d" % (a.out, step))
            return 0
        gen_wall = None
        data = a.data
        if not data:
            data = os.path.join(a.out, "specimen", "%s_%s" % (a.size, a.material))
            if not (a.resume and os.path.exists(data + ".data")):
                gen_wall = beam.generate(data, a.size, a.material, a.rmin, a.rmax, a.seed)
        res = beam.run(data, a.out, a.material, a.bond, a.vplaten, a.np, dict(a.var),
                       echo=not a.quiet, restart_every=a.restart_every, resume=a.resume)
        if not a.no_post:
            beam.postprocess(a.out)
        row = beam.summarise(a.out, res.wall_s, gen_wall)
    except (InputError, RunError, OSError) as e:     # exit code 1, as for any failed run
        cli_error("run_beam", e)
        return 1
    print(json.dumps(row, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
