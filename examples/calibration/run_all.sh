#!/usr/bin/env bash
# Run every calibration deck once with the study's parameter sets (potentials/*.params, no
# calibration) and tabulate the values next to the targets of doc/theory/parameters.md:
#
#   bash examples/calibration/run_all.sh [--radius-factor F] [--out DIR] [--only a,b] [--np N]
#
# Specimens: examples/calibration/make_specimens.sh (at F x the calibrated radii) into
# DIR/specimens; runs into DIR/<test> (python3 -m cdem.run, then derive.py adds the derived
# quantities to results.txt); table: DIR/table.md (examples/calibration/summarise.py).
# Loading: compression and Brazilian platens 0.05 m/s each, prism and notched beam 0.01 m/s,
# direct tension 0.01 m/s (the study's value); see doc/examples.md for the rate checks.
set -euo pipefail
root=$(cd "$(dirname "$0")/../.." && pwd)
cd "$root"
f=1; out=out/calibration/study_sets; only=""; np=2
while [ $# -gt 0 ]; do
  case "$1" in
    --radius-factor) f=$2; shift 2 ;;
    --out) out=$2; shift 2 ;;
    --only) only=",$2,"; shift 2 ;;
    --np) np=$2; shift 2 ;;
    -h|--help) sed -n '2,11p' "$0"; exit 0 ;;
    *) echo "unknown option $1" >&2; exit 2 ;;
  esac
done
mkdir -p "$out"
out=$(cd "$out" && pwd)
spec=$out/specimens
PY=/usr/bin/python3
export PYTHONPATH="$root/tools${PYTHONPATH:+:$PYTHONPATH}"
$PY -m cdem.run --find-lmp > /dev/null || exit 1
run() {   # name deck specimen vars...
  local name=$1 deck=$2 sp=$3; shift 3
  if [ -n "$only" ] && [[ "$only" != *",$name,"* ]]; then return; fi
  [ -e "$spec/$sp.data" ] || bash examples/calibration/make_specimens.sh --radius-factor "$f" \
      --out "$spec" --only "$sp"
  mkdir -p "$out/$name"
  echo "[calibration] $name: $deck on $sp $*"
  local t0=$(date +%s)
  $PY -m cdem.run --np "$np" --log "$out/$name/log.lammps" --stdout "$out/$name/stdout.txt" \
      "examples/calibration/$deck" -- -var root "$root" -var data "$spec/$sp" \
      -var outdir "$out/$name" "$@" \
      || { echo "[calibration] $name FAILED (see $out/$name/log.lammps)"; return; }
  $PY examples/calibration/derive.py --deck "examples/calibration/$deck" "$out/$name" > /dev/null \
      || echo "[calibration] $name: no derived quantities (see above)"
  echo "[calibration]   $(( $(date +%s) - t0 )) s: $(grep -E '^(strength|peak_force|E|disp_at_peak) ' "$out/$name/results.txt" | tr '\n' ' ')"
}
run cube40_M02       in.compression  cube40_M02              -var specimen cube40 -var material M02 -var vplaten 0.05
run cylinder_M02     in.compression  cylinder110x220_M02     -var specimen cylinder110x220 -var material M02 -var vplaten 0.05
run cylinder_C10     in.compression  cylinder110x220_C10     -var specimen cylinder110x220 -var material C10 -var vplaten 0.05
run prism_M02        in.prism_bending prism_M02              -var material M02 -var vplaten 0.01
run brazilian_C05    in.brazilian    brazilian_C05           -var material C05 -var vplaten 0.05
run brazilian_C10    in.brazilian    brazilian_C10           -var material C10 -var vplaten 0.05
run brazilian_C20    in.brazilian    brazilian_C20           -var material C20 -var vplaten 0.05
run tension_modified in.tension      tension_modified_mortar -var material modified_mortar -var vplaten 0.01
run cube40_modified  in.compression  cube40_modified_mortar  -var specimen cube40 -var material modified_mortar -var vplaten 0.05
run notched40_param  in.notched40    notched40_parametric_mortar -var vplaten 0.01
$PY examples/calibration/summarise.py "$out" --radius-factor "$f" | tee "$out/table.md"
