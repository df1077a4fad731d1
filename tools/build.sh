#!/usr/bin/env bash
# Build everything: install missing Debian packages, fetch the pinned LAMMPS
# source (cached), build LAMMPS with our styles (cached, keyed by version and
# options) and the unit tests.  Prints the path of the project's lmp.
#   BUILD_DIR (default build/), CDEM_CACHE (default ~/.cache/concrete-dem),
#   LAMMPS_TARBALL or LAMMPS_SOURCE_DIR to use another LAMMPS source.
set -euo pipefail
cd "$(dirname "$0")/.."
bash tools/bootstrap.sh
BUILD_DIR=${BUILD_DIR:-build}
extra=()
[ -n "${LAMMPS_TARBALL:-}" ] && extra+=("-DLAMMPS_TARBALL=$LAMMPS_TARBALL")
[ -n "${LAMMPS_SOURCE_DIR:-}" ] && extra+=("-DLAMMPS_SOURCE_DIR=$LAMMPS_SOURCE_DIR")
[ -n "${CDEM_CACHE:-}" ] && extra+=("-DCDEM_CACHE=$CDEM_CACHE")
cmake -S . -B "$BUILD_DIR" -DCMAKE_BUILD_TYPE=Release "${extra[@]}" >/dev/null
cmake --build "$BUILD_DIR" --parallel "$(nproc)"
lmp=$(PYTHONPATH=tools /usr/bin/python3 -m cdem.run --find-lmp --build-dir "$BUILD_DIR")
echo "[build] lmp: $lmp"
