// Unit tests of the modified parallel bond kernel (src/cdem_parallel_law.h).
// Spec: 01-physics 1.3/1.4, parameter sets 03-parameters 3.1-3.5.
// Tolerances: REL = 1e-12 relative for closed-form force/moment/energy values
// (a handful of flops each); failure points are bracketed exactly between two
// load steps (the last step below the analytic strength and the first at or
// above it), so their only tolerance is the step size.
#include "cdem_parallel_law.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <functional>
#include <string>

using namespace cdem;

namespace {
constexpr double REL = 1e-12;
const double DEG = std::acos(-1.0) / 180.0;

ParallelBondParams classic_mortar()    // 3.1
{ return {31.4e9, 3.0, 1.0, 1.0, 32.7e6, 32.7e6, 0.0, 1.0, 26.6 * DEG, {}, {}}; }
ParallelBondParams modified_mortar()   // 3.2
{ return {22.1e9, 1.77, 1.0, 0.1, 5.0e6, 38.1e6, 0.0, 1.0, 26.6 * DEG, {}, {}}; }
ParallelBondParams c10_itz_capped()    // 3.5 ITZ with a = 1.5 so the cap is reachable
{ return {14.6e9, 1.4, 1.0, 0.1, 6.4e6, 41.0e6, 18.0 * DEG, 1.5, 26.6 * DEG, {}, {}}; }

ParallelBondIncrement opening(double un) { ParallelBondIncrement d{}; d.un = un; return d; }
void expect_rel(double got, double want, double rel = REL) { EXPECT_NEAR(got, want, rel * std::fabs(want)); }
void expect_zero_state(const ParallelBondState &s)
{
  EXPECT_EQ(s.fn, 0.0); EXPECT_EQ(s.mt, 0.0);
  for (int d = 0; d < 3; d++) { EXPECT_EQ(s.fs[d], 0.0); EXPECT_EQ(s.mb[d], 0.0); }
}

// Ramp a load by `step` per call of apply(state, k) until the bond fails;
// returns the step index at failure, the outcome and the pre-failure state.
struct Ramp { int k = -1; ParallelBondOutcome out{}; ParallelBondState before{}; };
Ramp ramp(const ParallelBondParams &p, const ParallelBondSection &g, ParallelBondState s,
          const std::function<ParallelBondIncrement(int)> &inc, int kmax, bool moments = true)
{
  Ramp r;
  for (int k = 1; k <= kmax; k++) {
    r.before = s;
    r.out = update(p, g, s, inc(k), moments);
    if (r.out.broke) { r.k = k; return r; }
  }
  return r;
}

// Failure load of a fresh bond under a single increment of size x (bisection, 200 halvings).
double failure_x(const std::function<int(double)> &fails, double hi)
{
  double lo = 0.0;
  EXPECT_FALSE(fails(lo));
  EXPECT_TRUE(fails(hi));
  for (int i = 0; i < 200 && hi - lo > 1e-15 * hi; i++) {
    const double mid = 0.5 * (lo + hi);
    (fails(mid) ? hi : lo) = mid;
  }
  return hi;
}
}    // namespace

