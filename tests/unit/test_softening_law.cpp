// Unit tests of the exponential-softening contact bond kernel (doc/theory/softening_bond.md).
// Each test drives update() the way the adapter does (no rotation here, so
// the accumulated us is just the sum of the increments) and checks physics
// against closed forms.  Measured errors are printed as "[measured] ...".
#include "cdem_softening_law.h"

#include <gtest/gtest.h>

#include <cmath>
#include <algorithm>
#include <cstdio>
#include <cstring>
#include <limits>
#include <random>
#include <vector>

using namespace cdem;

namespace {

constexpr double kDtol = 1e-6;    // breaking tolerance used throughout

// study's two-particle set (Table 5.1): kn 2e9, ks 1e9 N/m, Sn 1 kN, Ss 0.5 kN, uf 1 um, mu 0.5
SofteningBondParams study() { return {SOFT_STIFFNESS, 2.0e9, 1.0e9, 1000.0, 500.0, 1.0e-6, 1.0e-6, 0.5}; }
// its per-contact values: the stiffness form in 3D (kn ... as given, bitwise)
SofteningBondSection section_of(const SofteningBondParams &p) { return make_section(p, 1.0, 1.0, 0.0, 3); }

bool finite(const SofteningBondOutcome &o, const SofteningBondState &s)
{
  bool ok = std::isfinite(o.fn) && std::isfinite(o.mode_mix) && std::isfinite(o.energy_released);
  for (int d = 0; d < 3; d++) ok = ok && std::isfinite(o.fs[d]) && std::isfinite(s.us[d]) && std::isfinite(s.ff[d]);
  return ok && std::isfinite(s.D) && std::isfinite(s.ustar_n) && std::isfinite(s.ustar_s) && std::isfinite(s.work);
}

// analytic pure-mode force-displacement curve
double curve(double k, double S, double uf, double u)
{
  const double ue = S / k;
  return u <= ue ? k * u : S * std::exp(-(u - ue) / (uf - ue));
}

struct PureRun {
  double max_rel_err = 0.0, peak = 0.0, u_peak = 0.0, u_break = -1.0, work = 0.0, diss_at_break = 0.0;
  double max_prepeak_diss = 0.0;
  double dtol = 0.0;    // the breaking tolerance this run passed to update(): energy bounds use it
  int n_started = 0, n_broke = 0, i_started = -1;
  bool all_finite = true, monotone_D = true, dir_ok = true, mix_ok = true;
};

// pure mode I (mode = 0) or II (mode = 1) driven in increments h until broken
PureRun run_pure(const SofteningBondParams &p, int mode, double h, double dtol = kDtol, int max_steps = 10000000)
{
  const SofteningBondSection sec = section_of(p);
  PureRun r;
  r.dtol = dtol;
  SofteningBondState s;
  init_state(p, sec, s);
  const double dir[3] = {0.6, 0.0, 0.8};    // shear direction in the tangent plane
  const double k = mode == 0 ? sec.kn : sec.ks, S = mode == 0 ? sec.Sn : sec.Ss, uf = mode == 0 ? p.ufn : p.ufs;
  double Dprev = 0.0;
  for (int i = 1; i <= max_steps; i++) {
    const double u = i * h, du = u - (i - 1) * h;
    SofteningBondIncrement inc{mode == 0 ? u : 0.0, {0.0, 0.0, 0.0}};
    if (mode == 1)
      for (int d = 0; d < 3; d++) inc.dus[d] = du * dir[d];
    SofteningBondOutcome o = update(p, sec, s, inc, dtol);
    r.all_finite = r.all_finite && finite(o, s);
    r.monotone_D = r.monotone_D && s.D >= Dprev && s.D < 1.0;
    Dprev = s.D;
    if (o.started_softening) { r.n_started++; r.i_started = i; }
    if (o.broke) {
      r.n_broke++;
      r.u_break = u;
      r.work = s.work;
      r.diss_at_break = o.energy_released;
      r.dir_ok = r.dir_ok && o.fn == 0.0 && norm(o.fs) == 0.0;
      break;
    }
    double F;
    if (mode == 0) {
      F = o.fn;
      r.dir_ok = r.dir_ok && norm(o.fs) == 0.0;
      r.mix_ok = r.mix_ok && std::fabs(o.mode_mix) < 1e-12;
    } else {
      F = norm(o.fs);
      // fs antiparallel to us, no normal force, no friction without compression
      r.dir_ok = r.dir_ok && o.fn == 0.0 && norm(s.ff) == 0.0 &&
                 std::fabs(dot(o.fs, dir) + F) <= 1e-12 * F;
      r.mix_ok = r.mix_ok && std::fabs(o.mode_mix - 90.0) < 1e-12;
    }
    const double Fa = curve(k, S, uf, u);
    r.max_rel_err = std::max(r.max_rel_err, std::fabs(F - Fa) / Fa);
    if (F > r.peak) { r.peak = F; r.u_peak = u; }
    if (s.D == 0.0) r.max_prepeak_diss = std::max(r.max_prepeak_diss, std::fabs(o.energy_released) / s.work);
  }
  return r;
}

}    // namespace

/* ---------------------------------------------------------------- layout */

TEST(SofteningLaw, StateLayoutAndInit)
{
  static_assert(SofteningBondState::size == 13, "13 doubles");
  EXPECT_EQ(sizeof(SofteningBondState), 13 * sizeof(double));
  SofteningBondState s;
  init_state(study(), section_of(study()), s);
  const double *v = reinterpret_cast<const double *>(&s);
  EXPECT_EQ(v[7], 0.0);           // D at index 7
  EXPECT_EQ(v[8], 5e-7);          // ustar_n = u_e^n
  EXPECT_EQ(v[9], 5e-7);          // ustar_s = u_e^s
  EXPECT_EQ(v[11], SOFT_INTACT);  // status at index 11
  EXPECT_EQ(v[12], 1.0);          // omD = 1 - D
  EXPECT_EQ(s.work, 0.0);
  EXPECT_EQ(s.un_prev, 0.0);
}

/* ---------------------------------------------------------------- validation */

TEST(SofteningLaw, ValidateRejectsBadValuesNamingThem)
{
  EXPECT_EQ(study().validate().message(), "");
  auto msg = [](void (*f)(SofteningBondParams &)) {
    SofteningBondParams p = study();
    f(p);
    return p.validate().message();
  };
  std::string m = msg([](SofteningBondParams &p) { p.ufn = 4e-7; });
  EXPECT_EQ(m, "ufn = 4e-07 must exceed u_e^n = Sn/kn = 5e-07");
  m = msg([](SofteningBondParams &p) { p.ufn = 5e-7; });    // uf == ue is rejected too
  EXPECT_NE(m.find("ufn = 5e-07"), std::string::npos) << m;
  m = msg([](SofteningBondParams &p) { p.ufs = 2e-7; });
  EXPECT_NE(m.find("ufs = 2e-07 must exceed u_e^s = Ss/ks = 5e-07"), std::string::npos) << m;
  m = msg([](SofteningBondParams &p) { p.kn_or_E = -2e9; });
  EXPECT_NE(m.find("kn = -2e+09"), std::string::npos) << m;
  m = msg([](SofteningBondParams &p) { p.ks_or_kappa = 0.0; });
  EXPECT_NE(m.find("ks = 0"), std::string::npos) << m;
  m = msg([](SofteningBondParams &p) { p.Sn_or_sn = -1000; });
  EXPECT_NE(m.find("Sn = -1000"), std::string::npos) << m;
  m = msg([](SofteningBondParams &p) { p.Ss_or_ss = -5; });
  EXPECT_NE(m.find("Ss = -5"), std::string::npos) << m;
  m = msg([](SofteningBondParams &p) { p.mu = -0.5; });
  EXPECT_NE(m.find("mu = -0.5"), std::string::npos) << m;
  m = msg([](SofteningBondParams &p) { p.ufs = std::nan(""); });
  EXPECT_NE(m.find("ufs = nan"), std::string::npos) << m;
  SofteningBondParams p = study();
  p.mu = 0.0;
  EXPECT_EQ(p.validate().message(), "");    // frictionless is allowed
  EXPECT_EQ(validate_dtol(1e-6).message(), "");
  EXPECT_NE(validate_dtol(0.0).message().find("dtol = 0"), std::string::npos);
  EXPECT_NE(validate_dtol(1.0).message(), "");
}

/* ---------------------------------------------------------------- inverse */

