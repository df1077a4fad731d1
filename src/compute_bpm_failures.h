/* -*- c++ -*- ----------------------------------------------------------
   Part of concrete-dem (LAMMPS styles for DEM fracture of concrete).
   Distributed under the GNU General Public License version 2, as LAMMPS
   itself; see the file LICENSE.

   concrete-dem: compute bpm/failures
   Global counts of bond failure and softening events of the bpm/parallel
   and bpm/softening bond styles (summed over ranks, and over the
   sub-styles of bond_style hybrid), for thermo output.
------------------------------------------------------------------------- */

#ifdef COMPUTE_CLASS
// clang-format off
ComputeStyle(bpm/failures,ComputeBPMFailures);
// clang-format on
#else

#ifndef LMP_COMPUTE_BPM_FAILURES_H
#define LMP_COMPUTE_BPM_FAILURES_H

#include "compute.h"

#include <vector>

namespace LAMMPS_NS {

class ComputeBPMFailures : public Compute {
 public:
  ComputeBPMFailures(class LAMMPS *, int, char **);
  ~ComputeBPMFailures() override;
  void init() override;
  void compute_vector() override;

 private:
  std::vector<class BondBPMEvolving *> styles;
};

}    // namespace LAMMPS_NS

#endif
#endif