TEST(ParallelLaw, ValidateNamesEachBadValue)
{
  EXPECT_EQ(modified_mortar().validate().message(), "");
  EXPECT_EQ(classic_mortar().validate().message(), "");
  EXPECT_EQ(c10_itz_capped().validate().message(), "");
  struct Case { std::function<void(ParallelBondParams &)> set; std::string expect; };
  const Case cases[] = {
      {[](ParallelBondParams &p) { p.Eb = 0.0; }, "Eb = 0 Pa"},
      {[](ParallelBondParams &p) { p.Eb = -1e9; }, "Eb = -1e+09 Pa"},
      {[](ParallelBondParams &p) { p.kappa_b = 0.0; }, "kappa_b = 0"},
      {[](ParallelBondParams &p) { p.lambda = -0.5; }, "lambda = -0.5"},
      {[](ParallelBondParams &p) { p.beta = -0.1; }, "beta = -0.1"},
      {[](ParallelBondParams &p) { p.beta = 1.5; }, "beta = 1.5"},
      {[](ParallelBondParams &p) { p.a = 0.9; }, "a = 0.9"},
      {[](ParallelBondParams &p) { p.phi = -1.0 * DEG; }, "phi = -1 deg"},
      {[](ParallelBondParams &p) { p.phi = 90.0 * DEG; }, "phi = 90 deg"},
      {[](ParallelBondParams &p) { p.phi = 95.0 * DEG; }, "phi = 95 deg"},
      {[](ParallelBondParams &p) { p.phi_r = 90.0 * DEG; }, "phi_r = 90 deg"},
      {[](ParallelBondParams &p) { p.phi_r = -5.0 * DEG; }, "phi_r = -5 deg"},
      {[](ParallelBondParams &p) { p.sigma_t = 0.0; }, "sigma_t = 0 Pa"},
      {[](ParallelBondParams &p) { p.C = -2.0; }, "C = -2 Pa"},
  };
  for (const auto &c : cases) {
    ParallelBondParams p = modified_mortar();
    c.set(p);
    const std::string msg = p.validate().message();
    EXPECT_NE(msg.find(c.expect), std::string::npos) << "got '" << msg << "', want '" << c.expect << "'";
  }
  ParallelBondParams p = modified_mortar();
  p.phi = 89.9 * DEG; p.beta = 0.0; p.a = 1.0;    // edges that are allowed
  EXPECT_EQ(p.validate().message(), "");
}

TEST(ParallelLaw, SectionFormulas)
{
  ParallelBondParams p = modified_mortar();
  p.lambda = 0.8;
  const double Ri = 0.5e-3, Rj = 0.75e-3, t = 0.1, Rb = 0.4e-3, L = 1.25e-3;
  const ParallelBondSection g2 = make_section(p, Ri, Rj, t, 2);
  EXPECT_EQ(g2.dim, 2);
  expect_rel(g2.Rb, Rb); expect_rel(g2.L, L);
  expect_rel(g2.A, 8.0e-5);                      // 2 Rb t
  expect_rel(g2.I, 4.266666666666667e-12);       // (2/3) t Rb^3
  EXPECT_EQ(g2.J, 0.0);
  expect_rel(g2.kn, 1.768e13);                   // 22.1e9 / 1.25e-3
  expect_rel(g2.ks, 1.768e13 / 1.77);
  const ParallelBondSection g3 = make_section(p, Rj, Ri, 0.0, 3);    // order of radii irrelevant
  const double pi = std::acos(-1.0);
  expect_rel(g3.Rb, Rb);
  expect_rel(g3.A, pi * 1.6e-7);                 // pi Rb^2
  expect_rel(g3.I, pi * 2.56e-14 / 4.0);         // pi Rb^4 / 4
  expect_rel(g3.J, pi * 2.56e-14 / 2.0);         // pi Rb^4 / 2
  expect_rel(g3.kn, g2.kn); expect_rel(g3.ks, g2.ks);
}

TEST(ParallelLaw, AxialStiffnessAndTensionFailureAtSigmaT)
{
  const ParallelBondParams p = modified_mortar();
  const ParallelBondSection g = make_section(p, 0.5e-3, 0.6e-3, 1.0, 2);
  ParallelBondState s{};
  update(p, g, s, opening(1e-8), true);                  // 0.2 MPa, elastic
  expect_rel(s.fn / 1e-8, g.kn * g.A);
  update(p, g, s, opening(-3e-7), true);                 // compression: no failure, no tension cut
  expect_rel(s.fn / -3e-7, g.kn * g.A);
  EXPECT_EQ(s.status, PB_INTACT);

  // fine ramp of the total opening; failure at the first un with kn*A*un/A >= sigma_t
  const double du = p.sigma_t / g.kn / 997.3;
  ParallelBondState s0{};
  const Ramp r = ramp(p, g, s0, [&](int k) { return opening(k * du); }, 2000);
  int kfirst = 1;
  while (g.kn * g.A * (kfirst * du) / g.A < p.sigma_t) kfirst++;
  EXPECT_EQ(r.k, kfirst);
  EXPECT_EQ(r.out.mode, FAIL_TENSION);
  EXPECT_EQ(r.out.removed, 1);
  EXPECT_GE(r.out.sigma_max, p.sigma_t);
  EXPECT_LT(r.before.fn / g.A, p.sigma_t);
  EXPECT_LT(r.out.sigma_max - p.sigma_t, g.kn * du * (1 + 1e-9));
  std::printf("tension: failed at step %d, sigma = %.6f MPa (sigma_t 5)\n", r.k, r.out.sigma_max / 1e6);

  // exactly at equality (all quantities powers of two, so sigma == sigma_t exactly)
  ParallelBondSection ge = g;
  ge.A = 0.25; ge.kn = std::ldexp(1.0, 40);
  ParallelBondParams pe = p;
  pe.sigma_t = std::ldexp(1.0, 20);
  const double ue = std::ldexp(1.0, -20);
  ParallelBondState se{};
  EXPECT_EQ(update(pe, ge, se, opening(std::nextafter(ue, 0.0)), true).mode, FAIL_NONE);
  const ParallelBondOutcome oe = update(pe, ge, se, opening(ue), true);
  EXPECT_EQ(oe.sigma_max, pe.sigma_t);
  EXPECT_EQ(oe.mode, FAIL_TENSION);
  // nothing left after tension failure, even if called again
  expect_zero_state(se);
  EXPECT_EQ(se.status, PB_BROKEN);
  EXPECT_EQ(update(pe, ge, se, opening(-1e-3), true).removed, 1);
  expect_zero_state(se);
}