// D^k(u*(D)) = D to 1e-12 absolute, and 1-D to 1e-9 relative (D -> 1), for
// rho = uf/ue from 1.001 to 1e6.  For the extreme brittle rho = 1 + 1e-6 the
// displacement itself cannot carry D that finely (D goes 0 -> 1 within ~1e-5 ue,
// i.e. dD/du * ulp(u) ~ 1e-10): there the bound is 1e-12 + 4 eps |dD/du| u, the
// conditioning of D(u) in double.  u*(D) is non-decreasing (strictly where resolvable).
TEST(SofteningLaw, InverseRoundTrip)
{
  const double ue = 5e-7, eps = std::numeric_limits<double>::epsilon();
  std::vector<double> Ds;
  for (int e = 15; e >= 3; e--) Ds.push_back(std::pow(10.0, -e));
  for (int j = 1; j < 100; j++) Ds.push_back(0.01 * j);
  for (int e = 2; e <= 15; e++) Ds.push_back(1.0 - std::pow(10.0, -e));
  std::sort(Ds.begin(), Ds.end());
  Ds.erase(std::unique(Ds.begin(), Ds.end(), [](double a, double b) { return std::fabs(a - b) < 1e-15; }), Ds.end());
  double max_abs = 0.0, max_rel_omD = 0.0, max_abs_brittle = 0.0;
  for (double rho : {1.0 + 1e-6, 1.001, 1.5, 2.0, 6.0, 1000.0, 1e6}) {
    const bool brittle = rho < 1.0005;
    const double uf = rho * ue;
    double uprev = ue;
    EXPECT_EQ(pure_mode_ustar(ue, uf, 0.0), ue);
    for (double D : Ds) {
      const double u = pure_mode_ustar(ue, uf, D);
      ASSERT_TRUE(std::isfinite(u)) << rho << " " << D;
      EXPECT_GE(u, uprev) << "u*(D) must not decrease, rho " << rho << " D " << D;
      if (!brittle && D > 1e-10) {
        EXPECT_GT(u, uprev) << "rho " << rho << " D " << D;
      }
      uprev = u;
      const double D2 = pure_mode_damage(ue, uf, u);
      const double omD2 = std::exp(-pure_mode_L(ue, uf, u)), omD = 1.0 - D;
      const double cond = 4.0 * eps * (1.0 - D) * (u / (uf - ue) + 1.0);    // |dD/du| u * 4 eps
      if (brittle) {
        max_abs_brittle = std::max(max_abs_brittle, std::fabs(D2 - D));
        EXPECT_LE(std::fabs(D2 - D), 1e-12 + cond) << "rho " << rho << " D " << D;
      } else {
        max_abs = std::max(max_abs, std::fabs(D2 - D));
        max_rel_omD = std::max(max_rel_omD, std::fabs(omD2 - omD) / omD);
        EXPECT_LE(std::fabs(D2 - D), 1e-12) << "rho " << rho << " D " << D;
        EXPECT_LE(std::fabs(omD2 - omD), 1e-9 * omD) << "rho " << rho << " D " << D;
      }
    }
  }
  // out-of-range arguments: no NaN
  EXPECT_EQ(pure_mode_ustar(ue, 2 * ue, -0.1), ue);
  EXPECT_TRUE(std::isinf(pure_mode_ustar(ue, 2 * ue, 1.0)));
  std::printf("[measured] inverse round trip (rho 1.001..1e6): max |D(u*(D)) - D| = %.3g, "
              "max rel err of 1-D = %.3g; brittle rho = 1+1e-6: max |dD| = %.3g (conditioning-limited)\n",
              max_abs, max_rel_omD, max_abs_brittle);
}

/* ---------------------------------------------------------------- pure modes */

// Law evaluated exactly at each u: F = kn u up to u_e, Sn exp(-(u-ue)/(uf-ue)) beyond, within 1e-9 relative.
TEST(SofteningLaw, PureModeI)
{
  const SofteningBondParams p = study();
  const double ue = 5e-7, h = 1e-9;    // 500 steps to the peak
  PureRun r = run_pure(p, 0, h);
  EXPECT_LE(r.max_rel_err, 1e-9);
  EXPECT_NEAR(r.peak, 1000.0, 1e-9 * 1000.0);
  EXPECT_NEAR(r.u_peak, ue, 1.01 * h);
  EXPECT_EQ(r.n_started, 1);
  EXPECT_GT(r.i_started * h, ue);
  EXPECT_LE((r.i_started - 1) * h, ue);
  EXPECT_EQ(r.n_broke, 1);
  // breaks at the first step with 1 - D < dtol: analytic u_b = u*(1 - dtol)
  const double ub = pure_mode_ustar(ue, p.ufn, 1.0 - r.dtol);
  EXPECT_GE(r.u_break, ub * (1 - 1e-9));
  EXPECT_LT(r.u_break, ub + h);
  EXPECT_TRUE(r.all_finite && r.monotone_D && r.dir_ok && r.mix_ok);
  EXPECT_DOUBLE_EQ(r.diss_at_break, r.work);    // all energy dissipated once broken
  EXPECT_LE(r.max_prepeak_diss, 1e-12);          // nothing dissipated before the peak
  std::printf("[measured] mode I: max rel err vs analytic %.3g, peak %.12g N at %.6g m, broken at %.6g m\n",
              r.max_rel_err, r.peak, r.u_peak, r.u_break);
}

TEST(SofteningLaw, PureModeII)
{
  const SofteningBondParams p = study();
  const double ue = 5e-7, h = 1e-9;
  PureRun r = run_pure(p, 1, h);
  EXPECT_LE(r.max_rel_err, 1e-9);
  EXPECT_NEAR(r.peak, 500.0, 1e-9 * 500.0);
  EXPECT_NEAR(r.u_peak, ue, 1.01 * h);
  EXPECT_EQ(r.n_started, 1);
  EXPECT_EQ(r.n_broke, 1);    // un = 0 is not compression: pure mode II breaks
  EXPECT_TRUE(r.all_finite && r.monotone_D && r.dir_ok && r.mix_ok);
  std::printf("[measured] mode II: max rel err vs analytic %.3g, peak %.12g N at %.6g m, broken at %.6g m\n",
              r.max_rel_err, r.peak, r.u_peak, r.u_break);
}

/* ---------------------------------------------------------------- mixed mode */

namespace {

struct MixedRun {
  double max_surface_err = 0.0;      // |(Fn/Sn_sof)^2 + (Fs/Ss_sof)^2 - 1| while D grows
  double max_elastic_ellipse = 0.0;  // (Fn/Sn)^2 + (Fs/Ss)^2 while D = 0
  double max_ratio_dev = 0.0;        // max |(Sn_sof/Ss_sof) / (Sn/Ss) - 1|
  double max_equiv_err = 0.0;        // similar case: |D - D^n(u_e^n * sqrt((un/uen)^2 + (us/ues)^2))|
  double max_mix_err = 0.0;          // |mode_mix - atan2(us/us*, un/un*)| deg, computed independently
  int n_soft = 0, n_broke = 0;
  bool all_finite = true, monotone_D = true;
};

// proportional tension-shear path: un = lam cos(th) uen, us = lam sin(th) ues along (0, 1, 0)
MixedRun run_mixed(const SofteningBondParams &p, double theta_deg, double dlam, int max_steps = 2000000)
{
  const SofteningBondSection sec = section_of(p);
  MixedRun r;
  SofteningBondState s;
  init_state(p, sec, s);
  const double uen = sec.Sn / sec.kn, ues = sec.Ss / sec.ks, th = theta_deg * std::atan(1.0) / 45.0;
  const double cn = std::cos(th) * uen, cs = std::sin(th) * ues;
  const bool similar = std::fabs(sec.kn * p.ufn / sec.Sn - sec.ks * p.ufs / sec.Ss) < 1e-12 * sec.kn * p.ufn / sec.Sn;
  double Dprev = 0.0;
  for (int i = 1; i <= max_steps; i++) {
    const double un = i * dlam * cn, us = i * dlam * cs, us_old = (i - 1) * dlam * cs;
    SofteningBondOutcome o = update(p, sec, s, {un, {0.0, us - us_old, 0.0}}, kDtol);
    r.all_finite = r.all_finite && finite(o, s);
    r.monotone_D = r.monotone_D && s.D >= Dprev && s.D < 1.0;
    Dprev = s.D;
    if (o.broke) { r.n_broke++; break; }
    const double Fn = o.fn, Fs = norm(o.fs);
    if (s.D == 0.0) {
      r.max_elastic_ellipse = std::max(r.max_elastic_ellipse, (Fn / sec.Sn) * (Fn / sec.Sn) + (Fs / sec.Ss) * (Fs / sec.Ss));
      continue;
    }
    r.n_soft++;
    // softened strengths from the reported D alone (independent of the cached u*)
    const double omD = 1.0 - s.D;
    const double un_s = pure_mode_ustar(uen, p.ufn, s.D), us_s = pure_mode_ustar(ues, p.ufs, s.D);
    const double Sn_sof = omD * sec.kn * un_s, Ss_sof = omD * sec.ks * us_s;
    const double g = (Fn / Sn_sof) * (Fn / Sn_sof) + (Fs / Ss_sof) * (Fs / Ss_sof) - 1.0;
    r.max_surface_err = std::max(r.max_surface_err, std::fabs(g));
    r.max_ratio_dev = std::max(r.max_ratio_dev, std::fabs((Sn_sof / Ss_sof) / (sec.Sn / sec.Ss) - 1.0));
    const double mix = std::atan2(norm(s.us) / us_s, un / un_s) * 45.0 / std::atan(1.0);
    r.max_mix_err = std::max(r.max_mix_err, std::fabs(o.mode_mix - mix));
    if (similar) {    // equal rho: u_k*(D) = u_e^k phi(D), so f = 0 <=> phi = elliptic norm
      const double ueq = uen * std::hypot(un / uen, norm(s.us) / ues);
      r.max_equiv_err = std::max(r.max_equiv_err, std::fabs(s.D - pure_mode_damage(uen, p.ufn, ueq)));
    }
  }
  return r;
}

}    // namespace

