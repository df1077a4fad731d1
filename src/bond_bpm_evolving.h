/* -*- c++ -*- ----------------------------------------------------------
   Part of concrete-dem (LAMMPS styles for DEM fracture of concrete).
   Distributed under the GNU General Public License version 2, as LAMMPS
   itself; see the file LICENSE.

   concrete-dem: common adapter for BPM bond styles whose per-bond state
   evolves every step (incremental parallel bond, softening bond).

   It owns what both bond styles share, so that each style class only maps
   its kernel (cdem_*_law.h) onto LAMMPS:
   - settings: thickness (2D), events, damage/atom, on top of BondBPM's
     overlay/pair, break, store/local;
   - bond kinematics at the contact point (normal, opening, shear and
     rotation increments, objective frame update of stored vectors);
   - history layout: [0] r0, [1..3] normal of the previous step, then the
     kernel state; every update is also written to the per-atom copy so
     single(), compute bond/local, write_restart and migration see it;
   - failure and softening events (a FixStoreLocal with 9 columns) and
     global counters read by compute bpm/failures;
   - application of forces and torques, energy/virial tally;
   - restart files: settings and per-type coefficients (write_restart,
     read_restart, *_restart_settings), so read_restart needs no bond_style
     or bond_coeff; a restart of another bond style is detected;
   - setup checks (rank 0 warnings): time step against the stable estimate
     of the bonds, bonds whose reference state was set far from touching.
   It is not a style itself.
------------------------------------------------------------------------- */

#ifndef LMP_BOND_BPM_EVOLVING_H
#define LMP_BOND_BPM_EVOLVING_H

#include "atom.h"
#include "bond_bpm.h"
#include "cdem_bond_kinematics.h"
#include "force.h"

#include <string>
#include <vector>

namespace LAMMPS_NS {

class BondBPMEvolving : public BondBPM {
 public:
  // global counters, summed over ranks by compute bpm/failures
  enum { EV_TENSION = 1, EV_SHEAR = 2, EV_SOFTENING = 3, EV_SOFT_BROKEN = 4 };
  enum { C_TENSION, C_SHEAR, C_SOFTENING, C_SOFT_BROKEN, C_ENERGY, NCOUNTERS };
  double counters[NCOUNTERS];

  BondBPMEvolving(class LAMMPS *);
  ~BondBPMEvolving() override;
  void compute(int, int) override;
  void init_style() override;
  void settings(int, char **) override;
  void write_restart(FILE *) override;
  void read_restart(FILE *) override;
  void write_restart_settings(FILE *) override;
  void read_restart_settings(FILE *) override;
  int pack_reverse_comm(int, int, double *) override;
  void unpack_reverse_comm(int, int *, double *) override;
  static constexpr int NEVENT = 9;    // time id1 id2 x y z mode energy mix

  // setup checks (doc/bond_bpm_*.md, "Restart, fix_modify, ..."):
  // warn when dt > DT_WARN sqrt(m_i / K_i) for some particle i (K_i: sum of the
  // normal stiffnesses of its bonds), and when a bond takes its reference state at
  // |r0 - (R_i + R_j)| > REF_TOL (R_i + R_j)
  static constexpr double DT_WARN = 1.2;
  static constexpr double REF_TOL = 0.05;
  static constexpr int RESTART_MAGIC = 0x43444d31;    // marks our restart settings block
  static constexpr int RESTART_VERSION = 2;    // 2: + the strength field (reads 1 too)

 protected:
  static constexpr int H_R0 = 0, H_N = 1, H_STATE = 4;    // history layout
  double thickness;
  int dim;
  int nstate;    // doubles of kernel state after H_STATE

  char *id_fix_events;
  class FixStoreLocal *fix_events;
  int events_every;

  int damage_flag, index_damage;
  char *id_fix_damage;

  // strength field (keyword field ID types): one more history value per bond, the
  // strength multiplier m, set from fix random/field when the bond is initialised
  int field_flag;
  int h_mult;                 // its index in the history, -1 without a field
  char *id_fix_field;
  std::string field_types;    // bond types multiplied (a type range, e.g. * or 1*2)
  std::vector<char> field_on; // per type: 1 if multiplied
  class FixRandomField *fix_field;
  void enable_field();
  double strength_multiplier(const double *h) const { return h_mult >= 0 ? h[h_mult] : 1.0; }

  // contact-point kinematics of a bond (i1 has the lower tag)
  struct Kinematics {
    double n[3];       // unit normal i1 -> i2
    double r;          // centre distance
    double d1, d2;     // distances of the contact point from the two centres
    double xc[3];      // contact point
    cdem::BondIncrements inc;    // of this step: dus (i2 rel. i1), dthb, dtht, twist
    cdem::TangentRotation frame;    // 3D: old frame -> new frame, for the stored vectors
    double t_old[3], t_new[3];    // 2D: in-plane tangents z x n of the old and new normal
    int increments;    // 0 during setup: the stored state is re-evaluated, not moved
  };

