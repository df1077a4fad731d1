/* ----------------------------------------------------------------------
   Part of concrete-dem (LAMMPS styles for DEM fracture of concrete).
   Distributed under the GNU General Public License version 2, as LAMMPS
   itself; see the file LICENSE.

   concrete-dem: bond style bpm/softening
------------------------------------------------------------------------- */

#include "bond_bpm_softening.h"

#include "atom.h"
#include "comm.h"
#include "error.h"
#include "fix_bond_history.h"
#include "force.h"
#include "memory.h"
#include "neighbor.h"
#include "update.h"

#include <cmath>
#include <cstring>

using namespace LAMMPS_NS;
using cdem::SofteningBondState;

BondBPMSoftening::BondBPMSoftening(LAMMPS *_lmp) : BondBPMEvolving(_lmp), dtol(1e-6)
{
  sname = "bpm/softening";
  nstate = SofteningBondState::size;
  nhistory = H_STATE + nstate;
  id_fix_bond_history = utils::strdup("HISTORY_BPM_SOFTENING");
  single_extra = 7;
  svector = new double[single_extra];
}

void BondBPMSoftening::allocate()
{
  allocated = 1;
  const int np1 = atom->nbondtypes + 1;
  memory->create(setflag, np1, "bond:setflag");
  for (int i = 1; i < np1; i++) setflag[i] = 0;
  params.resize(np1);
}

int BondBPMSoftening::parse_keyword(int narg, char **arg, int iarg)
{
  if (strcmp(arg[iarg], "dtol") == 0) {
    if (iarg + 2 > narg) utils::missing_cmd_args(FLERR, "bond_style bpm/softening dtol", error);
    dtol = utils::numeric(FLERR, arg[iarg + 1], false, lmp);
    const cdem::ParamError bad = cdem::validate_dtol(dtol);
    if (!bad.ok()) error->all(FLERR, "Bond style bpm/softening: {}", bad.message());
    return 2;
  }
  return BondBPMEvolving::parse_keyword(narg, arg, iarg);
}

/* ----------------------------------------------------------------------
   bond_coeff T stiffness kn ks Sn Ss ufn ufs mu   (N/m, N, m; 2D: per unit thickness)
   bond_coeff T modulus  E kappa sigma_n sigma_s ufn ufs mu  (Pa, -, Pa, Pa, m, m, -)
------------------------------------------------------------------------- */

void BondBPMSoftening::coeff(int narg, char **arg)
{
  if (narg != 9 || (strcmp(arg[1], "stiffness") != 0 && strcmp(arg[1], "modulus") != 0))
    error->all(FLERR, "Bond style bpm/softening: bond_coeff T stiffness kn ks Sn Ss ufn ufs mu "
               "or bond_coeff T modulus E kappa sigma_n sigma_s ufn ufs mu");
  if (!allocated) allocate();
  int ilo, ihi;
  utils::bounds(FLERR, arg[0], 1, atom->nbondtypes, ilo, ihi, error);

  cdem::SofteningBondParams p;
  p.form = strcmp(arg[1], "modulus") == 0 ? cdem::SOFT_MODULUS : cdem::SOFT_STIFFNESS;
  double *v[7] = {&p.kn_or_E, &p.ks_or_kappa, &p.Sn_or_sn, &p.Ss_or_ss, &p.ufn, &p.ufs, &p.mu};
  for (int k = 0; k < 7; k++) *v[k] = utils::numeric(FLERR, arg[2 + k], false, lmp);
  // stiffness form: everything; modulus form: u_e = sigma L / E depends on the
  // particle radii and is checked per bond (init_state)
  const cdem::ParamError bad = p.validate();
  if (!bad.ok()) error->all(FLERR, "Bond style bpm/softening, bond type {}: {}", arg[0], bad.message());
  int count = 0;
  for (int i = ilo; i <= ihi; i++) {
    params[i] = p;
    setflag[i] = 1;
    count++;
  }
  if (count == 0) error->all(FLERR, "Incorrect args for bond coefficients");
  max_stretch = std::max(max_stretch, 1.5);
}

/* ----------------------------------------------------------------------
   restart: dtol; per type the form and the 7 coefficients as given
------------------------------------------------------------------------- */

void BondBPMSoftening::write_style_settings(FILE *fp)
{
  fwrite(&dtol, sizeof(double), 1, fp);
}

void BondBPMSoftening::read_style_settings(FILE *fp)
{
  if (comm->me == 0) utils::sfread(FLERR, &dtol, sizeof(double), 1, fp, nullptr, error);
  MPI_Bcast(&dtol, 1, MPI_DOUBLE, 0, world);
}

static constexpr int NSOFT = 7;

void BondBPMSoftening::pack_coeffs(int type, int *iv, double *v) const
{
  const cdem::SofteningBondParams &c = params[type];
  iv[0] = c.form;
  const double w[NSOFT] = {c.kn_or_E, c.ks_or_kappa, c.Sn_or_sn, c.Ss_or_ss, c.ufn, c.ufs, c.mu};
  for (int k = 0; k < NSOFT; k++) v[k] = w[k];
}

void BondBPMSoftening::unpack_coeffs(int type, const int *iv, const double *w)
{
  cdem::SofteningBondParams &c = params[type];
  c.form = iv[0];
  c.kn_or_E = w[0];
  c.ks_or_kappa = w[1];
  c.Sn_or_sn = w[2];
  c.Ss_or_ss = w[3];
  c.ufn = w[4];
  c.ufs = w[5];
  c.mu = w[6];
}

