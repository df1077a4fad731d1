/* -*- c++ -*- ----------------------------------------------------------
   Part of concrete-dem (LAMMPS styles for DEM fracture of concrete).
   Distributed under the GNU General Public License version 2, as LAMMPS
   itself; see the file LICENSE.

   concrete-dem: the pointwise part of a stationary random strength field
   (header-only, no LAMMPS types, no FFT), used by fix random/field and
   unit-tested in tests/unit/test_random_field.cpp.

   The field is g(x), a stationary Gaussian field with mean 0, variance 1 and
   correlation function rho(r):
     exponential  rho(r) = exp(-r / L)
     gaussian     rho(r) = exp(-(r / L)^2)
   (fix random/field generates it on a grid by the spectral method).  A bond's
   strength multiplier is m = T(g) with a marginal transform T that gives m the
   mean 1 and the coefficient of variation V:
     normal     m = 1 + V g                                   (must stay > 0)
     lognormal  m = exp(mu + s g), s^2 = ln(1 + V^2), mu = -s^2/2
     weibull    m = lambda (-ln(1 - Phi(g)))^(1/k), k solves
                Gamma(1 + 2/k) / Gamma(1 + 1/k)^2 - 1 = V^2, lambda = 1 / Gamma(1 + 1/k)
   The correlation function is that of g; a non-linear T changes the
   correlation of m slightly (a translation field).
------------------------------------------------------------------------- */
#ifndef CDEM_RANDOM_FIELD_H
#define CDEM_RANDOM_FIELD_H

#include "cdem_vec.h"

#include <algorithm>
#include <cmath>

namespace cdem {

enum class Correlation { EXPONENTIAL, GAUSSIAN };
enum class Marginal { NORMAL, LOGNORMAL, WEIBULL };

inline double correlation(Correlation c, double r, double L)
{
  const double q = r / L;
  return c == Correlation::EXPONENTIAL ? std::exp(-q) : std::exp(-q * q);
}

// coefficient of variation of a Weibull variable of shape k
inline double weibull_cov(double k)
{
  const double g1 = std::tgamma(1.0 + 1.0 / k), g2 = std::tgamma(1.0 + 2.0 / k);
  return std::sqrt(std::max(0.0, g2 / (g1 * g1) - 1.0));
}

// shape k of the Weibull distribution with coefficient of variation V (0 < V <= 2):
// the CoV falls monotonically with k; bisection on ln k over [ln 0.55, ln 1e4]
inline double weibull_shape(double V)
{
  double lo = std::log(0.55), hi = std::log(1e4);
  for (int it = 0; it < 200; it++) {
    const double mid = 0.5 * (lo + hi);
    if (weibull_cov(std::exp(mid)) > V) lo = mid;
    else hi = mid;
  }
  return std::exp(0.5 * (lo + hi));
}

struct MarginalTransform {
  Marginal kind = Marginal::LOGNORMAL;
  double V = 0.0;                  // coefficient of variation of m
  double s = 0.0, mu = 0.0;        // lognormal
  double k = 1.0, lambda = 1.0;    // weibull

  double operator()(double g) const
  {
    if (V == 0.0) return 1.0;
    switch (kind) {
      case Marginal::NORMAL:
        return 1.0 + V * g;
      case Marginal::LOGNORMAL:
        return std::exp(mu + s * g);
      case Marginal::WEIBULL: {
        // -ln(1 - Phi(g)), accurate in both tails: 1 - Phi(g) = erfc(g / sqrt 2) / 2
        const double e = g >= 0.0 ? -std::log(0.5 * std::erfc(g / std::sqrt(2.0)))
                                  : -std::log1p(-0.5 * std::erfc(-g / std::sqrt(2.0)));
        return lambda * std::pow(e, 1.0 / k);
      }
    }
    return 1.0;
  }
};

// V: 0 <= V (normal, lognormal), 0 <= V <= 2 (weibull)
inline ParamError make_marginal(Marginal kind, double V, MarginalTransform &T)
{
  if (!(V >= 0.0) || !std::isfinite(V)) return param_error("cov", V, "", "must be >= 0");
  if (kind == Marginal::WEIBULL && V > 2.0)
    return param_error("cov", V, "", "must be <= 2 for a Weibull marginal (shape k >= 0.55)");
  T.kind = kind;
  T.V = V;
  T.s = std::sqrt(std::log1p(V * V));
  T.mu = -0.5 * T.s * T.s;
  if (kind == Marginal::WEIBULL && V > 0.0) {
    T.k = weibull_shape(V);
    T.lambda = 1.0 / std::tgamma(1.0 + 1.0 / T.k);
  }
  return {};
}

/* Multilinear interpolation of a grid field at a point, rescaled to unit variance.
   w[a] are the 2^dim weights of the cell's corner nodes (a bit b of a set: the upper
   node along dimension b), t[b] in [0,1] the point's position in the cell, h the grid
   spacing.  For a field of unit variance and correlation rho, the plain interpolant
   sum_a w_a g_a has the variance sum_a sum_b w_a w_b rho(|x_a - x_b|) < 1 between
   nodes; dividing by its square root makes the value at every point N(0,1) again. */
inline double interpolation_sd(Correlation c, double L, double h, int dim, const double *t)
{
  const int n = 1 << dim;
  double w[8];
  for (int a = 0; a < n; a++) {
    w[a] = 1.0;
    for (int b = 0; b < dim; b++) w[a] *= (a >> b & 1) ? t[b] : 1.0 - t[b];
  }
  double var = 0.0;
  for (int a = 0; a < n; a++)
    for (int b = 0; b < n; b++) {
      if (w[a] == 0.0 || w[b] == 0.0) continue;
      const int diff = a ^ b;
      int nd = 0;
      for (int d = 0; d < dim; d++) nd += diff >> d & 1;
      var += w[a] * w[b] * correlation(c, h * std::sqrt(double(nd)), L);
    }
  return std::sqrt(var);
}

}    // namespace cdem
#endif