TEST(ParallelLaw, CoulombStrengthWithCap)
{
  const ParallelBondParams p = c10_itz_capped();
  const double tp = 0.32491969623290634;            // tan 18 deg
  const double cap_at = 41.0e6 * 0.5 / tp;          // 63.09 MPa
  expect_rel(shear_strength(p, -3.0e6), 41.0e6 - 3.0e6 * tp);
  expect_rel(shear_strength(p, 30.0e6), 41.0e6 + 30.0e6 * tp);
  expect_rel(shear_strength(p, 100.0e6), 61.5e6);
  expect_rel(shear_strength(p, cap_at * (1 - 1e-12)), 61.5e6, 1e-9);    // continuous at the cap
  EXPECT_EQ(shear_strength(p, -1e12), 0.0);                               // clamped in tension
  ParallelBondParams p0 = p;
  p0.phi = 0.0;
  EXPECT_EQ(shear_strength(p0, -3.0e6), 41.0e6);
  EXPECT_EQ(shear_strength(p0, 300.0e6), 41.0e6);
  ParallelBondParams p1 = p;
  p1.a = 1.0;    // the study: phi only weakens in tension
  EXPECT_EQ(shear_strength(p1, 30.0e6), 41.0e6);
  expect_rel(shear_strength(p1, -3.0e6), 41.0e6 - 3.0e6 * tp);
}

TEST(ParallelLaw, ShearStiffnessAndFailureOnAllBranches)
{
  const ParallelBondParams p = c10_itz_capped();
  const ParallelBondSection g = make_section(p, 0.5e-3, 0.5e-3, 1.0, 3);
  {
    ParallelBondState s{};
    ParallelBondIncrement d{};
    d.dus[1] = 1e-9;
    for (int k = 0; k < 10; k++) update(p, g, s, d, true);
    expect_rel(s.fs[1], -g.ks * g.A * 1e-8, 1e-12);
    EXPECT_EQ(s.fs[0], 0.0);
  }
  const double tp = std::tan(18.0 * DEG);
  // sigma_n (compression +): tension branch, compression below the cap, on the cap
  const double sn[] = {-3.0e6, 30.0e6, 100.0e6};
  const double tau_c[] = {41.0e6 - 3.0e6 * tp, 41.0e6 + 30.0e6 * tp, 1.5 * 41.0e6};
  for (int i = 0; i < 3; i++) {
    const double un = -sn[i] / g.kn;
    const double ds = tau_c[i] / g.ks / 1999.7;
    ParallelBondState s0{};
    const Ramp r = ramp(p, g, s0, [&](int) { ParallelBondIncrement d = opening(un); d.dus[0] = ds; return d; }, 4000);
    ASSERT_GT(r.k, 0) << "no shear failure at sigma_n " << sn[i];
    EXPECT_EQ(r.out.mode, FAIL_SHEAR);
    expect_rel(r.out.tau_c, tau_c[i], 1e-12);
    EXPECT_LT(std::fabs(r.before.fs[0]) / g.A, tau_c[i]);
    EXPECT_GE(r.out.tau_max, tau_c[i]);
    EXPECT_LT(r.out.tau_max - tau_c[i], g.ks * ds * (1 + 1e-9));
    expect_rel(r.out.tau_max, tau_c[i], 1e-3);
    std::printf("shear: sigma_n %6.1f MPa  tau_c %.4f MPa  tau at failure %.4f MPa\n", sn[i] / 1e6,
                tau_c[i] / 1e6, r.out.tau_max / 1e6);
    if (sn[i] < 0) EXPECT_EQ(r.out.removed, 1);    // open: a residual carries nothing in tension
    else EXPECT_EQ(r.out.removed, 0);
  }
  // exactly at equality tau_max == C (phi = 0; powers of two, so exact)
  ParallelBondParams pe = modified_mortar();
  pe.C = std::ldexp(1.0, 20);
  ParallelBondSection ge = g;
  ge.A = 0.25; ge.ks = std::ldexp(1.0, 40);
  const double ue = std::ldexp(1.0, -20);
  ParallelBondIncrement de{};
  de.dus[1] = std::nextafter(ue, 0.0);
  ParallelBondState se{};
  EXPECT_EQ(update(pe, ge, se, de, true).mode, FAIL_NONE);
  se = ParallelBondState{};
  de.dus[1] = ue;
  const ParallelBondOutcome oe = update(pe, ge, se, de, true);
  EXPECT_EQ(oe.tau_max, pe.C);
  EXPECT_EQ(oe.mode, FAIL_SHEAR);
}

