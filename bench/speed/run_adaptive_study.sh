#!/usr/bin/env bash
# The adaptive-rate accuracy study of bench/speed/README.md: C10 D1 beams at radii
# 0.75-1.5 mm (the main job's), seeds 1-3, constant 0.002 m/s (the study's rate, the
# reference) against -var rate adaptive (defaults, and kfrac 0.8), 1 rank each, two runs at
# a time on the 2 cores.  About 25 min per reference run and 5-15 min per adaptive run
# on this machine.  Then the table and the plot:
#   /usr/bin/python3 bench/speed/adaptive_accuracy.py --pair s1 out/speed/const_s1 out/speed/adapt_s1 ...
set -euo pipefail
cd "$(dirname "$0")/../.."
export PYTHONPATH=tools
LMP=$(/usr/bin/python3 -m cdem.run --find-lmp)
out=${OUT:-out/speed}
mkdir -p "$out"
run() {    # name seed extra-vars...
  local name=$1 s=$2; shift 2
  mkdir -p "$out/$name"
  "$LMP" -nocite -log "$out/$name/log.lammps" -screen none -in examples/beam/in.beam -var root . \
      -var data "$out/D1c_s$s" -var outdir "$out/$name" -var vplaten 0.002 -var dumps 0 "$@" \
      > "$out/$name/stdout" 2>&1
  /usr/bin/python3 examples/calibration/derive.py --deck examples/beam/in.beam "$out/$name" > /dev/null
}
for s in 1 2 3; do
  /usr/bin/python3 tools/generate beam --size D1 --material C10 --rmin 0.75e-3 --rmax 1.5e-3 \
      --seed $s -q -o "$out/D1c_s$s"
done
for s in 1 2 3; do
  run const_s$s $s &
  run adapt_s$s $s -var rate adaptive
  run adapt_k08_s$s $s -var rate adaptive -var kfrac 0.8
  wait
done
