/* ----------------------------------------------------------------------
   Part of concrete-dem (LAMMPS styles for DEM fracture of concrete).
   Distributed under the GNU General Public License version 2, as LAMMPS
   itself; see the file LICENSE.

   concrete-dem: bond style bpm/parallel
------------------------------------------------------------------------- */

#include "bond_bpm_parallel.h"

#include "atom.h"
#include "comm.h"
#include "error.h"
#include "fix_bond_history.h"
#include "force.h"
#include "math_const.h"
#include "memory.h"
#include "neighbor.h"
#include "update.h"

#include <cmath>
#include <cstring>

using namespace LAMMPS_NS;
using cdem::ParallelBondState;

BondBPMParallel::BondBPMParallel(LAMMPS *_lmp) : BondBPMEvolving(_lmp), moments(1)
{
  sname = "bpm/parallel";
  nstate = ParallelBondState::size;
  nhistory = H_STATE + nstate;
  id_fix_bond_history = utils::strdup("HISTORY_BPM_PARALLEL");
  single_extra = 8;
  svector = new double[single_extra];
}

void BondBPMParallel::allocate()
{
  allocated = 1;
  const int np1 = atom->nbondtypes + 1;
  memory->create(setflag, np1, "bond:setflag");
  for (int i = 1; i < np1; i++) setflag[i] = 0;
  params.resize(np1);
}

int BondBPMParallel::parse_keyword(int narg, char **arg, int iarg)
{
  if (strcmp(arg[iarg], "moments") == 0) {
    if (iarg + 2 > narg) utils::missing_cmd_args(FLERR, "bond_style bpm/parallel moments", error);
    moments = utils::logical(FLERR, arg[iarg + 1], false, lmp);
    return 2;
  }
  return BondBPMEvolving::parse_keyword(narg, arg, iarg);
}

/* ----------------------------------------------------------------------
   bond_coeff T Eb kappa_b lambda beta sigma_t C phi a phi_r   (SI, angles in degrees)
------------------------------------------------------------------------- */

void BondBPMParallel::coeff(int narg, char **arg)
{
  if (narg != 10)
    error->all(FLERR, "Bond style bpm/parallel: bond_coeff needs 9 values after the type "
               "(Eb kappa_b lambda beta sigma_t C phi a phi_r), got {}", narg - 1);
  if (!allocated) allocate();
  int ilo, ihi;
  utils::bounds(FLERR, arg[0], 1, atom->nbondtypes, ilo, ihi, error);

  const double deg = MathConst::MY_PI / 180.0;
  cdem::ParallelBondParams p;
  p.Eb = utils::numeric(FLERR, arg[1], false, lmp);
  p.kappa_b = utils::numeric(FLERR, arg[2], false, lmp);
  p.lambda = utils::numeric(FLERR, arg[3], false, lmp);
  p.beta = utils::numeric(FLERR, arg[4], false, lmp);
  p.sigma_t = utils::numeric(FLERR, arg[5], false, lmp);
  p.C = utils::numeric(FLERR, arg[6], false, lmp);
  p.phi = utils::numeric(FLERR, arg[7], false, lmp) * deg;
  p.a = utils::numeric(FLERR, arg[8], false, lmp);
  p.phi_r = utils::numeric(FLERR, arg[9], false, lmp) * deg;
  const cdem::ParamError bad = p.validate();
  if (!bad.ok()) error->all(FLERR, "Bond style bpm/parallel, bond type {}: {}", arg[0], bad.message());

  int count = 0;
  for (int i = ilo; i <= ihi; i++) {
    params[i] = p;
    setflag[i] = 1;
    count++;
  }
  if (count == 0) error->all(FLERR, "Incorrect args for bond coefficients");
  // bonds break by strength; the neighbor cutoff heuristic only needs a modest stretch
  max_stretch = std::max(max_stretch, 1.5);
}

/* ----------------------------------------------------------------------
   restart: moments; per type the 9 coefficients as stored (angles in radians)
------------------------------------------------------------------------- */

void BondBPMParallel::write_style_settings(FILE *fp)
{
  fwrite(&moments, sizeof(int), 1, fp);
}

void BondBPMParallel::read_style_settings(FILE *fp)
{
  if (comm->me == 0) utils::sfread(FLERR, &moments, sizeof(int), 1, fp, nullptr, error);
  MPI_Bcast(&moments, 1, MPI_INT, 0, world);
}

static constexpr int NPARALLEL = 9;

void BondBPMParallel::pack_coeffs(int type, int *, double *v) const
{
  const cdem::ParallelBondParams &p = params[type];
  const double w[NPARALLEL] = {p.Eb, p.kappa_b, p.lambda, p.beta, p.sigma_t, p.C, p.phi, p.a, p.phi_r};
  for (int k = 0; k < NPARALLEL; k++) v[k] = w[k];
}

void BondBPMParallel::unpack_coeffs(int type, const int *, const double *v)
{
  cdem::ParallelBondParams &p = params[type];
  p.Eb = v[0];
  p.kappa_b = v[1];
  p.lambda = v[2];
  p.beta = v[3];
  p.sigma_t = v[4];
  p.C = v[5];
  p.phi = v[6];
  p.a = v[7];
  p.phi_r = v[8];
}

