/* ----------------------------------------------------------------------
   Part of concrete-dem (LAMMPS styles for DEM fracture of concrete).
   Distributed under the GNU General Public License version 2, as LAMMPS
   itself; see the file LICENSE.

   concrete-dem: fix random/field (see fix_random_field.h)

   Spectral method (circulant embedding): the grid of spacing h covering the box
   is embedded in a periodic grid of at least twice the box in every direction,
   so that the minimum-image distance between two nodes of the box is their true
   distance.  With c the correlation sampled at the minimum-image distances from
   node 0, lambda = DFT(c) are the eigenvalues of the circulant covariance;
   Z = DFT(sqrt(lambda / N) (xi1 + i xi2)) with independent standard normal xi1,
   xi2 then has Re Z ~ N(0, C) exactly on the embedding (Dietrich & Newsam 1997).
   Negative eigenvalues (round-off, or a correlation the embedding cannot
   represent) are set to 0; their weight is reported (f_ID[4]).
------------------------------------------------------------------------- */

#include "fix_random_field.h"

#include "comm.h"
#include "domain.h"
#include "error.h"
#include "random_mars.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>

#if defined(FFT_FFTW3) && !defined(FFT_SINGLE)
#include <fftw3.h>
#define CDEM_HAVE_FFTW3 1
#endif

using namespace LAMMPS_NS;

static constexpr double MAX_FFT_POINTS = 6.7e7;    // ~1 GB of complex doubles on rank 0

/* ----------------------------------------------------------------------
   fix ID group random/field seed S correlation exponential|gaussian L cov V
       [marginal normal|lognormal|weibull] [spacing h] [file F]
------------------------------------------------------------------------- */

FixRandomField::FixRandomField(LAMMPS *_lmp, int narg, char **arg) :
    Fix(_lmp, narg, arg), seed(0), corr(cdem::Correlation::EXPONENTIAL), length(0.0),
    spacing(0.0), file(nullptr), generated(0), dim(3)
{
#ifndef CDEM_HAVE_FFTW3
  error->all(FLERR, "Fix random/field requires LAMMPS built with the KSPACE package and "
             "-DFFT=FFTW3 (double precision)");
#endif
  vector_flag = 1;
  size_vector = 4;
  global_freq = 1;
  extvector = 0;
  for (double &s : stats) s = 0.0;
  for (int d = 0; d < 3; d++) {
    nbox[d] = 1;
    lo[d] = 0.0;
  }

  int have_seed = 0, have_corr = 0, have_cov = 0;
  double cov = 0.0;
  cdem::Marginal kind = cdem::Marginal::LOGNORMAL;
  int iarg = 3;
  while (iarg < narg) {
    const std::string kw = arg[iarg];
    if (kw == "seed") {
      if (iarg + 2 > narg) utils::missing_cmd_args(FLERR, "fix random/field seed", error);
      seed = utils::inumeric(FLERR, arg[iarg + 1], false, lmp);
      if (seed <= 0 || seed > 900000000)
        error->all(FLERR, "Fix random/field: seed {} must be in 1..900000000", arg[iarg + 1]);
      have_seed = 1;
      iarg += 2;
    } else if (kw == "correlation") {
      if (iarg + 3 > narg) utils::missing_cmd_args(FLERR, "fix random/field correlation", error);
      const std::string c = arg[iarg + 1];
      if (c == "exponential") corr = cdem::Correlation::EXPONENTIAL;
      else if (c == "gaussian") corr = cdem::Correlation::GAUSSIAN;
      else
        error->all(FLERR, "Fix random/field: correlation {} unknown (exponential or gaussian)", c);
      length = utils::numeric(FLERR, arg[iarg + 2], false, lmp);
      if (!(length > 0.0))
        error->all(FLERR, "Fix random/field: correlation length L = {} must be > 0", arg[iarg + 2]);
      have_corr = 1;
      iarg += 3;
    } else if (kw == "cov") {
      if (iarg + 2 > narg) utils::missing_cmd_args(FLERR, "fix random/field cov", error);
      cov = utils::numeric(FLERR, arg[iarg + 1], false, lmp);
      have_cov = 1;
      iarg += 2;
    } else if (kw == "marginal") {
      if (iarg + 2 > narg) utils::missing_cmd_args(FLERR, "fix random/field marginal", error);
      const std::string m = arg[iarg + 1];
      if (m == "normal") kind = cdem::Marginal::NORMAL;
      else if (m == "lognormal") kind = cdem::Marginal::LOGNORMAL;
      else if (m == "weibull") kind = cdem::Marginal::WEIBULL;
      else
        error->all(FLERR, "Fix random/field: marginal {} unknown (normal, lognormal or weibull)", m);
      iarg += 2;
    } else if (kw == "spacing") {
      if (iarg + 2 > narg) utils::missing_cmd_args(FLERR, "fix random/field spacing", error);
      spacing = utils::numeric(FLERR, arg[iarg + 1], false, lmp);
      if (!(spacing > 0.0))
        error->all(FLERR, "Fix random/field: spacing h = {} must be > 0", arg[iarg + 1]);
      iarg += 2;
    } else if (kw == "file") {
      if (iarg + 2 > narg) utils::missing_cmd_args(FLERR, "fix random/field file", error);
      delete[] file;
      file = utils::strdup(arg[iarg + 1]);
      iarg += 2;
    } else {
      error->all(FLERR, "Fix random/field: unknown keyword {}", kw);
    }
  }
  if (!have_seed || !have_corr || !have_cov)
    error->all(FLERR, "Fix random/field needs seed, correlation and cov (missing: {}{}{})",
               have_seed ? "" : "seed ", have_corr ? "" : "correlation ", have_cov ? "" : "cov");
  const cdem::ParamError bad = cdem::make_marginal(kind, cov, marginal);
  if (!bad.ok()) error->all(FLERR, "Fix random/field: {}", bad.message());
  if (spacing == 0.0) spacing = 0.25 * length;
  if (spacing > length)
    error->all(FLERR, "Fix random/field: spacing h = {} must not exceed the correlation length "
               "L = {}: the grid must resolve the field", spacing, length);
}