// Every softening state lies on the current ellipse (F_n/S_n,sof(D))^2 + (F_s/S_s,sof(D))^2 = 1
// within 1e-9; elastic states lie inside the initial ellipse (<= 1 + 1e-12).  Study set
// (k_n u_f^n/S_n = k_s u_f^s/S_s = 2): S_n,sof/S_s,sof = S_n/S_s within 1e-9 (similar ellipses),
// and D equals the closed-form equivalent-displacement damage within 1e-12.
TEST(SofteningLaw, TensionShearOnYieldSurfaceSimilar)
{
  const SofteningBondParams p = study();
  for (double th : {10.0, 30.0, 45.0, 60.0, 80.0}) {
    MixedRun r = run_mixed(p, th, 2e-3);
    EXPECT_GT(r.n_soft, 100) << th;
    EXPECT_EQ(r.n_broke, 1) << th;
    EXPECT_TRUE(r.all_finite && r.monotone_D) << th;
    EXPECT_LE(r.max_surface_err, 1e-9) << th;
    EXPECT_LE(r.max_elastic_ellipse, 1.0 + 1e-12) << th;
    EXPECT_GT(r.max_elastic_ellipse, 1.0 - 2 * 2e-3 * 1.01) << th;    // onset at the ellipse, not inside it
    EXPECT_LE(r.max_ratio_dev, 1e-9) << th;
    EXPECT_LE(r.max_equiv_err, 1e-12) << th;
    EXPECT_LE(r.max_mix_err, 1e-9) << th;
    std::printf("[measured] tension-shear similar, theta %4.1f deg: surface err %.3g, ratio dev %.3g, "
                "equiv-displacement D err %.3g, %d softening steps\n",
                th, r.max_surface_err, r.max_ratio_dev, r.max_equiv_err, r.n_soft);
  }
}

// k_n u_f^n/S_n = 2 but k_s u_f^s/S_s = 6 (u_f^s = 3 um): still on the current ellipse within 1e-9,
// but S_n,sof/S_s,sof drifts away from S_n/S_s as D grows (> 10 %): the ellipses are not similar.
TEST(SofteningLaw, TensionShearOnYieldSurfaceNotSimilar)
{
  SofteningBondParams p = study();
  const SofteningBondSection sec = section_of(p);
  p.ufs = 3e-6;
  for (double th : {10.0, 30.0, 45.0, 60.0, 80.0}) {
    MixedRun r = run_mixed(p, th, 2e-3);
    EXPECT_GT(r.n_soft, 100) << th;
    EXPECT_EQ(r.n_broke, 1) << th;
    EXPECT_TRUE(r.all_finite && r.monotone_D) << th;
    EXPECT_LE(r.max_surface_err, 1e-9) << th;
    EXPECT_LE(r.max_elastic_ellipse, 1.0 + 1e-12) << th;
    EXPECT_GT(r.max_ratio_dev, 0.1) << th;
    EXPECT_LE(r.max_mix_err, 1e-9) << th;
    std::printf("[measured] tension-shear not similar, theta %4.1f deg: surface err %.3g, max ratio change %.3g\n",
                th, r.max_surface_err, r.max_ratio_dev);
  }
  // the ratio at a given D is the closed form k_n u_n*(D) / (k_s u_s*(D)), e.g. D = 0.9:
  const double D = 0.9;
  const double ratio = sec.kn * pure_mode_ustar(5e-7, p.ufn, D) / (sec.ks * pure_mode_ustar(5e-7, p.ufs, D));
  EXPECT_LT(ratio, 0.8 * sec.Sn / sec.Ss);    // shear strength decays more slowly than normal
}

// The rule is the ellipse, not the box max(D^n, D^s): a state inside the box but outside
// the ellipse damages; one inside the ellipse does not.
TEST(SofteningLaw, EllipseNotBox)
{
  const SofteningBondParams p = study();
  const SofteningBondSection sec = section_of(p);
  const double ue = 5e-7;
  SofteningBondState s;
  init_state(p, sec, s);
  update(p, sec, s, {0.7 * ue, {0.7 * ue, 0.0, 0.0}}, kDtol);    // 0.49 + 0.49 = 0.98 < 1
  EXPECT_EQ(s.D, 0.0);
  EXPECT_EQ(s.status, SOFT_INTACT);
  SofteningBondOutcome o = update(p, sec, s, {0.8 * ue, {0.1 * ue, 0.0, 0.0}}, kDtol);    // 0.64 + 0.64 > 1
  EXPECT_GT(s.D, 0.0);
  EXPECT_EQ(o.started_softening, 1);
  EXPECT_EQ(s.status, SOFT_SOFTENING);
  // both components below their pure-mode elastic limits, yet damaged
  EXPECT_LT(o.fn, sec.Sn);
  EXPECT_LT(norm(o.fs), sec.Ss);
  EXPECT_NEAR(o.mode_mix, 45.0, 1e-9);
}

/* ---------------------------------------------------------------- compression */

// Compression alone: linear, no damage, never broken.
TEST(SofteningLaw, CompressionLinearNoDamage)
{
  const SofteningBondParams p = study();
  const SofteningBondSection sec = section_of(p);
  SofteningBondState s;
  init_state(p, sec, s);
  for (int i = 1; i <= 1000; i++) {
    const double un = -i * 1e-8;    // to -20 u_e
    SofteningBondOutcome o = update(p, sec, s, {un, {0, 0, 0}}, kDtol);
    EXPECT_DOUBLE_EQ(o.fn, sec.kn * un);
    EXPECT_EQ(s.D, 0.0);
    EXPECT_EQ(o.broke, 0);
  }
}

namespace {

// Invariants checked on every step of a compression-shear path (rule 4):
//   |ff| <= mu <-F_n>;  |F_s| <= S'_s = mu <-F_n> + S_s,sof(D), S_s,sof = (1-D) k_s u_s*(D) from the
//   stored damage alone (both within 1e-12 relative);  D non-decreasing and < 1;  dissipated energy non-decreasing (increments
//   >= -1e-12 |work|, i.e. rounding);  never broken while compressed.
struct CompTracker {
  const SofteningBondParams &p;
  const SofteningBondSection sec;
  SofteningBondState s;
  SofteningBondOutcome o{};
  double Dprev = 0.0, diss_prev = 0.0;
  double min_ddiss = 0.0;          // most negative dissipation increment / max(|work|)
  double max_ff_excess = 0.0;      // max (|ff| - cap) / cap
  double max_surf_excess = 0.0;    // max (|fs| - S'_s) / S'_s
  int nbroke = 0, nbroke_compressed = 0, nstarted = 0;
  bool ok = true;
  explicit CompTracker(const SofteningBondParams &p_) : p(p_), sec(section_of(p_)) { init_state(p, sec, s); }
  const SofteningBondOutcome &step(double un, double d0, double d1, double d2, double dtol = kDtol)
  {
    o = update(p, sec, s, {un, {d0, d1, d2}}, dtol);
    ok = ok && finite(o, s) && s.D >= Dprev && s.D < 1.0;
    Dprev = s.D;
    nbroke += o.broke;
    nstarted += o.started_softening;
    if (o.broke && un < 0.0) nbroke_compressed++;
    if (o.broke) return o;
    const double cap = p.mu * std::max(-o.fn, 0.0), ffa = norm(s.ff), fsa = norm(o.fs);
    if (cap > 0.0) max_ff_excess = std::max(max_ff_excess, (ffa - cap) / cap);
    else ok = ok && ffa == 0.0;
    // from the stored damage alone (1-D = omD, L = -ln omD: exact as D -> 1), not from the cached u*
    const double Ssp = cap + s.omD * sec.ks * pure_mode_ustar_L(sec.Ss / sec.ks, p.ufs, -std::log(s.omD));
    max_surf_excess = std::max(max_surf_excess, (fsa - Ssp) / Ssp);
    min_ddiss = std::min(min_ddiss, (o.energy_released - diss_prev) / std::max(std::fabs(s.work), 1e-300));
    diss_prev = o.energy_released;
    return o;
  }
  void expect_invariants(const char *what) const
  {
    EXPECT_TRUE(ok) << what;
    EXPECT_EQ(nbroke_compressed, 0) << what;
    EXPECT_LE(max_ff_excess, 1e-12) << what;
    EXPECT_LE(max_surf_excess, 1e-12) << what;
    EXPECT_GE(min_ddiss, -1e-12) << what;
  }
};

}    // namespace

