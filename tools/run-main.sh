#!/usr/bin/env bash
# concrete-dem main job: three-point bending of the notched C10 beam D1 (2D, mpirun -np 2).
#
#   bash tools/run-main.sh                 # default: the study's procedure at a coarse resolution
#   bash tools/run-main.sh --full          # the study's radii 0.25-0.5 mm everywhere (83 488 disks for D1, hours)
#   bash tools/run-main.sh --study         # the study's procedure: its radii in a band, walls (30-45 min)
#   bash tools/run-main.sh --rmin 0.5e-3 --rmax 1e-3 --vplaten 0.01 --out out/main_r05
#   bash tools/run-main.sh --bond softening --material C10   # exponential-softening bond
#   bash tools/run-main.sh -- -var gravity 1 -var damping 0.7  # extra deck variables
#
# Steps: tools/build.sh (cached), tools/generate beam (D1, C10), examples/beam/in.beam under
# mpirun with progress lines (step, CMOD, force, ETA; python3 -m cdem.run), results.txt's
# derived peak_force (examples/calibration/derive.py bending), then tools/postprocess curve
# and events on the output folder.  Prints where the results are.
# Options:
#   --out DIR        output folder (default out/main; out/main_full with --full,
#                    out/main_study with --study)
#   --full           radii 0.25-0.5 mm everywhere (the study's size-effect resolution; with
#                    volume-uniform radii 83 488 disks for D1, ~2 h estimated, not run)
#   The procedure (every run, validation/reproduction.md): volume-uniform radii (the
#   study's particle counts), bonds within 0.2 rmin, the notch cut after the aggregates,
#   -var protocol study (flat rigid-wall supports and platen, 0.002 m/s), adaptive rate.
#   --study          the study's resolution: radii 0.25-0.5 mm only in the band on the
#                    ligament (--band auto; 0.5-1 mm outside), checkpoints every 50 000
#                    steps; D1 seeds 1-3: 42 036-42 132 disks, P_max 4.68 +- 0.66 kN,
#                    1854-2630 s on 2 ranks to 0.7 x the peak (measured)
#   --rmin R --rmax R particle radii (m; default 0.75e-3 and 1.5e-3)
#   --radius-dist volume|number   the generator's radius law (default volume; number:
#                    uniform in number, the generator's default)
#   --supports wall|roller        bending supports (default wall, the study's)
#   --vplaten V      platen velocity (m/s; default 0.002, the study's)
#   --rate adaptive|servo|constant  loading rate (default adaptive: 5 x vplaten while the
#                    beam is elastic, then vplaten; servo: 5 x vplaten whenever every bond is
#                    far from its strength; doc/examples.md "Adaptive loading rate", "Servo
#                    loading rate")
#   --mfloor R       mass floor (m; default 0 = off): the particles lighter than one of radius
#                    R get its mass, dt grows by R / rmin (doc/examples.md, "Quasi-static
#                    loading"; its accuracy in bench/accuracy, knob mfloor)
#   --gap-tol T      bond gap tolerance, fraction of rmin (default 0.2: the procedure's bonds
#                    within 50 um at the C10/M02 sets' radii 0.25-0.5 mm, the same fraction
#                    of rmin at any other radii, so the bonds per particle stay the set's)
#   --gap G          bond gap as a length instead (m; the generator's --gap)
#   --size D1|D2|D3  beam (default D1)     --material M02|C05|C10|C20 (default C10)
#   --bond parallel|softening (default parallel)   --seed N (default 1)   --np N (default 2)
#   --skip-build     do not run tools/build.sh (use the lmp already built)
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
cd "$root"

out=""; full=0; rmin=0.75e-3; rmax=1.5e-3; vplaten=0.002; rate=adaptive; size=D1; material=C10; bond=parallel
seed=1; np=2; build=1; extra=(); band=(); ckpt=(); rdist=volume; supports=wall; mfloor=0; gap=(--gap-tol 0.2)
while [ $# -gt 0 ]; do
  case "$1" in
    --out) out=$2; shift 2 ;;
    --full) full=1; rmin=0.25e-3; rmax=0.5e-3; shift ;;
    --study) full=2; rmin=0.25e-3; rmax=0.5e-3
             band=(--band auto --coarse-rmin 0.5e-3 --coarse-rmax 1e-3)
             ckpt=(-var restart_every 50000); shift ;;
    --radius-dist) rdist=$2; shift 2 ;;
    --supports) supports=$2; shift 2 ;;
    --rmin) rmin=$2; shift 2 ;;
    --rmax) rmax=$2; shift 2 ;;
    --vplaten) vplaten=$2; shift 2 ;;
    --rate) rate=$2; shift 2 ;;
    --mfloor) mfloor=$2; shift 2 ;;
    --gap-tol) gap=(--gap-tol "$2"); shift 2 ;;
    --gap) gap=(--gap "$2"); shift 2 ;;
    --size) size=$2; shift 2 ;;
    --material) material=$2; shift 2 ;;
    --bond) bond=$2; shift 2 ;;
    --seed) seed=$2; shift 2 ;;
    --np) np=$2; shift 2 ;;
    --skip-build) build=0; shift ;;
    --) shift; extra=("$@"); break ;;
    -h|--help) sed -n '2,45p' "$0"; exit 0 ;;
    *) echo "run-main: unknown option $1 (see --help)" >&2; exit 2 ;;
  esac