FixRandomField::~FixRandomField()
{
  delete[] file;
}

/* ---------------------------------------------------------------------- */

void FixRandomField::init()
{
  if (!generated && marginal.V > 0.0) generate();
}

double FixRandomField::compute_vector(int i)
{
  if (!generated && marginal.V > 0.0) generate();
  return stats[i];
}

/* ---------------------------------------------------------------------- */

static int fft_size(int n)
{
  // smallest m >= n with no prime factor above 7 (fast FFTW sizes)
  for (int m = std::max(n, 2);; m++) {
    int r = m;
    for (int p : {2, 3, 5, 7})
      while (r % p == 0) r /= p;
    if (r == 1) return m;
  }
}

void FixRandomField::generate()
{
  dim = domain->dimension;
  double nfft_total = 1.0;
  int nfft[3] = {1, 1, 1};
  for (int d = 0; d < dim; d++) {
    const double len = domain->boxhi[d] - domain->boxlo[d];
    lo[d] = domain->boxlo[d];
    nbox[d] = static_cast<int>(std::ceil(len / spacing * (1.0 - 1e-12))) + 1;
    nbox[d] = std::max(nbox[d], 2);
    nfft[d] = fft_size(2 * nbox[d]);
    nfft_total *= nfft[d];
  }
  if (nfft_total > MAX_FFT_POINTS)
    error->all(FLERR, "Fix random/field: the grid of spacing h = {} needs {:.4g} FFT points "
               "(over {:.4g}): use a larger spacing", spacing, nfft_total, MAX_FFT_POINTS);
  const long nnodes = static_cast<long>(nbox[0]) * nbox[1] * nbox[2];
  g.assign(nnodes, 0.0);
  double negw = 0.0;

#ifdef CDEM_HAVE_FFTW3
  if (comm->me == 0) {
    const long N = static_cast<long>(nfft_total);
    auto *a = static_cast<fftw_complex *>(fftw_malloc(sizeof(fftw_complex) * N));
    if (!a) error->one(FLERR, "Fix random/field: cannot allocate {} FFT points", N);
    // FFTW is row-major with the last dimension fastest: pass (z, y, x)
    int n_rev[3];
    for (int d = 0; d < dim; d++) n_rev[d] = nfft[dim - 1 - d];
    fftw_plan plan = fftw_plan_dft(dim, n_rev, a, a, FFTW_FORWARD, FFTW_ESTIMATE);

    // first row of the circulant covariance: rho at the minimum-image distance
    for (long j = 0; j < N; j++) {
      long r = j;
      double d2 = 0.0;
      for (int d = 0; d < dim; d++) {
        const long i = r % nfft[d];
        r /= nfft[d];
        const double off = spacing * static_cast<double>(std::min<long>(i, nfft[d] - i));
        d2 += off * off;
      }
      a[j][0] = cdem::correlation(corr, std::sqrt(d2), length);
      a[j][1] = 0.0;
    }
    fftw_execute(plan);
    double wsum = 0.0;
    RanMars rng(lmp, seed);
    for (long j = 0; j < N; j++) {
      const double lam = a[j][0];
      wsum += std::fabs(lam);
      if (lam < 0.0) negw += -lam;
      const double amp = lam > 0.0 ? std::sqrt(lam / static_cast<double>(N)) : 0.0;
      const double xi1 = rng.gaussian(), xi2 = rng.gaussian();
      a[j][0] = amp * xi1;
      a[j][1] = amp * xi2;
    }
    negw = wsum > 0.0 ? negw / wsum : 0.0;
    fftw_execute(plan);
    for (long k = 0; k < nnodes; k++) {
      long r = k, j = 0, stride = 1;
      for (int d = 0; d < dim; d++) {
        const long i = r % nbox[d];
        r /= nbox[d];
        j += i * stride;
        stride *= nfft[d];
      }
      g[k] = a[j][0];
    }
    fftw_destroy_plan(plan);
    fftw_free(a);
  }
#endif
  // every rank gets rank 0's field: the same field for any number of ranks
  MPI_Bcast(g.data(), static_cast<int>(nnodes), MPI_DOUBLE, 0, world);
  MPI_Bcast(&negw, 1, MPI_DOUBLE, 0, world);

  double sum = 0.0, sum2 = 0.0;
  for (double v : g) {
    sum += v;
    sum2 += v * v;
  }
  const double mean = sum / nnodes;
  stats[0] = static_cast<double>(nnodes);
  stats[1] = mean;
  stats[2] = std::sqrt(std::max(0.0, sum2 / nnodes - mean * mean));
  stats[3] = negw;
  generated = 1;

  if (comm->me == 0) {
    utils::logmesg(lmp, "fix random/field {}: {} x {} x {} nodes of spacing {} over the box "
                   "(FFT {} x {} x {}), field mean {:.4g} sd {:.4g}, clipped spectral weight "
                   "{:.3g}\n", id, nbox[0], nbox[1], nbox[2], spacing, nfft[0], nfft[1],
                   nfft[2], stats[1], stats[2], negw);
    if (negw > 1e-6)
      error->warning(FLERR, "Fix random/field {}: {:.3g} of the spectral weight was negative "
                     "and set to 0: the field's covariance differs from the target by about "
                     "as much (a smaller spacing or a shorter correlation length helps)", id, negw);
  }
  if (file) write_file();
}