// Constant compression N = 200 N (u_n = -N/k_n), shear at constant rate to 20 um (40 u_f), study set:
//   |F_s| = k_s |us| (D = 0) up to |us| = u_e^s + mu N/k_s = 0.6 um, peak S_s + mu N = 600 N (1e-9);
//   beyond, |F_s| = mu N + S_s exp(-(|us| - mu N/k_s - u_e^s)/(u_f^s - u_e^s)) (slip p = |us| - mu N/k_s)
//   within 1e-9 relative on every step; ends at mu N = 100 N (1e-6), D < 1, never broken.
TEST(SofteningLaw, CompressionShearPeakAndEndsSliding)
{
  const SofteningBondParams p = study();
  const SofteningBondSection sec = section_of(p);
  const double N = 200.0, un = -N / sec.kn, h = 1e-9, muN = p.mu * N, u0 = muN / sec.ks;
  const double dir[3] = {0.0, 0.6, -0.8};
  CompTracker t(p);
  double peak = 0.0, u_peak = 0.0, max_curve = 0.0, max_elastic = 0.0, u_first_damage = -1.0;
  double diss10 = 0.0;
  for (int i = 1; i <= 20000; i++) {
    const SofteningBondOutcome &o = t.step(un, h * dir[0], h * dir[1], h * dir[2]);
    ASSERT_EQ(o.broke, 0);
    if (i == 10000) diss10 = o.energy_released;
    EXPECT_NEAR(o.fn, -N, 1e-12 * N);
    const double u = norm(t.s.us), F = norm(o.fs);
    if (F > peak) { peak = F; u_peak = u; }
    if (t.s.D == 0.0) max_elastic = std::max(max_elastic, std::fabs(F - sec.ks * u) / (sec.ks * u));
    else if (u_first_damage < 0.0) u_first_damage = u;
    const double Fa = u <= u0 ? sec.ks * u : muN + curve(sec.ks, sec.Ss, p.ufs, u - u0);
    max_curve = std::max(max_curve, std::fabs(F - Fa) / Fa);
    EXPECT_LT(dot(o.fs, dir), 0.0);    // opposes the sliding
  }
  const SofteningBondOutcome o = t.o;
  SofteningBondState &s = t.s;
  const double fs_end = norm(o.fs);
  t.expect_invariants("forward");
  EXPECT_EQ(t.nstarted, 1);
  EXPECT_EQ(s.status, SOFT_SOFTENING);
  EXPECT_LT(s.D, 1.0);
  EXPECT_NEAR(peak, sec.Ss + muN, 1e-9 * (sec.Ss + muN));    // S'_s at D = 0
  EXPECT_NEAR(u_peak, sec.Ss / sec.ks + u0, 1.01 * h);
  EXPECT_GT(u_first_damage, sec.Ss / sec.ks + u0 - 1e-3 * h);
  EXPECT_LE(max_elastic, 1e-12);                        // elastic stiffness k_s before damage
  EXPECT_LE(max_curve, 1e-9);
  EXPECT_NEAR(fs_end, muN, 1e-6 * muN);
  EXPECT_NEAR(norm(s.ff), muN, 1e-12 * muN);            // the friction is sliding
  // sliding from 10 to 20 um dissipates mu N * 10 um = 1e-3 J (the cohesive branch is spent by then)
  const double slide = o.energy_released - diss10;
  EXPECT_NEAR(slide, 1e-3, 1e-6 * 1e-3);
  std::printf("[measured] compression-shear N = 200 N: peak %.15g N (S_s + mu N = 600, rel err %.3g) at |us| = "
              "%.6g m, max rel err vs k_s u / mu N + S_s exp(-x) %.3g, elastic err %.3g\n",
              peak, std::fabs(peak - 600.0) / 600.0, u_peak, max_curve, max_elastic);
  std::printf("[measured] compression-shear: |Fs| end = %.12g N (rel err %.3g), 1-D = %.3g, sliding 10->20 um "
              "dissipated %.10g J (rel err %.3g), min dissipation increment %.3g |W|, max surface excess %.3g\n",
              fs_end, std::fabs(fs_end - muN) / muN, 1.0 - s.D, slide, std::fabs(slide - 1e-3) / 1e-3, t.min_ddiss,
              t.max_surf_excess);
  // reversing the shear by 0.05 um: the slider sticks, stiffness k_s, |ff| 100 -> 50 N; nothing is
  // dissipated (the work is recovered from the stored 0.5 D |ff|^2 / k_s)
  const double diss_before = o.energy_released;
  double max_rev = 0.0, max_stiff = 0.0, fprev = dot(o.fs, dir);
  for (int i = 1; i <= 50; i++) {
    const SofteningBondOutcome &o2 = t.step(un, -h * dir[0], -h * dir[1], -h * dir[2]);
    max_rev = std::max(max_rev, std::fabs(o2.energy_released - diss_before) / diss_before);
    const double f = dot(o2.fs, dir);
    max_stiff = std::max(max_stiff, std::fabs((f - fprev) / (sec.ks * h) - 1.0));
    fprev = f;
  }
  EXPECT_NEAR(norm(s.ff), 50.0, 1e-6 * 50);
  EXPECT_LE(max_rev, 1e-9);
  EXPECT_LE(max_stiff, 1e-6);
  t.expect_invariants("reverse");
  std::printf("[measured] compression-shear reverse-stick: dissipation drift %.3g, stiffness rel err %.3g\n", max_rev,
              max_stiff);
  // release the compression: breaks on the first step it is not compressed
  SofteningBondOutcome o3 = update(p, sec, s, {0.5 * un, {0, 0, 0}}, kDtol);    // half the compression: still compressed
  EXPECT_EQ(o3.broke, 0);
  EXPECT_LE(norm(s.ff), 50.0 * (1 + 1e-12));          // cap follows the normal force
  o3 = update(p, sec, s, {1e-9, {0, 0, 0}}, kDtol);
  EXPECT_EQ(o3.broke, 1);
  EXPECT_EQ(o3.fn, 0.0);
  EXPECT_EQ(norm(o3.fs), 0.0);
  EXPECT_EQ(s.status, SOFT_BROKEN);
  // a broken bond is inert if called again
  o3 = update(p, sec, s, {2e-9, {1e-9, 0, 0}}, kDtol);
  EXPECT_EQ(o3.fn, 0.0);
  EXPECT_EQ(o3.broke, 0);
}

// Shear reversals under a constant N = 200 N: forward to 1 um (softening), back to -2 um, forward to 3 um,
// back to -12 um.  On each reversal the slider first sticks for 2 mu N / k_s = 0.2 um with stiffness k_s
// (1e-6) and D unchanged (1-D within 1e-12 relative: rounding of p on the surface); damage resumes only
// once the slip |p| exceeds u_s*(D) on the other side.  Invariants of
// CompTracker on every step; ends sliding at mu N, D < 1.
TEST(SofteningLaw, CompressionShearReversal)
{
  const SofteningBondParams p = study();
  const SofteningBondSection sec = section_of(p);
  const double N = 200.0, un = -N / sec.kn, h = 1e-9, muN = p.mu * N, u0 = muN / sec.ks;
  CompTracker t(p);
  double x = 0.0;    // us along x
  int dirn = 1;
  double max_stick_stiff = 0.0, max_stick_dD = 0.0;
  int n_reversal_checked = 0;
  bool damage_before_ustar = false;
  for (double target : {1.0e-6, -2.0e-6, 3.0e-6, -12.0e-6}) {
    const int sgn = target > x ? 1 : -1;
    const double omD_rev = t.s.omD, ustar_rev = t.s.ustar_s;
    const bool reversal = sgn != dirn;
    dirn = sgn;
    double fprev = t.o.fs[0];
    int k = 0;
    while (sgn * (target - x) > 0.5 * h) {
      x += sgn * h;
      k++;
      const SofteningBondOutcome &o = t.step(un, sgn * h, 0.0, 0.0);
      ASSERT_EQ(o.broke, 0);
      const double slip = t.s.us[0] + t.s.ff[0] / sec.ks;
      if (reversal && k <= 199) {    // stick: |ff| goes from C to -C over 2 u0 = 200 steps
        max_stick_stiff = std::max(max_stick_stiff, std::fabs((fprev - o.fs[0]) / (sgn * sec.ks * h) - 1.0));
        max_stick_dD = std::max(max_stick_dD, (omD_rev - t.s.omD) / omD_rev);
      }
      if (reversal && std::fabs(slip) < ustar_rev * (1 - 1e-9) && (omD_rev - t.s.omD) > 1e-12 * omD_rev)
        damage_before_ustar = true;
      fprev = o.fs[0];
    }
    if (reversal) n_reversal_checked++;
    EXPECT_LT(t.o.fs[0] * sgn, 0.0) << target;    // opposes the motion at the end of each leg
  }
  t.expect_invariants("reversal");
  EXPECT_EQ(n_reversal_checked, 3);
  EXPECT_LE(max_stick_stiff, 1e-6);
  EXPECT_LE(max_stick_dD, 1e-12);    // rounding of p = us + ff/k_s on the surface only
  EXPECT_FALSE(damage_before_ustar);
  EXPECT_LT(t.s.D, 1.0);
  EXPECT_NEAR(norm(t.o.fs), muN, 1e-6 * muN);
  EXPECT_GT(t.o.energy_released, 0.0);
  std::printf("[measured] compression-shear reversals: stick stiffness rel err %.3g, min dissipation increment "
              "%.3g |W|, max |ff| excess %.3g, max surface excess %.3g, |Fs| end %.12g N, 1-D = %.3g\n",
              max_stick_stiff, t.min_ddiss, t.max_ff_excess, t.max_surf_excess, norm(t.o.fs), 1.0 - t.s.D);
  (void)u0;
}