done
if [ -z "$out" ]; then
  case $full in 1) out=out/main_full ;; 2) out=out/main_study ;; *) out=out/main ;; esac
fi
mkdir -p "$out"
out=$(cd "$out" && pwd)
PY=/usr/bin/python3
export PYTHONPATH="$root/tools${PYTHONPATH:+:$PYTHONPATH}"
t_start=$(date +%s)

# ---- 1. build (cached: only relinks when sources changed)
if [ $build = 1 ]; then
  echo "[main] building (tools/build.sh) ..."
  bash tools/build.sh | tail -1
fi
LMP=$($PY -m cdem.run --find-lmp) || exit 1
[ -x "$LMP" ] || { echo "[main] no lmp at $LMP: run bash tools/build.sh" >&2; exit 1; }

# ---- 2. specimen
spec="$out/specimen/${size}_${material}"
echo "[main] generating the $size $material beam, radii $rmin-$rmax m, seed $seed -> $spec.data"
$PY tools/generate beam --size "$size" --material "$material" --rmin "$rmin" --rmax "$rmax" \
    --seed "$seed" --radius-dist "$rdist" "${band[@]}" "${gap[@]}" -q -o "$spec"
natoms=$(sed -n 's/^variable natoms equal //p' "$spec.vars")
echo "[main] $natoms particles, $(sed -n 's/^variable nbonds equal //p' "$spec.vars") bonds"

# ---- 3. run, with progress (cdem.run: mpirun -np N lmp ..., the log's progress lines echoed)
t_run=$(date +%s)
rc=0
$PY -m cdem.run --np "$np" --log "$out/log.lammps" --stdout "$out/stdout.txt" \
    --command-file "$out/command.txt" --progress "[main] " examples/beam/in.beam -- \
    -var root "$root" -var data "$spec" -var material "$material" -var bond "$bond" \
    -var vplaten "$vplaten" -var rate "$rate" -var outdir "$out" -var protocol study \
    -var supports "$supports" -var mfloor "$mfloor" "${ckpt[@]}" "${extra[@]}" || rc=$?
grep -h '^WARNING: quasi-static' "$out/log.lammps" 2>/dev/null > "$out/qs_warnings.txt" || true
if [ $rc != 0 ]; then
  echo "[main] LAMMPS failed: see $out/log.lammps and $out/stdout.txt" >&2
  tail -20 "$out/stdout.txt" >&2
  exit 1
fi
$PY examples/calibration/derive.py --deck examples/beam/in.beam "$out" > /dev/null
t_end_run=$(date +%s)
grep -h 'stopped' "$out/log.lammps" | grep -v '^print' | tail -1 | sed 's/^/[main] /'

# ---- 4. post-processing
echo "[main] post-processing ..."
$PY tools/postprocess curve "$out" | sed 's/^/  /'
$PY tools/postprocess events "$out" --zoom 0.6 | sed 's/^/  /'
t_end=$(date +%s)

# ---- 5. where the results are
val() { sed -n "s/^$1 //p" "$out/summary.txt" | head -1; }
fmt() { awk -v x="$1" -v s="$2" -v f="$3" 'BEGIN { printf f, x * s }'; }
nwarn=$(wc -l < "$out/qs_warnings.txt" 2>/dev/null || echo 0)
cat <<EOF

[main] done: $size $material ($bond), $natoms particles, radii $rmin-$rmax m ($rdist-uniform), $supports supports, platen $vplaten m/s ($rate rate)
       LAMMPS wall time $((t_end_run - t_run)) s, total $((t_end - t_start)) s
       peak load P_max        = $(fmt "$(val P_max)" 1e-3 %.3f) kN  (platen peak $(fmt "$(val P0_max)" 1e-3 %.3f) kN + RILEM self-weight term $(fmt "$(val selfweight_correction)" 1 %.1f) N; b = 0.1 m)
       nominal strength       = $(fmt "$(val sigma_N_MPa)" 1 %.3f) MPa  (sigma_N = 3 P_max S / (2 b (D - a0)^2))
       CMOD at peak           = $(fmt "$(val CMOD_peak)" 1e3 %.4f) mm
       quasi-static warnings  = $nwarn (see $out/qs_warnings.txt; after the peak they are expected)
   force-CMOD CSV   $out/force_cmod.csv
   force-CMOD PNG   $out/force_cmod.png
   summary          $out/summary.txt
   crack maps       $out/events_map_mode.png, $out/events_map_energy.png
   events, dumps    $out/events.txt, $out/atoms.<step>.txt, $out/bonds.<step>.txt (OVITO)
   more             tools/postprocess fpz $out   (FPZ, crack path, bonds in tension, stress profile)
EOF
