#!/usr/bin/env bash
# Generate the calibration specimens into out/calibration/specimens/ (the paths the
# calibration decks and tools/cdem/calibrate/calibration_default.json expect).
#
#   bash examples/calibration/make_specimens.sh            # each set at its calibration resolution
#   bash examples/calibration/make_specimens.sh --radius-factor 2 --out out/calibration/specimens_x2
#   bash examples/calibration/make_specimens.sh --only cube40_M02,prism_M02
#
# Resolutions (mat_rmin/mat_rmax of potentials/*.params): M02, C05, C10, C20 radii
# 0.25-0.5 mm; modified_mortar (direct tension) 0.5-0.75 mm; parametric_mortar (notched
# 40 mm beam) 0.25-0.375 mm.  --radius-factor F multiplies them (coarser, cheaper, and
# off the calibrated resolution: per-contact quantities depend on it).
# Procedure (validation/reproduction.md, "The procedure chosen"): radii uniform in solid area
# at phi 0.83, bonds within 50 um at each set's radii (0.2 rmin at 0.25-0.375/0.5 mm, 0.1
# rmin at 0.5-0.75 mm; with --radius-factor the same fractions of the scaled rmin).
set -euo pipefail
root=$(cd "$(dirname "$0")/../.." && pwd)
cd "$root"
out=out/calibration/specimens; f=1; only=""; seed=1
while [ $# -gt 0 ]; do
  case "$1" in
    --out) out=$2; shift 2 ;;
    --radius-factor) f=$2; shift 2 ;;
    --only) only=",$2,"; shift 2 ;;
    --seed) seed=$2; shift 2 ;;
    -h|--help) sed -n '2,17p' "$0"; exit 0 ;;
    *) echo "unknown option $1" >&2; exit 2 ;;
  esac
done
mkdir -p "$out"
r() { /usr/bin/python3 -c "print('%g' % ($1 * $f))"; }
gen() {   # name kind rmin rmax args...
  local name=$1 kind=$2 lo=$3 hi=$4; shift 4
  if [ -n "$only" ] && [[ "$only" != *",$name,"* ]]; then return; fi
  echo "[specimens] $name: tools/generate $kind $* --rmin $(r $lo) --rmax $(r $hi) (volume, phi 0.83)"
  local gt=0.2; [ "$lo" = 0.5e-3 ] && gt=0.1
  /usr/bin/python3 tools/generate "$kind" "$@" --rmin "$(r $lo)" --rmax "$(r $hi)" --seed "$seed" \
      --radius-dist volume --phi 0.83 --gap-tol "$gt" -q -o "$out/$name"
  echo "            $(sed -n 's/^variable natoms equal //p' "$out/$name.vars") particles"
}
gen cube40_M02             rect      0.25e-3 0.5e-3  --width 0.04 --height 0.04 --material M02
gen cylinder110x220_M02    cylinder  0.25e-3 0.5e-3  --material M02
gen prism_M02              prism     0.25e-3 0.5e-3  --material M02
gen cylinder110x220_C10    cylinder  0.25e-3 0.5e-3  --material C10
gen brazilian_C05          disc      0.25e-3 0.5e-3  --material C05
gen brazilian_C10          disc      0.25e-3 0.5e-3  --material C10
gen brazilian_C20          disc      0.25e-3 0.5e-3  --material C20
gen tension_modified_mortar tension  0.5e-3  0.75e-3 --material modified_mortar
gen cube40_modified_mortar rect      0.5e-3  0.75e-3 --width 0.04 --height 0.04 --material modified_mortar
gen notched40_parametric_mortar notched40 0.25e-3 0.375e-3 --material parametric_mortar
