/* ----------------------------------------------------------------------
   Part of concrete-dem (LAMMPS styles for DEM fracture of concrete).
   Distributed under the GNU General Public License version 2, as LAMMPS
   itself; see the file LICENSE.

   concrete-dem: compute bpm/failures
   vector: [1] tension failures, [2] shear failures, [3] bonds that started
   softening, [4] softening bonds broken, [5] energy released (J)
------------------------------------------------------------------------- */

#include "compute_bpm_failures.h"

#include "bond_bpm_evolving.h"
#include "bond_hybrid.h"
#include "error.h"
#include "force.h"
#include "update.h"

using namespace LAMMPS_NS;

ComputeBPMFailures::ComputeBPMFailures(LAMMPS *lmp, int narg, char **arg) :
    Compute(lmp, narg, arg)
{
  if (narg != 3) error->all(FLERR, "Illegal compute bpm/failures command: no arguments expected");
  vector_flag = 1;
  size_vector = BondBPMEvolving::NCOUNTERS;
  extvector = 1;
  vector = new double[size_vector];
}

ComputeBPMFailures::~ComputeBPMFailures()
{
  delete[] vector;
}

void ComputeBPMFailures::init()
{
  styles.clear();
  if (auto b = dynamic_cast<BondBPMEvolving *>(force->bond)) styles.push_back(b);
  if (auto h = dynamic_cast<BondHybrid *>(force->bond))
    for (int m = 0; m < h->nstyles; m++)
      if (auto b = dynamic_cast<BondBPMEvolving *>(h->styles[m])) styles.push_back(b);
  if (styles.empty())
    error->all(FLERR, "Compute bpm/failures needs bond style bpm/parallel or bpm/softening");
}

void ComputeBPMFailures::compute_vector()
{
  invoked_vector = update->ntimestep;
  double local[BondBPMEvolving::NCOUNTERS] = {0.0};
  for (auto b : styles)
    for (int k = 0; k < size_vector; k++) local[k] += b->counters[k];
  MPI_Allreduce(local, vector, size_vector, MPI_DOUBLE, MPI_SUM, world);
}
