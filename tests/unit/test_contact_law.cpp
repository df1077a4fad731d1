// Unit tests of the deformability-method contact stiffness (cdem_contact_law.h)
// and of the objective frame update and bond kinematics shared by the bond kernels
// (cdem_vec.h, cdem_bond_kinematics.h).
#include "cdem_bond_kinematics.h"
#include "cdem_contact_law.h"
#include "cdem_vec.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

TEST(ContactLaw, DeformabilityStiffness2D)
{
  // k_n = E* 2 r t / (Ri + Rj), r = min radius: R 0.5 and 1, E* 1000, t 1 -> 666.67 N/m
  EXPECT_NEAR(cdem::contact_kn(1000.0, 0.5, 1.0, 1.0, 2), 1000.0 * 2 * 0.5 / 1.5, 1e-12);
  EXPECT_NEAR(cdem::contact_kn(1000.0, 1.0, 0.5, 0.1, 2), 100.0 * 1.0 / 1.5, 1e-12);    // symmetric, x t
}

TEST(ContactLaw, DeformabilityStiffness3D)
{
  EXPECT_NEAR(cdem::contact_kn(1000.0, 0.5, 1.0, 0.0, 3), 1000.0 * M_PI * 0.25 / 1.5, 1e-12);
}

TEST(ContactLaw, RigidWallHasNoDeformableHalf)
{
  // wall: r = L = R_i, so twice the stiffness of a contact with an equal particle
  EXPECT_NEAR(cdem::contact_kn_wall(1000.0, 0.5, 1.0, 2), 2.0 * cdem::contact_kn(1000.0, 0.5, 0.5, 1.0, 2),
              1e-12);
}

TEST(ContactLaw, SeriesStiffness)
{
  // two springs k_i = E* A_c(R_i) / R_i in series.  2D: k_i = 2 E* t, k_n = E* t for any
  // radii (R 0.5 and 1: 1000 N/m, against 666.67 of the min-radius form)
  EXPECT_NEAR(cdem::contact_kn_series(1000.0, 0.5, 1.0, 1.0, 2), 1000.0, 1e-9);
  EXPECT_NEAR(cdem::contact_kn_series(1000.0, 1.0, 0.25, 0.1, 2), 100.0, 1e-9);
  // 3D: pi E* Ri Rj / (Ri + Rj)
  EXPECT_NEAR(cdem::contact_kn_series(1000.0, 0.5, 1.0, 0.0, 3), 1000.0 * M_PI * 0.5 / 1.5, 1e-9);
  // equal radii: the same as the deformability form, in 2D and 3D; never below it
  std::mt19937 gen(7);
  std::uniform_real_distribution<double> r(0.2, 1.0);
  for (int k = 0; k < 200; k++) {
    const double a = r(gen), b = r(gen);
    for (int dim = 2; dim <= 3; dim++) {
      EXPECT_NEAR(cdem::contact_kn_series(1000.0, a, a, 0.7, dim), cdem::contact_kn(1000.0, a, a, 0.7, dim),
                  1e-9 * cdem::contact_kn(1000.0, a, a, 0.7, dim));
      EXPECT_GE(cdem::contact_kn_series(1000.0, a, b, 0.7, dim),
                cdem::contact_kn(1000.0, a, b, 0.7, dim) * (1.0 - 1e-12));
      EXPECT_DOUBLE_EQ(cdem::contact_kn_series(1000.0, a, b, 0.7, dim),
                       cdem::contact_kn_series(1000.0, b, a, 0.7, dim));
    }
  }
}

TEST(FrameUpdate, CarriesVectorWithTheNormal)
{
  const double a = 1.234;    // large rotation, about z
  double n0[3] = {1, 0, 0}, n1[3] = {std::cos(a), std::sin(a), 0};
  double v[3] = {0, 2.0, 0};    // tangential to n0
  cdem::rotate_with_frame(n0, n1, 0.0, v);
  EXPECT_NEAR(v[0], -2.0 * std::sin(a), 1e-14);
  EXPECT_NEAR(v[1], 2.0 * std::cos(a), 1e-14);
  EXPECT_NEAR(cdem::dot(v, n1), 0.0, 1e-14);
}

TEST(FrameUpdate, TwistAboutNormalAndNoOpWhenUnchanged)
{
  double n[3] = {0, 0, 1}, v[3] = {1, 0, 0};
  cdem::rotate_with_frame(n, n, 0.0, v);
  EXPECT_DOUBLE_EQ(v[0], 1.0);
  cdem::rotate_with_frame(n, n, M_PI / 2, v);
  EXPECT_NEAR(v[0], 0.0, 1e-15);
  EXPECT_NEAR(v[1], 1.0, 1e-15);
}