  // One bond, one step: move the kernel state h + H_STATE with k, apply
  // forces, record events.  Return 0 when the bond must be deleted.
  virtual int bond_step(int type, int i1, int i2, const Kinematics &k, double *h, int eflag) = 0;
  // n_old: bond normal of the previous step (history); increments are taken
  // about the mid-step normal and turned into the current tangent plane
  // (2D: the same increments, computed with every vector in the xy plane and every
  // rotation about z: no frame matrix, no trigonometry; see kinematics())
  void kinematics(int i1, int i2, const double *n_old, Kinematics &k);
  // rotate a stored vector carried by the bond frame into the new frame
  // (inline: called for every stored vector of every bond-step, from the styles' files)
  void carry(const Kinematics &k, double *v) const
  {
    if (dim == 2) cdem::carry_2d(k.t_old, k.t_new, v);
    else cdem::carry_3d(k.frame, k.n, v);
  }

  std::string sname;    // own style name (bpm/parallel, bpm/softening)
  std::string label() const;    // sname, and the hybrid style it is a sub-style of

  // restart: style-specific settings (rank 0 writes; read_* reads on rank 0 and
  // broadcasts) and per-type coefficients: the table of every bond type is written
  // and read here (setflag, then coeff_ints() ints and coeff_doubles() doubles per
  // type); the style only packs and unpacks one type's coefficients
  virtual void write_style_settings(FILE *) {}
  virtual void read_style_settings(FILE *) {}
  virtual int coeff_ints() const { return 0; }
  virtual int coeff_doubles() const = 0;
  virtual void pack_coeffs(int type, int *iv, double *dv) const = 0;
  virtual void unpack_coeffs(int type, const int *iv, const double *dv) = 0;
  virtual void allocate() = 0;
  void write_coeffs(FILE *);
  void read_coeffs(FILE *);
  int restart_settings_read;    // 1 once read_restart_settings found our block
  void make_fixes();            // events STORE/LOCAL fix (settings, read_restart)
  void write_string(FILE *, const std::string &) const;
  std::string read_string(FILE *) const;

  // setup checks
  virtual double normal_stiffness(int type, int i1, int i2) const = 0;    // N/m of one bond
  void setup_checks();
  void check_time_step();
  void report_reference();
  void check_restart_history();
  double dt_checked;            // dt of the last time-step check
  bigint nref_bad;              // local: bonds initialised far from touching, since the last report
  double ref_worst;             // local: signed relative deviation of the worst one
  tagint ref_worst_tags[2];
  double ref_worst_r0;
  std::vector<double> ksum, kstiff, ktype;    // per-atom work arrays of check_time_step

  void order(int &i1, int &i2) const;
  double init_bond(int n, int i1, int i2);     // r0 and normal into history
  // kernel state of a new bond; mult multiplies its strengths (1 without a field)
  virtual void init_state(int type, int i1, int i2, double mult, double *state) = 0;
  void sync_history(int n, int i1, int i2);    // bondstore[n] -> per-atom copies
  void sync_all_history();                     // every bond of the bond list
  bigint synced_step;                          // step at which the per-atom copy is current
  int find_history(int i, int j) const;        // index m of bond j in i's list, or -1
  // per-atom copy of the history of bond i-j into h (for single()); orders i, j
  // by tag; returns 0 if the bond has no history yet
  int fetch_history(int &i, int &j, double *h);

  // force f2 on i2 (f1 = -f2), torques t1 and t2; tally energy ebond.  Inline (below):
  // called on every bond-step from the styles' bond_step, whose just-built f2, t1, t2 a
  // call would read back from memory
  inline void apply(int i1, int i2, const double *f2, const double *t1, const double *t2,
                    double ebond, const Kinematics &k);
  void record_event(int i1, int i2, const double *xc, int mode, double energy, double mix);
  // per-atom map: largest damage a bond of the atom ever reached (1 = failed)
  void set_damage(int i1, int i2, double d);
  // parse one style keyword at arg[iarg]; return the number of words used, 0 if unknown
  virtual int parse_keyword(int narg, char **arg, int iarg);
};

void BondBPMEvolving::apply(int i1, int i2, const double *f2, const double *t1, const double *t2,
                            double ebond, const Kinematics &k)
{
  double **f = atom->f;
  double **torque = atom->torque;
  const int nlocal = atom->nlocal;
  const int newton_bond = force->newton_bond;
  if (newton_bond || i1 < nlocal) {
    for (int c = 0; c < 3; c++) {
      f[i1][c] -= f2[c];
      torque[i1][c] += t1[c];
    }
  }
  if (newton_bond || i2 < nlocal) {
    for (int c = 0; c < 3; c++) {
      f[i2][c] += f2[c];
      torque[i2][c] += t2[c];
    }
  }
  if (evflag)
    ev_tally_xyz(i1, i2, nlocal, newton_bond, ebond, -f2[0], -f2[1], -f2[2], -k.r * k.n[0],
                 -k.r * k.n[1], -k.r * k.n[2]);
}

}    // namespace LAMMPS_NS

#endif