TEST(ParallelLaw, BendingStiffnessAndBetaFailure)
{
  for (const double beta : {1.0, 0.1}) {
    ParallelBondParams p = modified_mortar();
    p.beta = beta;
    const ParallelBondSection g = make_section(p, 0.5e-3, 0.5e-3, 1.0, 2);
    ParallelBondState s{};
    ParallelBondIncrement d{};
    d.dthb[2] = 1e-6;
    update(p, g, s, d, true);
    expect_rel(s.mb[2], -g.kn * g.I * 1e-6);
    EXPECT_EQ(s.mt, 0.0);
    for (const double axial : {0.0, 0.5}) {    // sigma_axial / sigma_t
      const double un = axial * p.sigma_t / g.kn;
      const double m_fail = (p.sigma_t - g.kn * un) * g.I / (beta * g.Rb);
      const double dth = m_fail / (g.kn * g.I) / 1999.3;
      ParallelBondState s0{};
      const Ramp r = ramp(p, g, s0, [&](int) { ParallelBondIncrement e = opening(un); e.dthb[2] = dth; return e; }, 4000);
      ASSERT_GT(r.k, 0);
      EXPECT_EQ(r.out.mode, FAIL_TENSION);
      const double m_before = std::fabs(r.before.mb[2]), m_at = m_before + g.kn * g.I * dth;
      EXPECT_LT(m_before, m_fail);
      EXPECT_GE(m_at, m_fail * (1 - 1e-12));
      if (axial == 0.0) {
        expect_rel(m_at * beta, 5.0e6 * g.I / g.Rb, 1e-3);    // 10x larger failure moment at beta 0.1
        std::printf("bending: beta %.1f  M_fail %.6f N m  (sigma_t I/(beta Rb) = %.6f)\n", beta, m_at,
                    m_fail);
      }
    }
  }
}

TEST(ParallelLaw, TwistStiffness3DAndTwistFailure)
{
  const ParallelBondParams p = modified_mortar();
  const ParallelBondSection g = make_section(p, 0.5e-3, 0.7e-3, 0.0, 3);
  ParallelBondState s{};
  ParallelBondIncrement d{};
  d.dtht = 1e-6;
  update(p, g, s, d, true);
  expect_rel(s.mt, -g.ks * g.J * 1e-6);
  // twist enters tau_max with beta: failure at |mt| = C J / (beta Rb)
  const double mt_fail = p.C * g.J / (p.beta * g.Rb);
  const double dth = mt_fail / (g.ks * g.J) / 1500.7;
  ParallelBondState s0{};
  const Ramp r = ramp(p, g, s0, [&](int) { ParallelBondIncrement e{}; e.dtht = dth; return e; }, 3000);
  EXPECT_EQ(r.out.mode, FAIL_SHEAR);
  EXPECT_LT(std::fabs(r.before.mt), mt_fail);
  EXPECT_GE(std::fabs(r.before.mt) + g.ks * g.J * dth, mt_fail * (1 - 1e-12));
  // 2D: no twist at all
  const ParallelBondSection g2 = make_section(p, 0.5e-3, 0.7e-3, 1.0, 2);
  ParallelBondState s2{};
  update(p, g2, s2, d, true);
  EXPECT_EQ(s2.mt, 0.0);
}