int BondBPMSoftening::coeff_ints() const
{
  return 1;    // the form (stiffness or modulus)
}

int BondBPMSoftening::coeff_doubles() const
{
  return NSOFT;
}

double BondBPMSoftening::normal_stiffness(int type, int i1, int i2) const
{
  return section(type, i1, i2).kn;
}

void BondBPMSoftening::init_style()
{
  BondBPMEvolving::init_style();
  if (overlay_flag)
    error->all(FLERR, "Bond style bpm/softening is a contact bond: it replaces the contact "
               "while bonded, use overlay/pair no (found yes)");
}

cdem::SofteningBondSection BondBPMSoftening::section(int type, int i1, int i2) const
{
  return cdem::make_section(params[type], atom->radius[i1], atom->radius[i2], thickness, dim);
}

void BondBPMSoftening::init_state(int type, int i1, int i2, double mult, double *state)
{
  cdem::SofteningBondSection g = section(type, i1, i2);
  g.Sn *= mult;    // a strength field scales this bond's strengths
  g.Ss *= mult;
  const cdem::ParamError bad = cdem::validate_section(params[type], g);
  if (!bad.ok())
    error->one(FLERR, "Bond style bpm/softening, bond {}-{} of type {}{}: {}", atom->tag[i1],
               atom->tag[i2], type,
               mult != 1.0 ? fmt::format(" (strengths times the field's {:.6g})", mult) : "",
               bad.message());
  cdem::init_state(params[type], g, *reinterpret_cast<SofteningBondState *>(state));
}

/* ---------------------------------------------------------------------- */

int BondBPMSoftening::bond_step(int type, int i1, int i2, const Kinematics &k, double *h,
                                int eflag)
{
  const cdem::SofteningBondParams &p = params[type];
  cdem::SofteningBondSection g = section(type, i1, i2);
  const double mult = strength_multiplier(h);
  if (mult != 1.0) {    // a strength field scales this bond's strengths
    g.Sn *= mult;
    g.Ss *= mult;
  }
  auto *s = reinterpret_cast<SofteningBondState *>(h + H_STATE);
  if (k.increments) {
    carry(k, s->us);
    carry(k, s->ff);
  }

  cdem::SofteningBondIncrement inc;
  inc.un = k.r - h[H_R0];
  for (int c = 0; c < 3; c++) inc.dus[c] = k.inc.dus[c];
  // mode_mix and energy_released are only used by the events: computed on those steps only
  const cdem::SofteningBondOutcome out = cdem::update(p, g, *s, inc, dtol, cdem::SOFT_OUT_EVENTS);

  if (out.started_softening)
    record_event(i1, i2, k.xc, EV_SOFTENING, out.energy_released, out.mode_mix);
  if (out.broke) {
    record_event(i1, i2, k.xc, EV_SOFT_BROKEN, out.energy_released, out.mode_mix);
    if (damage_flag) set_damage(i1, i2, 1.0);
  }
  if (out.removed) return 0;
  if (damage_flag) set_damage(i1, i2, s->D);

  // force on i2; torques from the shear force at the contact point (arms d1 n, -d2 n).
  // Scalar temporaries, as in BondBPMParallel::bond_step (store-to-load forwarding)
  const double n0 = k.n[0], n1 = k.n[1], n2 = k.n[2], fn = out.fn;
  const double fs0 = out.fs[0], fs1 = out.fs[1], fs2 = out.fs[2];
  const double x0 = n1 * fs2 - n2 * fs1, x1 = n2 * fs0 - n0 * fs2, x2 = n0 * fs1 - n1 * fs0;
  const double f2[3] = {-fn * n0 + fs0, -fn * n1 + fs1, -fn * n2 + fs2};
  const double t2[3] = {-k.d2 * x0, -k.d2 * x1, -k.d2 * x2};
  const double t1[3] = {-k.d1 * x0, -k.d1 * x1, -k.d1 * x2};
  const double ebond = eflag ? cdem::stored_energy(g, *s, inc.un) : 0.0;
  apply(i1, i2, f2, t1, t2, ebond, k);
  return 1;
}

/* ----------------------------------------------------------------------
   per-bond output for compute bond/local b1..b6:
   D, fn (N, tension +), |fs| (N), status (0 intact, 1 softening),
   energy dissipated so far (J), work done (J)
------------------------------------------------------------------------- */

double BondBPMSoftening::single(int type, double rsq, int i, int j, double &fforce)
{
  for (int d = 0; d < single_extra; d++) svector[d] = 0.0;
  fforce = 0.0;
  if (type <= 0) return 0.0;
  double h[H_STATE + SofteningBondState::size + 1];    // + the field's multiplier
  if (!fetch_history(i, j, h)) return 0.0;
  const auto *s = reinterpret_cast<const SofteningBondState *>(h + H_STATE);
  cdem::SofteningBondSection g = section(type, i, j);
  const double mult = strength_multiplier(h);
  g.Sn *= mult;
  g.Ss *= mult;
  const double r = sqrt(rsq), un = r - h[H_R0];
  const double fn = cdem::softening_normal_force(g, *s, un);
  double fs[3];
  cdem::softening_shear_force(g, *s, fs);    // -(1-D) ks us + D ff (ff: frictional element)
  fforce = -fn / r;
  const double stored = cdem::stored_energy(g, *s, un);
  svector[0] = s->D;
  svector[1] = fn;
  svector[2] = cdem::norm(fs);
  svector[3] = s->status;
  svector[4] = s->work - stored;
  svector[5] = s->work;
  svector[6] = mult;
  return stored;
}