// N changing while sliding (study set): 200 N to 1 um, ramp to 400 N over 0.5 um, sudden drop to
// 50 N (|ff| returned onto 25 N, the slip jumps, damage grows: |F_s| = 25 N + S_s,sof(D) within 1e-9),
// ramp to 300 N over 1 um, hold to 12 um, shear back 1 um while N ramps down to 100 N, hold
// (sliding back) for 3 um.  Invariants on every step; at the end of each hold |F_s| = mu N (1e-6).
// Then N -> 0 (u_n = 0 exactly) breaks it (1-D < dtol).
TEST(SofteningLaw, CompressionShearVaryingN)
{
  const SofteningBondParams p = study();
  const SofteningBondSection sec = section_of(p);
  const double h = 1e-9;
  CompTracker t(p);
  auto unof = [&](double N) { return -N / sec.kn; };
  auto run = [&](int n, double N0, double N1, int sgn) {
    for (int i = 1; i <= n; i++) {
      const double N = N0 + (N1 - N0) * i / n;
      const SofteningBondOutcome &o = t.step(unof(N), sgn * 0.6 * h, sgn * 0.8 * h, 0.0);
      if (o.broke) return false;
    }
    return true;
  };
  ASSERT_TRUE(run(1000, 200, 200, 1));
  ASSERT_TRUE(run(500, 200, 400, 1));
  ASSERT_TRUE(run(1, 400, 50, 1));
  const double f_after_drop = norm(t.o.fs), ff_after_drop = norm(t.s.ff);
  const double Ssof_after_drop = t.s.omD * sec.ks * pure_mode_ustar(sec.Ss / sec.ks, p.ufs, t.s.D);
  ASSERT_TRUE(run(1000, 50, 300, 1));
  ASSERT_TRUE(run(9499, 300, 300, 1));
  const double f_hold300 = norm(t.o.fs);
  ASSERT_TRUE(run(1000, 300, 100, -1));
  ASSERT_TRUE(run(3000, 100, 100, -1));
  const double f_hold100 = norm(t.o.fs);
  t.expect_invariants("varying N");
  EXPECT_NEAR(ff_after_drop, 25.0, 1e-12 * 25.0);    // |ff| returned onto mu * 50 N
  // the slip jumps by (200 - 25) N / k_s: damage grows, the state is on S'_s = mu 50 N + S_s,sof(D)
  EXPECT_NEAR(f_after_drop, 25.0 + Ssof_after_drop, 1e-9 * f_after_drop);
  EXPECT_NEAR(f_hold300, 150.0, 1e-6 * 150.0);
  EXPECT_NEAR(f_hold100, 50.0, 1e-6 * 50.0);
  EXPECT_LT(t.s.D, 1.0);
  EXPECT_EQ(t.nbroke, 0);
  std::printf("[measured] compression-shear varying N: |Fs| at 300 N hold %.12g N, at 100 N hold (reversed) "
              "%.12g N, min dissipation increment %.3g |W|, max |ff| excess %.3g, max surface excess %.3g\n",
              f_hold300, f_hold100, t.min_ddiss, t.max_ff_excess, t.max_surf_excess);
  const SofteningBondOutcome &o = t.step(0.0, 0.0, 0.0, 0.0);
  EXPECT_EQ(o.broke, 1);
}

// The order of loading does not move the peak: shear to 0.8 u_e^s without compression (elastic, no
// friction), then apply N = 200 N at fixed us, then shear on: the slider sticks until mu N is mobilised,
// so |F_s| = k_s |us| up to S_s + mu N = 600 N (1e-9), D = 0 until then.
TEST(SofteningLaw, CompressionAfterShearSamePeak)
{
  const SofteningBondParams p = study();
  const SofteningBondSection sec = section_of(p);
  const double N = 200.0, h = 1e-9;
  CompTracker t(p);
  for (int i = 1; i <= 400; i++) t.step(0.0, h, 0.0, 0.0);
  EXPECT_EQ(t.s.D, 0.0);
  for (int i = 1; i <= 10; i++) t.step(-N / sec.kn * i / 10, 0.0, 0.0, 0.0);
  EXPECT_EQ(norm(t.s.ff), 0.0);
  EXPECT_NEAR(t.o.fs[0], -sec.ks * 400 * h, 1e-12 * sec.ks * 400 * h);
  double peak = 0.0, max_elastic = 0.0;
  for (int i = 1; i <= 2000; i++) {
    const SofteningBondOutcome &o = t.step(-N / sec.kn, h, 0.0, 0.0);
    peak = std::max(peak, norm(o.fs));
    if (t.s.D == 0.0) max_elastic = std::max(max_elastic, std::fabs(norm(o.fs) / (sec.ks * t.s.us[0]) - 1.0));
    else EXPECT_GT(t.s.us[0], 6e-7 - 1e-3 * h);
  }
  t.expect_invariants("compression after shear");
  EXPECT_NEAR(peak, sec.Ss + p.mu * N, 1e-9 * (sec.Ss + p.mu * N));
  EXPECT_LE(max_elastic, 1e-12);
  std::printf("[measured] compression applied after 0.8 u_e shear: peak %.15g N (rel err %.3g)\n", peak,
              std::fabs(peak - 600.0) / 600.0);
}

// One step from tension (damaged) straight into compression and back: the work of rule 7 splits at
// u_n = 0 (the normal force is 0 there on both branches), so no energy is created or lost on the kink:
// dissipated unchanged within 1e-12 relative, D unchanged.
TEST(SofteningLaw, NormalKinkStepConservesEnergy)
{
  const SofteningBondParams p = study();
  const SofteningBondSection sec = section_of(p);
  SofteningBondState s;
  init_state(p, sec, s);
  SofteningBondOutcome o{};
  for (int i = 1; i <= 800; i++) o = update(p, sec, s, {i * 1e-9, {0, 0, 0}}, kDtol);
  const double D1 = s.D, diss1 = o.energy_released;
  ASSERT_GT(D1, 0.3);
  double max_drift = 0.0;
  for (double un : {-3e-7, 5e-7, -1e-7, 2e-7, 0.0, 8e-7}) {
    o = update(p, sec, s, {un, {0, 0, 0}}, kDtol);
    EXPECT_EQ(s.D, D1);
    max_drift = std::max(max_drift, std::fabs(o.energy_released - diss1) / diss1);
  }
  EXPECT_LE(max_drift, 1e-12);
  std::printf("[measured] one-step tension/compression jumps: dissipation drift %.3g\n", max_drift);
}

/* ---------------------------------------------------------------- energy */