TEST(ParallelLaw, ResidualFrictionAfterShearFailure)
{
  const ParallelBondParams p = modified_mortar();
  const ParallelBondSection g = make_section(p, 0.5e-3, 0.5e-3, 1.0, 2);
  const double tan_r = std::tan(26.6 * DEG), sn = 10.0e6, N = sn * g.A, un = -sn / g.kn;
  const double ds = p.C / g.ks / 1000.3;
  ParallelBondState s{};
  ParallelBondIncrement d = opening(un);
  d.dthb[2] = 1e-6;    // some bending before failure: must be dropped at failure
  update(p, g, s, d, true);
  d.dthb[2] = 0.0;
  d.dus[0] = ds;
  const Ramp r = ramp(p, g, s, [&](int) { return d; }, 3000);
  ASSERT_EQ(r.out.mode, FAIL_SHEAR);
  EXPECT_EQ(r.out.removed, 0);
  // re-run the failing step on the pre-failure state to get the residual state
  s = r.before;
  update(p, g, s, d, true);
  EXPECT_EQ(s.status, PB_RESIDUAL);
  expect_rel(s.fn, -N);
  expect_rel(-s.fs[0], tan_r * N);    // capped, direction kept
  EXPECT_EQ(s.fs[1], 0.0);
  EXPECT_EQ(s.mb[2], 0.0);
  // keeps sliding at the cap, moments stay zero
  ParallelBondIncrement rot = d;
  rot.dthb[2] = 1e-3;
  for (int k = 0; k < 10; k++) update(p, g, s, rot, true);
  expect_rel(-s.fs[0], tan_r * N);
  EXPECT_EQ(s.mb[2], 0.0);
  // elastic unloading on reversal
  ParallelBondIncrement back = opening(un);
  back.dus[0] = -ds;
  const ParallelBondOutcome o = update(p, g, s, back, true);
  expect_rel(-s.fs[0], tan_r * N - g.ks * g.A * ds);
  EXPECT_EQ(o.mode, 0);
  // more compression raises the friction limit; cap follows tan(phi_r) * N
  ParallelBondIncrement more = opening(2 * un);
  more.dus[0] = 1e3 * ds;
  update(p, g, s, more, true);
  expect_rel(-s.fs[0], tan_r * 2 * N);
  // opening: removed, no new failure, energy released = what it stored
  const double e0 = stored_energy(g, s, true);
  expect_rel(e0, (2 * N) * (2 * N) / (2 * g.kn * g.A) + std::pow(tan_r * 2 * N, 2) / (2 * g.ks * g.A));
  const ParallelBondOutcome op = update(p, g, s, opening(1e-12), true);
  EXPECT_EQ(op.removed, 1);
  EXPECT_EQ(op.mode, FAIL_NONE);
  expect_rel(op.energy_released, e0);
  expect_zero_state(s);
}

