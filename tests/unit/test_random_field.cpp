// Unit tests of the pointwise part of the random strength field (cdem_random_field.h):
// correlation functions, marginal transforms (mean 1, the requested CoV), the Weibull
// shape solve, and the unit-variance rescaling of the multilinear interpolant.
#include "cdem_random_field.h"

#include <gtest/gtest.h>

#include <cmath>

using namespace cdem;

namespace {
// mean and coefficient of variation of T(g), g ~ N(0,1), by the trapezoid rule on [-12, 12]
void moments(const MarginalTransform &T, double &mean, double &cov)
{
  const int n = 240000;
  const double a = -12.0, b = 12.0, h = (b - a) / n;
  double s0 = 0.0, s1 = 0.0, s2 = 0.0;
  for (int i = 0; i <= n; i++) {
    const double g = a + i * h, w = (i == 0 || i == n ? 0.5 : 1.0) * h;
    const double p = std::exp(-0.5 * g * g) / std::sqrt(2.0 * M_PI);
    const double m = T(g);
    s0 += w * p;
    s1 += w * p * m;
    s2 += w * p * m * m;
  }
  mean = s1 / s0;
  cov = std::sqrt(s2 / s0 - mean * mean) / mean;
}
}    // namespace

TEST(RandomField, CorrelationFunctions)
{
  EXPECT_DOUBLE_EQ(correlation(Correlation::EXPONENTIAL, 0.0, 2.0), 1.0);
  EXPECT_NEAR(correlation(Correlation::EXPONENTIAL, 2.0, 2.0), std::exp(-1.0), 1e-15);
  EXPECT_NEAR(correlation(Correlation::GAUSSIAN, 4.0, 2.0), std::exp(-4.0), 1e-15);
}

TEST(RandomField, MarginalsHaveMeanOneAndTheirCoV)
{
  for (Marginal kind : {Marginal::NORMAL, Marginal::LOGNORMAL, Marginal::WEIBULL})
    for (double V : {0.05, 0.1, 0.2, 0.5}) {
      MarginalTransform T;
      ASSERT_TRUE(make_marginal(kind, V, T).ok());
      double mean, cov;
      moments(T, mean, cov);
      EXPECT_NEAR(mean, 1.0, 1e-7) << int(kind) << " V " << V;
      EXPECT_NEAR(cov, V, 1e-6 * (1 + V)) << int(kind) << " V " << V;
    }
}

TEST(RandomField, MarginalsAreMonotoneAndPositive)
{
  for (Marginal kind : {Marginal::LOGNORMAL, Marginal::WEIBULL}) {
    MarginalTransform T;
    ASSERT_TRUE(make_marginal(kind, 0.3, T).ok());
    double prev = 0.0;
    for (double g = -9.0; g <= 9.0; g += 0.01) {
      const double m = T(g);
      EXPECT_GT(m, prev) << int(kind) << " g " << g;
      EXPECT_TRUE(std::isfinite(m));
      prev = m;
    }
  }
}

TEST(RandomField, ZeroCoVIsExactlyOne)
{
  for (Marginal kind : {Marginal::NORMAL, Marginal::LOGNORMAL, Marginal::WEIBULL}) {
    MarginalTransform T;
    ASSERT_TRUE(make_marginal(kind, 0.0, T).ok());
    for (double g : {-3.0, 0.0, 2.5}) EXPECT_EQ(T(g), 1.0);
  }
}

TEST(RandomField, WeibullShapeInvertsCoV)
{
  for (double k : {0.8, 1.0, 2.0, 5.0, 12.0, 40.0}) EXPECT_NEAR(weibull_shape(weibull_cov(k)) / k, 1.0, 1e-9);
  EXPECT_NEAR(weibull_cov(1.0), 1.0, 1e-12);    // exponential distribution
}

TEST(RandomField, BadCoVRejected)
{
  MarginalTransform T;
  EXPECT_FALSE(make_marginal(Marginal::LOGNORMAL, -0.1, T).ok());
  EXPECT_FALSE(make_marginal(Marginal::WEIBULL, 2.5, T).ok());
  EXPECT_EQ(make_marginal(Marginal::LOGNORMAL, -0.1, T).message(), "cov = -0.1 must be >= 0");
}

TEST(RandomField, InterpolationVariance)
{
  const double L = 1.0, h = 0.25;
  // at a node the interpolant is the node value: unit variance
  const double t0[3] = {0.0, 0.0, 0.0}, t1[3] = {1.0, 0.0, 1.0};
  for (int dim : {1, 2, 3}) {
    EXPECT_NEAR(interpolation_sd(Correlation::EXPONENTIAL, L, h, dim, t0), 1.0, 1e-15);
    EXPECT_NEAR(interpolation_sd(Correlation::EXPONENTIAL, L, h, dim, t1), 1.0, 1e-15);
  }
  // 1D midpoint: var((g0 + g1)/2) = (1 + rho(h)) / 2
  const double tm[1] = {0.5};
  for (Correlation c : {Correlation::EXPONENTIAL, Correlation::GAUSSIAN})
    EXPECT_NEAR(interpolation_sd(c, L, h, 1, tm), std::sqrt(0.5 * (1.0 + correlation(c, h, L))), 1e-15);
  // 2D cell centre: (4 + 8 rho(h) + 4 rho(sqrt2 h)) / 16
  const double tc[2] = {0.5, 0.5};
  const double r1 = correlation(Correlation::EXPONENTIAL, h, L),
               r2 = correlation(Correlation::EXPONENTIAL, std::sqrt(2.0) * h, L);
  EXPECT_NEAR(interpolation_sd(Correlation::EXPONENTIAL, L, h, 2, tc),
              std::sqrt((4.0 + 8.0 * r1 + 4.0 * r2) / 16.0), 1e-15);
}