TEST(FrameUpdate, ManySmallStepsEqualOneLargeRotation)
{
  // 10^5 steps of a turning normal keep the stored vector's length and follow it
  double n[3] = {1, 0, 0}, v[3] = {0, 0, 3.0};
  const int N = 100000;
  const double da = 2 * M_PI / N;
  for (int k = 1; k <= N; k++) {
    double nn[3] = {std::cos(k * da), 0, -std::sin(k * da)};    // turning about y
    cdem::rotate_with_frame(n, nn, 0.0, v);
    cdem::copy(nn, n);
  }
  EXPECT_NEAR(cdem::norm(v), 3.0, 1e-10);
  EXPECT_NEAR(v[2], 3.0, 1e-8);    // back after a full turn
}

TEST(FrameUpdate, ClosedFormEqualsRodrigues)
{
  double n0[3] = {0.6, 0.0, 0.8}, n1[3] = {0.0, 0.6, 0.8};
  for (double twist : {0.0, 0.3, -2.0}) {
    double v[3] = {0.8, 0.1, -0.6}, w[3] = {0.8, 0.1, -0.6};
    cdem::rotate_with_frame(n0, n1, twist, v);
    cdem::frame_rotation(n0, n1, twist).apply(w);
    for (int c = 0; c < 3; c++) EXPECT_NEAR(v[c], w[c], 1e-14);
  }
  // the matrix maps n_old onto n_new exactly
  double n[3] = {0.6, 0.0, 0.8};
  cdem::frame_rotation(n0, n1, 0.7).apply(n);
  for (int c = 0; c < 3; c++) EXPECT_NEAR(n[c], n1[c], 1e-15);
}

// The series that replace atan2 and cos/sin on the per-step path agree with the library
// functions to round-off on both sides of their switch-over (1e-3), at the angles a bond
// turns by in a step (1e-12 .. 1e-2 rad)
TEST(FrameUpdate, SmallAngleSeriesEqualLibrary)
{
  for (double t = 1e-12; t < 2e-2; t *= 1.37) {
    const double s = std::sin(t), c = std::cos(t);
    EXPECT_NEAR(cdem::angle_over_sin(s, c), std::atan2(s, c) / s, 4e-16) << "t = " << t;
    EXPECT_NEAR(cdem::angle_over_sin_sq(s * s, c), std::atan2(s, c) / s, 4e-16) << "t = " << t;
    double cs, sn;
    cdem::cos_sin(t, cs, sn);
    EXPECT_NEAR(cs, std::cos(t), 2e-16) << "t = " << t;
    EXPECT_NEAR(sn, std::sin(t), 2e-16 * t) << "t = " << t;
    cdem::cos_sin(-t, cs, sn);
    EXPECT_NEAR(sn, -std::sin(t), 2e-16 * t) << "t = " << t;
  }
  // large angles and the obtuse side take the library path
  EXPECT_DOUBLE_EQ(cdem::angle_over_sin(std::sin(2.5), std::cos(2.5)), 2.5 / std::sin(2.5));
  EXPECT_DOUBLE_EQ(cdem::angle_over_sin(1e-4, -1.0), std::atan2(1e-4, -1.0) / 1e-4);
  EXPECT_DOUBLE_EQ(cdem::angle_over_sin_sq(1e-8, -1.0), std::atan2(1e-4, -1.0) / 1e-4);
  EXPECT_DOUBLE_EQ(cdem::angle_over_sin_sq(std::sin(2.5) * std::sin(2.5), std::cos(2.5)),
                   2.5 / std::sin(2.5));
}

// the frame update from a precomputed k = n_old x n_new and c = n_old . n_new is the same
// rotation, bit for bit
TEST(FrameUpdate, FromCrossAndDotEqualsFromNormals)
{
  double n0[3] = {0.6, 0.0, 0.8}, n1[3] = {0.0, 0.6, 0.8}, k[3];
  cdem::cross(n0, n1, k);
  for (double twist : {0.0, 0.3, -2.0, 1e-7}) {
    double v[3] = {0.8, 0.1, -0.6}, w[3] = {0.8, 0.1, -0.6};
    cdem::frame_rotation(n0, n1, twist).apply(v);
    cdem::frame_rotation_kc(k, cdem::dot(n0, n1), n1, twist).apply(w);
    for (int c = 0; c < 3; c++) EXPECT_EQ(v[c], w[c]);
  }
}