TEST(ParallelLaw, ClassicVsModifiedFailureLoads)
{
  const ParallelBondParams pc = classic_mortar(), pm = modified_mortar();
  double load[2][3];    // [set][tension N, shear N, bending N m]
  const ParallelBondParams *ps[2] = {&pc, &pm};
  for (int i = 0; i < 2; i++) {
    const ParallelBondParams &p = *ps[i];
    const ParallelBondSection g = make_section(p, 0.5e-3, 0.5e-3, 1.0, 2);    // study: t = 1 m
    auto fails = [&](int mode) {
      return [&, mode](double x) {
        ParallelBondState s{};
        ParallelBondIncrement d{};
        if (mode == 0) d.un = x; else if (mode == 1) d.dus[0] = x; else d.dthb[2] = x;
        return update(p, g, s, d, true).broke;
      };
    };
    load[i][0] = g.kn * g.A * failure_x(fails(0), 2 * p.sigma_t / g.kn);
    load[i][1] = g.ks * g.A * failure_x(fails(1), 2 * p.C / g.ks);
    load[i][2] = g.kn * g.I * failure_x(fails(2), 2 * p.sigma_t / (p.beta * g.Rb * g.kn));
    expect_rel(load[i][0], p.sigma_t * g.A, 1e-12);
    expect_rel(load[i][1], p.C * g.A, 1e-12);
    expect_rel(load[i][2], p.sigma_t * g.I / (p.beta * g.Rb), 1e-12);
  }
  // ratios classic / modified: 32.7/5, 32.7/38.1, (32.7/1)/(5/0.1)
  expect_rel(load[0][0] / load[1][0], 6.54, 1e-11);
  expect_rel(load[0][1] / load[1][1], 32.7 / 38.1, 1e-11);
  expect_rel(load[0][2] / load[1][2], 0.654, 1e-11);
  std::printf("classic/modified: tension %.6f shear %.6f bending %.6f\n", load[0][0] / load[1][0],
              load[0][1] / load[1][1], load[0][2] / load[1][2]);
  std::printf("classic: %.2f N %.2f N %.6f N m; modified: %.2f N %.2f N %.6f N m\n", load[0][0],
              load[0][1], load[0][2], load[1][0], load[1][1], load[1][2]);
}

TEST(ParallelLaw, EnergyReleasedEqualsStoredEnergy)
{
  ParallelBondParams p = modified_mortar();
  const ParallelBondSection g = make_section(p, 0.5e-3, 0.6e-3, 0.0, 3);
  // work done by a fine shear ramp equals the stored energy (linear: trapezoid exact)
  {
    ParallelBondState s{};
    ParallelBondIncrement d{};
    d.dus[0] = 1e-10; d.dus[1] = -2e-10;
    double work = 0.0;
    for (int k = 0; k < 100; k++) {
      const double f0[2] = {s.fs[0], s.fs[1]};
      update(p, g, s, d, true);
      work -= 0.5 * ((f0[0] + s.fs[0]) * d.dus[0] + (f0[1] + s.fs[1]) * d.dus[1]);
    }
    expect_rel(stored_energy(g, s, true), work, 1e-10);
  }
  // tension failure with axial load, bending and twist: energy = full stored energy at failure
  {
    ParallelBondState s{};
    ParallelBondIncrement d = opening(0.3 * p.sigma_t / g.kn);
    d.dthb[0] = 1e-5; d.dtht = 2e-5; d.dus[2] = 1e-9;    // bending wins (~350 steps)
    ParallelBondOutcome o{};
    ParallelBondState loaded{};
    for (int k = 0; k < 10000 && !o.broke; k++) { loaded = s; o = update(p, g, s, d, true); }
    ASSERT_EQ(o.mode, FAIL_TENSION);
    // the loaded state of the failing step, rebuilt by a kernel with unbreakable strengths
    ParallelBondParams strong = p;
    strong.sigma_t = strong.C = 1e30;
    update(strong, g, loaded, d, true);
    expect_rel(o.energy_released, stored_energy(g, loaded, true));
    expect_rel(o.energy_released, loaded.fn * loaded.fn / (2 * g.kn * g.A) + dot(loaded.fs, loaded.fs) / (2 * g.ks * g.A) +
                             dot(loaded.mb, loaded.mb) / (2 * g.kn * g.I) + loaded.mt * loaded.mt / (2 * g.ks * g.J));
  }
  // shear failure in compression: energy = stored before - stored after (residual keeps some)
  {
    ParallelBondState s{};
    ParallelBondIncrement d = opening(-5e6 / g.kn);
    d.dthb[1] = 1e-6; d.dus[0] = 1e-8;
    ParallelBondOutcome o{};
    ParallelBondState loaded{};
    for (int k = 0; k < 10000 && !o.broke; k++) { loaded = s; o = update(p, g, s, d, true); }
    ASSERT_EQ(o.mode, FAIL_SHEAR);
    ParallelBondParams strong = p;
    strong.sigma_t = strong.C = 1e30;
    update(strong, g, loaded, d, true);
    const double after = stored_energy(g, s, true);
    EXPECT_GT(after, 0.0);
    expect_rel(o.energy_released, stored_energy(g, loaded, true) - after, 1e-11);
  }
}