void FixRandomField::write_file() const
{
  if (comm->me != 0) return;
  FILE *fp = fopen(file, "w");
  if (!fp) error->one(FLERR, "Fix random/field: cannot open file {}: {}", file, utils::getsyserror());
  fmt::print(fp, "# fix random/field {}: seed {} correlation {} L {} cov {} spacing {}\n", id,
             seed, corr == cdem::Correlation::EXPONENTIAL ? "exponential" : "gaussian", length,
             marginal.V, spacing);
  fmt::print(fp, "# nodes {} {} {}\n# i j k x y z g m\n", nbox[0], nbox[1], nbox[2]);
  const long nnodes = static_cast<long>(nbox[0]) * nbox[1] * nbox[2];
  for (long k = 0; k < nnodes; k++) {
    const int i = k % nbox[0], j = (k / nbox[0]) % nbox[1], l = k / (static_cast<long>(nbox[0]) * nbox[1]);
    fmt::print(fp, "{} {} {} {:.10g} {:.10g} {:.10g} {:.12g} {:.12g}\n", i, j, l,
               lo[0] + i * spacing, lo[1] + j * spacing, dim == 3 ? lo[2] + l * spacing : 0.0,
               g[k], marginal(g[k]));
  }
  fclose(fp);
}

/* ---------------------------------------------------------------------- */

double FixRandomField::gaussian(const double *x)
{
  if (!generated) generate();
  int i0[3] = {0, 0, 0};
  double t[3] = {0.0, 0.0, 0.0};
  for (int d = 0; d < dim; d++) {
    // points outside the box at generation take the value at its boundary
    double u = (x[d] - lo[d]) / spacing;
    u = std::min(std::max(u, 0.0), static_cast<double>(nbox[d] - 1));
    int i = static_cast<int>(u);
    if (i > nbox[d] - 2) i = nbox[d] - 2;
    i0[d] = i;
    t[d] = u - i;
  }
  double v = 0.0;
  for (int a = 0; a < (1 << dim); a++) {
    double w = 1.0;
    long k = 0, stride = 1;
    for (int d = 0; d < dim; d++) {
      const int up = a >> d & 1;
      w *= up ? t[d] : 1.0 - t[d];
      k += (i0[d] + up) * stride;
      stride *= nbox[d];
    }
    if (w != 0.0) v += w * g[k];
  }
  return v / cdem::interpolation_sd(corr, length, spacing, dim, t);
}

double FixRandomField::multiplier(const double *x)
{
  if (marginal.V == 0.0) return 1.0;
  return marginal(gaussian(x));
}