// Work until broken vs the analytic area A = S u_e/2 + S (u_f - u_e) (pure mode, increments h).
// Error budget (derived):
//   tail not integrated beyond the break at u_b:  A - A(u_b) = (u_f - u_e) F(u_b) <= (u_f - u_e) dtol k u_b
//     (F(u_b) = (1-D) k u_b and 1-D < dtol at the break);
//   trapezoid, step containing the peak kink (slope jump k + S/(u_f-u_e)):  <= h^2/8 (k + S/(u_f-u_e));
//   trapezoid on the exponential branch: <= h^2/12 max|F''| (u_b-u_e) ... <= h^2/12 S/(u_f-u_e)
//     (sum of h^3/12 F'' telescopes to h^2/12 (F'(u_b) - F'(u_e+)));  linear branch: exact.
// So |W - A| <= (u_f-u_e) dtol k u_b + h^2 (k/8 + 5 S/(24 (u_f-u_e))), and the discretisation
// error |W - A(u_b)| must fall ~100x per 10x smaller h (second order), checked as >= 30x.
TEST(SofteningLaw, EnergyModeIAndIIConverges)
{
  const SofteningBondParams p = study();
  const SofteningBondSection sec = section_of(p);
  for (int mode = 0; mode < 2; mode++) {
    const double k = mode == 0 ? sec.kn : sec.ks, S = mode == 0 ? sec.Sn : sec.Ss, uf = mode == 0 ? p.ufn : p.ufs;
    const double ue = S / k, A = S * ue / 2 + S * (uf - ue);
    double prev_disc = -1.0, prev_tot = -1.0;
    for (double N : {50.37, 500.37, 5000.37}) {
      const double h = ue / N;
      PureRun r = run_pure(p, mode, h);
      ASSERT_EQ(r.n_broke, 1);
      const double ub = r.u_break, tail = (uf - ue) * S * std::exp(-(ub - ue) / (uf - ue));
      const double disc_bound = h * h * (k / 8 + 5 * S / (24 * (uf - ue))) + 1e-13 * A;    // + rounding
      const double bound = (uf - ue) * r.dtol * k * ub + disc_bound;
      const double err = std::fabs(r.work - A), disc = std::fabs(r.work - (A - tail));
      EXPECT_LE(tail, (uf - ue) * r.dtol * k * ub);
      EXPECT_LE(err, bound) << "mode " << mode << " h " << h;
      EXPECT_LE(disc, disc_bound) << "mode " << mode << " h " << h;
      if (prev_disc > 0) {
        EXPECT_LE(disc, prev_disc / 30) << "mode " << mode << " h " << h;
        EXPECT_LE(err, prev_tot) << "mode " << mode << " h " << h;
      }
      EXPECT_DOUBLE_EQ(r.diss_at_break, r.work);
      std::printf("[measured] energy mode %s, h = ue/%.2f: W = %.10g J, A = %.10g J, |W-A|/A = %.3g "
                  "(bound %.3g), discretisation |W-A(u_b)|/A = %.3g (bound %.3g)\n",
                  mode == 0 ? "I " : "II", N, r.work, A, err / A, bound / A, disc / A, disc_bound / A);
      prev_disc = disc;
      prev_tot = err;
    }
    // the dtol tail: a tighter tolerance shrinks the remaining error
    const double h = ue / 5000.37;
    PureRun r = run_pure(p, mode, h, 1e-10);
    const double err = std::fabs(r.work - A);
    ASSERT_EQ(r.dtol, 1e-10);
    EXPECT_LE(err, (uf - ue) * r.dtol * k * r.u_break + h * h * (k / 8 + 5 * S / (24 * (uf - ue))) + 1e-13 * A);
    EXPECT_LT(err, prev_tot / 10);
    std::printf("[measured] energy mode %s, h = ue/5000.37, dtol 1e-10: |W-A|/A = %.3g\n", mode == 0 ? "I " : "II",
                err / A);
  }
}

/* ---------------------------------------------------------------- unload-reload */

// Load to 1 um (D > 0), unload through zero into compression (-0.2 um), reload to 1.5 um:
// D bitwise unchanged while unloading/reloading below 1 um, force on the secant (1-D) k_n u
// (tension) / k_n u (compression) within 1e-12, dissipated energy constant within 1e-9 relative;
// beyond 1 um back on the analytic curve within 1e-9 and damage grows again.
TEST(SofteningLaw, UnloadReloadSecant)
{
  const SofteningBondParams p = study();
  const SofteningBondSection sec = section_of(p);
  const double h = 1e-9;
  SofteningBondState s;
  init_state(p, sec, s);
  SofteningBondOutcome o{};
  for (int i = 1; i <= 1000; i++) o = update(p, sec, s, {i * h, {0, 0, 0}}, kDtol);
  const double D1 = s.D, diss1 = o.energy_released;
  ASSERT_GT(D1, 0.5);
  EXPECT_GT(diss1, 0.0);
  double max_secant = 0.0, max_diss = 0.0, max_curve = 0.0;
  auto check_secant = [&](int i) {
    o = update(p, sec, s, {i * h, {0, 0, 0}}, kDtol);
    EXPECT_EQ(s.D, D1) << i;
    const double u = i * h, Fe = u > 0 ? (1 - D1) * sec.kn * u : sec.kn * u;
    if (Fe != 0.0) max_secant = std::max(max_secant, std::fabs(o.fn - Fe) / std::fabs(Fe));
    else EXPECT_EQ(o.fn, 0.0);
    max_diss = std::max(max_diss, std::fabs(o.energy_released - diss1) / diss1);
  };
  for (int i = 999; i >= -200; i--) check_secant(i);
  for (int i = -199; i <= 1000; i++) check_secant(i);
  EXPECT_LE(max_secant, 1e-12);
  EXPECT_LE(max_diss, 1e-9);
  double Dprev = D1;
  for (int i = 1001; i <= 1500; i++) {
    o = update(p, sec, s, {i * h, {0, 0, 0}}, kDtol);
    EXPECT_GT(s.D, Dprev);
    Dprev = s.D;
    const double Fa = curve(sec.kn, sec.Sn, p.ufn, i * h);
    max_curve = std::max(max_curve, std::fabs(o.fn - Fa) / Fa);
  }
  EXPECT_LE(max_curve, 1e-9);
  std::printf("[measured] unload-reload: D = %.6f kept; secant err %.3g, dissipated drift %.3g, "
              "curve err after reload %.3g\n", D1, max_secant, max_diss, max_curve);
}

/* ---------------------------------------------------------------- limits */

// Brittle u_f = u_e (1 + 1e-6): no NaN/inf, D monotone, breaks (mode I, II, mixed), force never
// above the strength; compression-shear (N = 200 N) peaks at S_s + mu N and ends sliding at 100 N.
TEST(SofteningLaw, BrittleLimitStable)
{
  SofteningBondParams p = study();
  const SofteningBondSection sec = section_of(p);
  p.ufn = 5e-7 * (1 + 1e-6);
  p.ufs = 5e-7 * (1 + 1e-6);
  ASSERT_EQ(p.validate().message(), "");
  for (int mode = 0; mode < 2; mode++) {
    PureRun r = run_pure(p, mode, 1e-9, kDtol, 100000);
    EXPECT_TRUE(r.all_finite && r.monotone_D) << mode;
    EXPECT_EQ(r.n_broke, 1) << mode;
    EXPECT_LE(r.peak, (mode == 0 ? sec.Sn : sec.Ss) * (1 + 1e-9)) << mode;
    EXPECT_LE(r.u_break, 5e-7 + 2e-9) << mode;
  }
  for (double th : {20.0, 45.0, 70.0}) {
    MixedRun r = run_mixed(p, th, 1e-3, 100000);
    EXPECT_TRUE(r.all_finite && r.monotone_D) << th;
    EXPECT_EQ(r.n_broke, 1) << th;
  }
  // fine steps through the brittle branch (h = 1e-13 m): still on the curve and surface
  PureRun r = run_pure(p, 0, 1e-13, kDtol, 20000000);
  EXPECT_TRUE(r.all_finite && r.monotone_D);
  EXPECT_EQ(r.n_broke, 1);
  EXPECT_LE(r.max_rel_err, 1e-9);    // kernel and analytic curve see the same double u
  // compression-shear (N = 200 N): peak S_s + mu N, then at once mu N; invariants of CompTracker
  CompTracker t(p);
  double peak = 0.0;
  for (int i = 1; i <= 2000; i++) {
    const SofteningBondOutcome &o = t.step(-1e-7, 1e-9, 0, 0);
    peak = std::max(peak, norm(o.fs));
  }
  t.expect_invariants("brittle compression-shear");
  // never above S_s + mu N; below it only by the conditioning of the brittle branch: a rounding
  // du ~ 600 eps |us| of the accumulated us moves F by S_s du/(u_f - u_e) ~ 4e-5 N
  EXPECT_LE(peak, 600.0 * (1 + 1e-12));
  EXPECT_NEAR(peak, 600.0, 1e-7 * 600.0);
  EXPECT_NEAR(norm(t.o.fs), 100.0, 1e-6 * 100);
  EXPECT_LT(t.s.D, 1.0);
  EXPECT_EQ(t.s.status, SOFT_SOFTENING);
  std::printf("[measured] brittle: fine-step curve err %.3g, broken at %.10g m (u_e = 5e-7); compression-shear "
              "peak %.12g N, end %.12g N\n", r.max_rel_err, r.u_break, peak, norm(t.o.fs));
}