TEST(ParallelLaw, NoMomentsSkipsBendingAndTwist)
{
  const ParallelBondParams p = modified_mortar();
  const ParallelBondSection g = make_section(p, 0.5e-3, 0.5e-3, 0.0, 3);
  ParallelBondState s{};
  ParallelBondIncrement d = opening(0.5 * p.sigma_t / g.kn);
  d.dthb[0] = 0.5; d.dthb[1] = -0.3; d.dtht = 1.0;    // huge rotations: would break any bond
  for (int k = 0; k < 100; k++) {
    const ParallelBondOutcome o = update(p, g, s, d, false);
    ASSERT_EQ(o.mode, FAIL_NONE);
    expect_rel(o.sigma_max, s.fn / g.A);
    EXPECT_EQ(o.tau_max, 0.0);
  }
  for (int k = 0; k < 3; k++) EXPECT_EQ(s.mb[k], 0.0);
  EXPECT_EQ(s.mt, 0.0);
  expect_rel(stored_energy(g, s, false), s.fn * s.fn / (2 * g.kn * g.A));
  // same increments with moments on break the bond at once
  ParallelBondState s2{};
  EXPECT_EQ(update(p, g, s2, d, true).mode, FAIL_TENSION);
}

// utilization(): the strength check's own ratio, read from the stored state.  Along
// random mixed load paths (tension, shear, bending, twist in 3D) it equals
// max(sigma_max / sigma_t, tau_max / tau_c) of the step's outcome while the bond holds, is
// < 1 then, the step that fails is the first whose ratio reaches 1, and residual or
// broken bonds give 0.
TEST(ParallelLaw, UtilizationIsTheStrengthCheckRatio)
{
  unsigned seed = 12345u;
  auto uni = [&seed]() { seed = seed * 1664525u + 1013904223u; return (seed >> 8) / 16777216.0; };
  int nfail = 0, nshear = 0;
  for (const int dim : {2, 3}) {
    for (const ParallelBondParams &p : {modified_mortar(), c10_itz_capped(), classic_mortar()}) {
      for (int path = 0; path < 40; path++) {
        const ParallelBondSection g = make_section(p, 0.5e-3, 0.5e-3 + 0.3e-3 * uni(), 1.0, dim);
        const double u0 = p.sigma_t / g.kn;    // opening of the tensile strength
        const double un_rate = u0 * (uni() - 0.6) / 300.0;
        ParallelBondIncrement d{};
        d.dus[0] = u0 * (uni() - 0.5) / 100.0;
        if (dim == 3) d.dus[1] = u0 * (uni() - 0.5) / 100.0;
        d.dthb[2] = u0 / g.Rb * (uni() - 0.5) / 100.0;
        if (dim == 3) { d.dthb[0] = u0 / g.Rb * (uni() - 0.5) / 100.0; d.dtht = u0 / g.Rb * (uni() - 0.5) / 100.0; }
        ParallelBondState s{};
        init_state(p, g, s);
        EXPECT_EQ(utilization(p, g, s), 0.0);
        double ulast = 0.0;
        for (int k = 1; k <= 5000; k++) {
          ParallelBondIncrement e = d;
          e.un = k * un_rate;
          const ParallelBondOutcome out = update(p, g, s, e, true);
          const double ratio = std::max(out.sigma_max / p.sigma_t,
                                        out.tau_c > 0 ? out.tau_max / out.tau_c : (out.tau_max > 0 ? 1.0 : 0.0));
          if (out.broke) {
            EXPECT_GE(ratio, 1.0);
            EXPECT_LT(ulast, 1.0);
            EXPECT_EQ(utilization(p, g, s), 0.0);    // residual or removed
            nfail++;
            nshear += out.mode == FAIL_SHEAR;
            break;
          }
          const double u = utilization(p, g, s);
          EXPECT_NEAR(u, ratio, 1e-12 * ratio);
          EXPECT_LT(u, 1.0);
          ulast = u;
        }
      }
    }
  }
  EXPECT_GT(nfail, 150);    // nearly every path reaches failure, in both modes
  EXPECT_GT(nshear, 10);
  EXPECT_GT(nfail - nshear, 10);
  std::printf("utilization: %d paths failed (%d in shear)\n", nfail, nshear);
}
