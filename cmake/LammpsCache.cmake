# Locate or create the private LAMMPS source tree and the cached build directory.
#
# Inputs (cache variables / environment):
#   CDEM_CACHE           cache root (env CDEM_CACHE, default ~/.cache/concrete-dem)
#   LAMMPS_TARBALL       LAMMPS source tarball (default: the Debian orig tarball
#                        fetched by tools/bootstrap.sh)
#   LAMMPS_SOURCE_DIR    an existing LAMMPS source tree (clusters); copied once
#                        into the cache so that ours is never edited in place
# Outputs: LAMMPS_TREE, LAMMPS_BINARY_DIR, LMP_EXECUTABLE, LAMMPS_OPTIONS, CDEM_JOBS
if(DEFINED ENV{CDEM_CACHE})
  set(_cache_default $ENV{CDEM_CACHE})
else()
  set(_cache_default $ENV{HOME}/.cache/concrete-dem)
endif()
set(CDEM_CACHE ${_cache_default} CACHE PATH "Cache root for the LAMMPS source and build")
set(LAMMPS_TARBALL ${CDEM_CACHE}/lammps_20250204+dfsg.1.orig.tar.xz CACHE FILEPATH
    "LAMMPS source tarball")
set(LAMMPS_SOURCE_DIR "" CACHE PATH "Existing LAMMPS source tree (overrides LAMMPS_TARBALL)")
set(CDEM_JOBS 2 CACHE STRING "Parallel jobs for the LAMMPS build")

if(LAMMPS_SOURCE_DIR)
  get_filename_component(_origin ${LAMMPS_SOURCE_DIR} ABSOLUTE)
else()
  get_filename_component(_origin ${LAMMPS_TARBALL} ABSOLUTE)
endif()
string(MD5 _origin_key "${_origin}")
string(SUBSTRING ${_origin_key} 0 8 _origin_key)

# LAMMPS build options; the build directory is keyed by these and the source
set(LAMMPS_OPTIONS
  -DCMAKE_BUILD_TYPE=Release
  -DBUILD_MPI=ON
  -DBUILD_OMP=OFF
  -DFFT=FFTW3
  -DPKG_GRANULAR=ON
  -DPKG_BPM=ON
  -DPKG_MOLECULE=ON
  -DPKG_KSPACE=ON
  -DLAMMPS_EXCEPTIONS=ON
  -DCMAKE_CXX_COMPILER_LAUNCHER=ccache)

set(LAMMPS_TREE ${CDEM_CACHE}/lammps-src-${_origin_key})
if(NOT EXISTS ${LAMMPS_TREE}/.cdem-extracted)
  message(STATUS "concrete-dem: preparing private LAMMPS tree ${LAMMPS_TREE}")
  file(REMOVE_RECURSE ${LAMMPS_TREE} ${LAMMPS_TREE}.tmp)
  if(LAMMPS_SOURCE_DIR)
    if(NOT EXISTS ${LAMMPS_SOURCE_DIR}/cmake/CMakeLists.txt)
      message(FATAL_ERROR "LAMMPS_SOURCE_DIR=${LAMMPS_SOURCE_DIR} has no cmake/CMakeLists.txt")
    endif()
    file(MAKE_DIRECTORY ${LAMMPS_TREE}.tmp)
    foreach(_d cmake src lib potentials LICENSE README)
      if(EXISTS ${LAMMPS_SOURCE_DIR}/${_d})
        file(COPY ${LAMMPS_SOURCE_DIR}/${_d} DESTINATION ${LAMMPS_TREE}.tmp)
      endif()
    endforeach()
  else()
    if(NOT EXISTS ${LAMMPS_TARBALL})
      message(FATAL_ERROR "LAMMPS tarball ${LAMMPS_TARBALL} not found: run tools/bootstrap.sh "
                          "or set -DLAMMPS_TARBALL=... / -DLAMMPS_SOURCE_DIR=...")
    endif()
    file(ARCHIVE_EXTRACT INPUT ${LAMMPS_TARBALL} DESTINATION ${LAMMPS_TREE}.x
         PATTERNS "*/cmake/*" "*/src/*" "*/lib/*" "*/potentials/*" "*/LICENSE")
    file(GLOB _top LIST_DIRECTORIES true ${LAMMPS_TREE}.x/*)
    list(LENGTH _top _n)
    if(NOT _n EQUAL 1)
      message(FATAL_ERROR "unexpected layout of ${LAMMPS_TARBALL}")
    endif()
    file(RENAME ${_top} ${LAMMPS_TREE}.tmp)
    file(REMOVE_RECURSE ${LAMMPS_TREE}.x)
  endif()
  file(RENAME ${LAMMPS_TREE}.tmp ${LAMMPS_TREE})
  file(WRITE ${LAMMPS_TREE}/.cdem-extracted "${_origin}\n")
endif()

file(STRINGS ${LAMMPS_TREE}/src/version.h _ver REGEX "LAMMPS_VERSION")
string(REGEX REPLACE ".*\"(.*)\".*" "\\1" LAMMPS_VERSION "${_ver}")
string(REPLACE " " "" LAMMPS_VERSION_KEY "${LAMMPS_VERSION}")
string(MD5 _opt_key "${LAMMPS_OPTIONS}")
string(SUBSTRING ${_opt_key} 0 8 _opt_key)
set(LAMMPS_BINARY_DIR ${CDEM_CACHE}/build-${LAMMPS_VERSION_KEY}-${_origin_key}-${_opt_key})
set(LMP_EXECUTABLE ${LAMMPS_BINARY_DIR}/lmp)
message(STATUS "concrete-dem: LAMMPS ${LAMMPS_VERSION}, build cache ${LAMMPS_BINARY_DIR}")