// Ductile u_f = 1000 u_e: finite throughout, on the analytic curve (1e-9), energy within its
// bound, mixed states on their surfaces (1e-9), eventually broken; compression-shear on its curve.
TEST(SofteningLaw, DuctileLimitStable)
{
  SofteningBondParams p = study();
  const SofteningBondSection sec = section_of(p);
  p.ufn = 1000 * 5e-7;
  p.ufs = 1000 * 5e-7;
  for (int mode = 0; mode < 2; mode++) {
    const double k = mode == 0 ? sec.kn : sec.ks, S = mode == 0 ? sec.Sn : sec.Ss, uf = mode == 0 ? p.ufn : p.ufs;
    const double ue = S / k, h = ue / 5.37, A = S * ue / 2 + S * (uf - ue);
    PureRun r = run_pure(p, mode, h);
    EXPECT_TRUE(r.all_finite && r.monotone_D) << mode;
    EXPECT_EQ(r.n_broke, 1) << mode;
    EXPECT_LE(r.max_rel_err, 1e-9) << mode;
    const double bound = (uf - ue) * r.dtol * k * r.u_break + h * h * (k / 8 + 5 * S / (24 * (uf - ue))) + 1e-12 * A;
    EXPECT_LE(std::fabs(r.work - A), bound) << mode;
    std::printf("[measured] ductile mode %s: curve err %.3g, |W-A|/A = %.3g (bound %.3g), broken at %.4g m\n",
                mode == 0 ? "I " : "II", r.max_rel_err, std::fabs(r.work - A) / A, bound / A, r.u_break);
  }
  for (double th : {20.0, 45.0, 70.0}) {
    MixedRun r = run_mixed(p, th, 0.1);
    EXPECT_TRUE(r.all_finite && r.monotone_D) << th;
    EXPECT_EQ(r.n_broke, 1) << th;
    EXPECT_LE(r.max_surface_err, 1e-9) << th;
  }
  // compression-shear (N = 200 N) in steps of 0.1 um to 1 cm = 20 u_f: |F_s| on k_s u / mu N + S_s exp(-x)
  // (1e-9), peak S_s + mu N (1e-9), ends at mu N (1e-6), D < 1
  CompTracker t(p);
  const double h = 1e-7, u0 = 1e-7;
  double peak = 0.0, max_curve = 0.0;
  for (int i = 1; i <= 100000; i++) {
    const SofteningBondOutcome &o = t.step(-200.0 / sec.kn, h, 0, 0);
    const double u = t.s.us[0], F = norm(o.fs), Fa = u <= u0 ? sec.ks * u : 100.0 + curve(sec.ks, sec.Ss, p.ufs, u - u0);
    peak = std::max(peak, F);
    max_curve = std::max(max_curve, std::fabs(F - Fa) / Fa);
  }
  t.expect_invariants("ductile compression-shear");
  EXPECT_NEAR(peak, 600.0, 1e-9 * 600.0);
  EXPECT_LE(max_curve, 1e-9);
  EXPECT_NEAR(norm(t.o.fs), 100.0, 1e-6 * 100);
  EXPECT_LT(t.s.D, 1.0);
  std::printf("[measured] ductile compression-shear: peak %.12g N, curve err %.3g, end %.12g N, 1-D = %.3g\n", peak,
              max_curve, norm(t.o.fs), 1.0 - t.s.D);
}

/* ---------------------------------------------------------------- fast paths vs reference */

namespace {

double rel(double x, double ref) { return std::fabs(x - ref) / std::max(std::fabs(ref), 1e-300); }

// a random set of per-contact values: u_e 1e-8..1e-5 m, rho = u_f/u_e per mode (independent),
// rho - 1 in [10^lo_rho, 10^3]
SofteningBondParams random_params(std::mt19937_64 &rng, double lo_rho = -2.0)
{
  std::uniform_real_distribution<double> U(0.0, 1.0);
  const double kn = std::pow(10.0, 8 + 3 * U(rng)), ks = kn * std::pow(10.0, -1 + 1.5 * U(rng));
  const double uen = std::pow(10.0, -8 + 3 * U(rng)), ues = uen * std::pow(10.0, -1 + 2 * U(rng));
  const double rhon = 1.0 + std::pow(10.0, lo_rho + (3 - lo_rho) * U(rng));
  const double rhos = 1.0 + std::pow(10.0, lo_rho + (3 - lo_rho) * U(rng));
  return {SOFT_STIFFNESS, kn, ks, kn * uen, ks * ues, rhon * uen, rhos * ues, 0.5 * U(rng)};
}

// ground truth of rule (3) in long double, by Newton from a double solution L0 (u* likewise):
// the root L and its condition number K = (A+1)(B+1) / ((1-q)(B+1) + q(A+1)), A = u_n*/(u_f^n-u_e^n),
// B = u_s*/(u_f^s-u_e^s), 1-q = (a/u_n*)^2, q = (b/u_s*)^2: a relative error e of f moves L by ~ e K / 2,
// so that eps K is what any double solver can reach
long double L_of_ld(long double ue, long double uf, long double u) { return (u - ue) / (uf - ue) + std::log(u / ue); }
long double ustar_ld(long double ue, long double uf, long double L)
{
  long double u = pure_mode_ustar_L((double) ue, (double) uf, (double) L);
  for (int i = 0; i < 4; i++) u -= (L_of_ld(ue, uf, u) - L) / (1.0L / (uf - ue) + 1.0L / u);
  return u;
}
long double solve_ld(const SofteningBondSection &g, const SofteningBondParams &p, double a, double b, double L0,
                     double &K)
{
  const long double uen = (long double) g.Sn / g.kn, ues = (long double) g.Ss / g.ks;
  const long double dn = p.ufn - uen, ds = p.ufs - ues;
  long double L = L0, un = 0, us = 0;
  for (int i = 0; i < 5; i++) {
    un = ustar_ld(uen, p.ufn, L);
    us = ustar_ld(ues, p.ufs, L);
    const long double qa = (a / un) * (a / un), qb = (b / us) * (b / us);
    const long double G = qa + qb - 1.0L, dG = -2.0L * (qa / (un / dn + 1.0L) + qb / (us / ds + 1.0L));
    L -= G / dG;
  }
  const double A = (double) (un / dn), B = (double) (us / ds), q = (double) ((b / us) * (b / us));
  K = (A + 1) * (B + 1) / ((1 - q) * (B + 1) + q * (A + 1));
  return L;
}

// one random state before a softening step: L_old (0 in 10 %, else 1e-6 .. 27.6 = -ln 1e-12),
// its u*, and a load (a, b) beyond the ellipse by a factor 1+1e-8 .. 3 in a direction th
// (pure modes I and II and nearly pure mode I, th < 1e-9, in 5 % each)
struct RandomStep {
  double L_old, un_o, us_o, th, a, b;
  RandomStep(std::mt19937_64 &rng, const SofteningBondParams &p, const SofteningBondSection &g)
  {
    std::uniform_real_distribution<double> U(0.0, 1.0);
    L_old = U(rng) < 0.1 ? 0.0 : std::pow(10.0, -6 + 7.44 * U(rng));
    un_o = pure_mode_ustar_L(g.Sn / g.kn, p.ufn, L_old);
    us_o = pure_mode_ustar_L(g.Ss / g.ks, p.ufs, L_old);
    const double c = U(rng), qd = 2 * std::atan(1.0);
    th = c < 0.05 ? 0.0 : c < 0.1 ? qd : c < 0.15 ? 1e-9 * U(rng) : qd * U(rng);
    const double f = 1.0 + std::pow(10.0, -8 + 8.3 * U(rng));
    a = f * un_o * std::cos(th);
    b = th == 0.0 ? 0.0 : f * us_o * std::sin(th);
  }
};

}    // namespace

// softening_solve_warm (from the u* of L_old, as update() calls it) equals the cold
// softening_solve_L and the reference solver softening_solve_L_reference to round-off, over
// random parameter sets (rho - 1 of each mode 1e-4 .. 1e3), damage levels and load
// directions, pure and nearly pure modes included: u_n*, u_s* within 1e-12 relative (sets
// with rho - 1 >= 1e-2), L within 1e-13 L + 16 eps K of a long-double solution, K the
// condition number of the root (the reference solver: up to ~200 eps K; near the onset,
// and for brittle sets, L is known to ~1e-16 absolute / (rho - 1) only).  The new u* lie on
// the ellipse through (a, b) (1e-12) unless L is capped.
TEST(SofteningLaw, WarmSolveEqualsColdAndReference)
{
  std::mt19937_64 rng(20261215);
  const double Lmax = -std::log(kMinFreeFraction), eps = std::numeric_limits<double>::epsilon();
  double max_u = 0.0, max_cold = 0.0, max_surf = 0.0, max_new = 0.0, max_ref = 0.0, max_rel = 0.0;
  int n_pure = 0, n_cap = 0, n = 0;
  for (int k = 0; k < 24000; k++) {
    const bool brittle = k >= 20000;
    const SofteningBondParams p = random_params(rng, brittle ? -4.0 : -2.0);
    const SofteningBondSection g = section_of(p);
    const RandomStep r(rng, p, g);
    n_pure += r.a == 0.0 || r.b == 0.0;
    double unr, usr;
    const double Lr = softening_solve_L_reference(p, g, r.a, r.b, r.L_old, unr, usr);
    double L = r.L_old, un = r.un_o, us = r.us_o;
    ASSERT_TRUE(softening_solve_warm(p, g, r.a, r.b, L, un, us)) << k;
    double unc, usc;
    const double Lc = softening_solve_L(p, g, r.a, r.b, r.L_old, unc, usc);
    max_cold = std::max({max_cold, rel(unc, un), rel(usc, us), rel(Lc, L)});
    EXPECT_LE(rel(unc, un), 1e-12) << k;
    EXPECT_LE(rel(usc, us), 1e-12) << k;
    EXPECT_LE(rel(Lc, L), 1e-12) << k;
    if (!brittle) {
      max_u = std::max({max_u, rel(un, unr), rel(us, usr)});
      EXPECT_LE(rel(un, unr), 1e-12) << k << " th " << r.th << " L_old " << r.L_old;
      EXPECT_LE(rel(us, usr), 1e-12) << k << " th " << r.th << " L_old " << r.L_old;
    }
    if (L == Lmax || Lr == Lmax) { n_cap++; continue; }
    double K;
    const long double Le = solve_ld(g, p, r.a, r.b, Lr, K);
    const double en = (double) std::fabs(L - Le), er = (double) std::fabs(Lr - Le);
    max_new = std::max(max_new, en / (eps * K));
    max_ref = std::max(max_ref, er / (eps * K));
    max_rel = std::max(max_rel, rel(L, Lr));
    EXPECT_LE(en, 1e-13 * L + 16.0 * eps * K) << k << " L " << L << " ref " << Lr << " exact " << (double) Le;
    const double q = (r.a / un) * (r.a / un) + (r.b / us) * (r.b / us) - 1.0;
    max_surf = std::max(max_surf, std::fabs(q));
    EXPECT_LE(std::fabs(q), 1e-12) << k;
    n++;
  }
  std::printf("[measured] warm vs reference solve, 24000 random states (%d pure, %d capped): max rel diff u* %.3g; "
              "L: |err| / (eps K) warm %.3g, reference %.3g (max rel diff warm - ref %.3g); cold vs warm %.3g; "
              "|f| at the new u* %.3g\n", n_pure, n_cap, max_u, max_new, max_ref, max_rel, max_cold, max_surf);
}