int BondBPMParallel::coeff_doubles() const
{
  return NPARALLEL;
}

// inline: called on every bond-step, and only from this file
inline cdem::ParallelBondSection BondBPMParallel::section(int type, int i1, int i2) const
{
  return cdem::make_section(params[type], atom->radius[i1], atom->radius[i2], thickness, dim);
}

double BondBPMParallel::normal_stiffness(int type, int i1, int i2) const
{
  const cdem::ParallelBondSection g = section(type, i1, i2);
  return g.kn * g.A;
}

cdem::ParallelBondParams BondBPMParallel::scaled_params(int type, double mult) const
{
  // a strength field scales this bond's sigma_t and C (a copy of the type's parameters)
  cdem::ParallelBondParams p = params[type];
  p.sigma_t *= mult;
  p.C *= mult;
  return p;
}

void BondBPMParallel::init_state(int type, int i1, int i2, double mult, double *state)
{
  cdem::init_state(scaled_params(type, mult), section(type, i1, i2),
                   *reinterpret_cast<ParallelBondState *>(state));
}

/* ---------------------------------------------------------------------- */

int BondBPMParallel::bond_step(int type, int i1, int i2, const Kinematics &k, double *h,
                               int eflag)
{
  const cdem::ParallelBondSection g = section(type, i1, i2);
  auto *s = reinterpret_cast<ParallelBondState *>(h + H_STATE);
  const double mult = strength_multiplier(h);    // 1 without a field: the type's own
  if (k.increments) {
    carry(k, s->fs);
    if (moments) carry(k, s->mb);
  }

  cdem::ParallelBondIncrement inc;
  inc.un = k.r - h[H_R0];
  for (int c = 0; c < 3; c++) {
    inc.dus[c] = k.inc.dus[c];
    inc.dthb[c] = k.inc.dthb[c];
  }
  inc.dtht = k.inc.dtht;
  const cdem::ParallelBondOutcome out =
      mult == 1.0 ? cdem::update(params[type], g, *s, inc, moments)
                  : cdem::update(scaled_params(type, mult), g, *s, inc, moments);

  if (out.broke) {
    record_event(i1, i2, k.xc, out.mode == cdem::FAIL_TENSION ? EV_TENSION : EV_SHEAR,
                 out.energy_released, out.mode_mix);
    if (damage_flag) set_damage(i1, i2, 1.0);
  }
  if (out.removed) return 0;

  // force on i2, torques on both (contact-point arms d1 n and -d2 n); moments from the state.
  // Written with scalar temporaries: a vector just stored element by element and read back
  // two elements at a time (out.fs, n x fs) stalled the CPU's store-to-load forwarding
  const double n0 = k.n[0], n1 = k.n[1], n2 = k.n[2], fn = out.fn;
  const double fs0 = out.fs[0], fs1 = out.fs[1], fs2 = out.fs[2];
  const double x0 = n1 * fs2 - n2 * fs1, x1 = n2 * fs0 - n0 * fs2, x2 = n0 * fs1 - n1 * fs0;
  const double mt = s->mt, m0 = s->mb[0] + mt * n0, m1 = s->mb[1] + mt * n1,
               m2 = s->mb[2] + mt * n2;
  const double f2[3] = {-fn * n0 + fs0, -fn * n1 + fs1, -fn * n2 + fs2};
  const double t2[3] = {m0 - k.d2 * x0, m1 - k.d2 * x1, m2 - k.d2 * x2};
  const double t1[3] = {-m0 - k.d1 * x0, -m1 - k.d1 * x1, -m2 - k.d1 * x2};
  const double ebond = eflag ? cdem::stored_energy(g, *s, moments) : 0.0;
  apply(i1, i2, f2, t1, t2, ebond, k);
  return 1;
}

/* ----------------------------------------------------------------------
   per-bond output for compute bond/local b1..b8:
   fn (N, tension +), |fs| (N), |mb| (N m), status, sigma_max, tau_max (Pa),
   strength multiplier (1 without a field), utilization (1 at failure)
------------------------------------------------------------------------- */

double BondBPMParallel::single(int type, double rsq, int i, int j, double &fforce)
{
  for (int d = 0; d < single_extra; d++) svector[d] = 0.0;
  fforce = 0.0;
  if (type <= 0) return 0.0;
  double h[H_STATE + ParallelBondState::size + 1];    // + the field's multiplier
  if (!fetch_history(i, j, h)) return 0.0;
  const auto *s = reinterpret_cast<const ParallelBondState *>(h + H_STATE);
  const cdem::ParallelBondSection g = section(type, i, j);
  const double r = sqrt(rsq);
  fforce = -s->fn / r;    // LAMMPS sign: fforce > 0 pushes apart
  svector[0] = s->fn;
  svector[1] = cdem::norm(s->fs);
  svector[2] = cdem::norm(s->mb);
  svector[3] = s->status;
  svector[4] = s->fn / g.A + (g.I > 0 ? params[type].beta * svector[2] * g.Rb / g.I : 0.0);
  svector[5] = svector[1] / g.A;
  svector[6] = strength_multiplier(h);
  svector[7] = svector[6] == 1.0 ? cdem::utilization(params[type], g, *s)
                                 : cdem::utilization(scaled_params(type, svector[6]), g, *s);
  return cdem::stored_energy(g, *s, moments);
}