// The rotation of a tangent-plane vector (a stored shear force or moment) equals the
// general frame rotation to round-off, for random normals turning by 1e-9 .. 1 rad and
// twists of 0 and 1e-9 .. 1 rad; and a vector of the old plane lands in the new plane
TEST(FrameUpdate, TangentEqualsGeneral)
{
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  auto unit = [&](double *v) {
    do { for (int c = 0; c < 3; c++) v[c] = u(rng); } while (cdem::norm(v) < 0.1);
    cdem::scale(1.0 / cdem::norm(v), v);
  };
  for (int trial = 0; trial < 2000; trial++) {
    double n0[3], e[3], n1[3], v[3];
    unit(n0);
    unit(e);
    const double ang = std::pow(10.0, -9.0 + 9.0 * (0.5 + 0.5 * u(rng)));
    for (int c = 0; c < 3; c++) n1[c] = n0[c] + ang * e[c];
    cdem::scale(1.0 / cdem::norm(n1), n1);
    unit(v);
    cdem::project_out(n0, v);
    cdem::scale(1e3, v);
    const double twist = trial % 3 == 0 ? 0.0 : std::pow(10.0, -9.0 + 9.0 * (0.5 + 0.5 * u(rng)));
    double w[3] = {v[0], v[1], v[2]};
    cdem::frame_rotation(n0, n1, twist).apply(v);
    cdem::tangent_rotation(n0, n1, cdem::dot(n0, n1), twist).apply(w);
    for (int c = 0; c < 3; c++) EXPECT_NEAR(w[c], v[c], 4e-15 * 1e3) << trial;
    EXPECT_NEAR(cdem::dot(w, n1), 0.0, 4e-15 * 1e3) << trial;
  }
}

// The 2D specialisation of the bond kinematics (all vectors in the xy plane, rotations
// about z) equals the general 3D form to round-off: increments and carried vectors, for
// random normals turning by 1e-9 .. 1e-1 rad and random particle rotations
TEST(BondKinematics, PlanarEqualsGeneral)
{
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int trial = 0; trial < 2000; trial++) {
    const double a0 = 3.2 * u(rng), dphi = std::pow(10.0, -9.0 + 8.0 * (0.5 + 0.5 * u(rng))) * (u(rng) < 0 ? -1 : 1);
    const double n0[3] = {std::cos(a0), std::sin(a0), 0.0};
    const double n1[3] = {std::cos(a0 + dphi), std::sin(a0 + dphi), 0.0};
    const double d1 = 0.5e-3 * (1.1 + u(rng)), d2 = 0.5e-3 * (1.1 + u(rng));
    const double th1z = 1e-6 * u(rng), th2z = 1e-6 * u(rng);
    const double th1[3] = {0.0, 0.0, th1z}, th2[3] = {0.0, 0.0, th2z};
    cdem::BondIncrements g, p;
    cdem::TangentRotation frame;
    double t0[3], t1[3];
    cdem::increments_3d(n0, n1, d1, d2, th1, th2, g, frame);
    cdem::increments_2d(n0, n1, d1, d2, th1z, th2z, p, t0, t1);
    const double scale_us = (d1 + d2) * (std::fabs(dphi) + 2e-6);
    for (int c = 0; c < 3; c++) {
      EXPECT_NEAR(p.dus[c], g.dus[c], 1e-14 * scale_us) << trial;
      EXPECT_NEAR(p.dthb[c], g.dthb[c], 1e-20) << trial;
    }
    EXPECT_NEAR(p.dtht, g.dtht, 1e-20);
    EXPECT_NEAR(p.twist, g.twist, 1e-20);
    // a shear force in the old tangent plane and a moment about z
    const double fs = 1e3 * u(rng), mz = u(rng);
    double v3[3] = {-fs * n0[1], fs * n0[0], 0.0}, v2[3] = {v3[0], v3[1], 0.0};
    double m3[3] = {0.0, 0.0, mz}, m2[3] = {0.0, 0.0, mz};
    cdem::carry_3d(frame, n1, v3);
    cdem::carry_2d(t0, t1, v2);
    cdem::carry_3d(frame, n1, m3);
    cdem::carry_2d(t0, t1, m2);
    for (int c = 0; c < 3; c++) {
      EXPECT_NEAR(v2[c], v3[c], 1e-14 * 1e3) << trial;
      EXPECT_NEAR(m2[c], m3[c], 1e-15) << trial;
    }
  }
}