// The warm-started pure-mode inverse equals the cold one within 1e-13 relative, from any
// hint below the root (and falls back to the cold start from a hint above it).
TEST(SofteningLaw, WarmInverseEqualsCold)
{
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> U(0.0, 1.0);
  double max_err = 0.0;
  for (int k = 0; k < 20000; k++) {
    const double ue = 1e-7, uf = ue * (1.0 + std::pow(10.0, -4 + 7 * U(rng)));
    const double L = std::pow(10.0, -8 + 9.5 * U(rng));
    const double cold = pure_mode_ustar_L(ue, uf, L);
    // hints: the u* of a smaller L (as in update()), or above the root
    const double Lh = U(rng) < 0.8 ? L * U(rng) : L * (1.0 + U(rng));
    const double warm = pure_mode_ustar_L(ue, uf, L, pure_mode_ustar_L(ue, uf, Lh));
    max_err = std::max(max_err, rel(warm, cold));
    EXPECT_LE(rel(warm, cold), 1e-13) << "rho " << uf / ue << " L " << L << " Lh " << Lh;
  }
  std::printf("[measured] warm vs cold inverse: max rel err %.3g\n", max_err);
}

namespace {

// update() along one path with the three option sets: default (reference outputs, warm solve),
// SOFT_OUT_EVENTS (the adapter's), SOFT_SOLVE_REFERENCE (the nested cold solve)
struct TriRun {
  const SofteningBondParams p;
  const SofteningBondSection g;
  SofteningBondState s0, s1, s2;
  double max_D = 0.0, max_u = 0.0, max_f = 0.0, max_w = 0.0;    // fast vs reference, relative
  int steps = 0, events = 0, n_soft = 0;
  bool events_bitwise = true, same_events = true;
  explicit TriRun(const SofteningBondParams &p_) : p(p_), g(section_of(p_))
  {
    init_state(p, g, s0);
    s1 = s0;
    s2 = s0;
  }
  bool step(double un, double d0, double d1, double d2)
  {
    if (s0.status == SOFT_BROKEN) return false;
    const SofteningBondIncrement inc{un, {d0, d1, d2}};
    const SofteningBondOutcome o0 = update(p, g, s0, inc, kDtol);
    const SofteningBondOutcome o1 = update(p, g, s1, inc, kDtol, SOFT_OUT_EVENTS);
    const SofteningBondOutcome o2 = update(p, g, s2, inc, kDtol, SOFT_SOLVE_REFERENCE);
    steps++;
    // SOFT_OUT_EVENTS: bitwise the same state and forces; mix and energy on events
    bool bit = std::memcmp(&s0, &s1, sizeof s0) == 0 && o0.fn == o1.fn && o0.broke == o1.broke &&
               o0.started_softening == o1.started_softening && o0.removed == o1.removed && o0.mode == o1.mode;
    for (int d = 0; d < 3; d++) bit = bit && o0.fs[d] == o1.fs[d];
    if (o0.started_softening || o0.broke) {
      events++;
      bit = bit && o0.mode_mix == o1.mode_mix && o0.energy_released == o1.energy_released;
    } else {
      bit = bit && o1.mode_mix == 0.0 && o1.energy_released == 0.0;
    }
    events_bitwise = events_bitwise && bit;
    same_events = same_events && o0.started_softening == o2.started_softening && o0.broke == o2.broke;
    n_soft += s0.D > 0.0;
    // warm solve vs reference solve
    max_D = std::max({max_D, std::fabs(s0.D - s2.D) / std::max(s2.D, 1e-3), rel(s0.omD, s2.omD)});
    max_u = std::max({max_u, rel(s0.ustar_n, s2.ustar_n), rel(s0.ustar_s, s2.ustar_s)});
    const double fscale = std::max({std::fabs(o2.fn), norm(o2.fs), 1e-300});
    max_f = std::max(max_f, std::fabs(o0.fn - o2.fn) / fscale);
    for (int d = 0; d < 3; d++) max_f = std::max(max_f, std::fabs(o0.fs[d] - o2.fs[d]) / fscale);
    max_w = std::max(max_w, std::fabs(s0.work - s2.work) / std::max(std::fabs(s2.work), 1e-300));
    return !o0.broke;
  }
  void expect(const char *what) const
  {
    EXPECT_TRUE(events_bitwise) << what;
    EXPECT_TRUE(same_events) << what;
    EXPECT_LE(max_D, 1e-12) << what;
    EXPECT_LE(max_u, 1e-12) << what;
    EXPECT_LE(max_f, 1e-12) << what;
    EXPECT_LE(max_w, 1e-12) << what;
    std::printf("[measured] %s: %d steps (%d softening, %d events), fast vs reference: D %.3g, u* %.3g, "
                "forces %.3g, work %.3g\n", what, steps, n_soft, events, max_D, max_u, max_f, max_w);
  }
};

}    // namespace

// Along loading paths (proportional tension-shear at several angles, with unequal rho; a
// rotating shear direction; unloading/reloading; compression-shear with a varying N; pure
// modes), the adapter's options and the warm solver reproduce the reference path: with
// SOFT_OUT_EVENTS the state and forces are bitwise those of the full outputs on every step
// (elastic steps included) and mode_mix, energy_released on the event steps; the warm solve
// gives D, u*, forces and work within 1e-12 relative of the nested cold solve, the same events.
TEST(SofteningLaw, FastPathsEqualReferenceAlongPaths)
{
  SofteningBondParams ps = study();
  SofteningBondParams pu = study();
  pu.ufs = 3e-6;    // not similar: rho_s = 6, rho_n = 2
  for (const SofteningBondParams *pp : {&ps, &pu}) {
    for (double th : {0.0, 10.0, 45.0, 80.0, 90.0}) {
      TriRun t(*pp);
      const double c = std::cos(th * std::atan(1.0) / 45.0), sn = std::sin(th * std::atan(1.0) / 45.0);
      for (int i = 1; i <= 200000 && t.step(i * 2e-9 * c, 0.0, 2e-9 * sn, 0.0); i++) {}
      t.expect(pp == &ps ? "tension-shear, similar" : "tension-shear, not similar");
    }
  }
  {    // rotating shear direction, opening with unloading and reloading cycles
    TriRun t(pu);
    for (int i = 1; i <= 200000; i++) {
      const double ph = 1e-3 * i, amp = 1.0 + 0.5 * std::sin(3e-3 * i);
      if (!t.step(amp * 1e-9 * i * 0.5, 1e-9 * std::cos(ph), 1e-9 * std::sin(ph), 0.0)) break;
    }
    t.expect("rotating shear, unload/reload");
  }
  {    // compression-shear with a varying N, then release into tension
    TriRun t(pu);
    for (int i = 1; i <= 20000; i++) {
      const double un = i < 15000 ? -1e-7 * (1.0 + 0.5 * std::sin(1e-3 * i)) : 1e-10 * (i - 15000);
      if (!t.step(un, 2e-10 * (i % 4000 < 3000 ? 1.0 : -1.0), 0.0, 1e-10)) break;
    }
    t.expect("compression-shear, varying N, release");
  }
  {    // elastic only: below the ellipse, back and forth
    TriRun t(ps);
    for (int i = 1; i <= 10000; i++) t.step(2e-7 * std::sin(1e-3 * i), 1e-10 * std::cos(2e-3 * i), 0.0, 0.0);
    EXPECT_EQ(t.n_soft, 0);
    t.expect("elastic");
  }
}
