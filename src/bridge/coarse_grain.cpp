// Coarse-graining: kernels, the direct sums, the FFT path and time smoothing. Definitions and
// references in coarse_grain.hpp and docs/bridge.md.
#include "tapdecay/bridge/coarse_grain.hpp"

#include <fftw3.h>

#include <algorithm>
#include <cmath>
#include <mutex>
#include <numbers>
#include <stdexcept>

#include "tapdecay/bsr/grid/convolution.hpp"
#include "tapdecay/core/error.hpp"

namespace tapdecay::bridge {
namespace {

constexpr double kPi = std::numbers::pi;
constexpr double kGaussCut = 3.0;  // cutoff of the Gaussian in units of w

// Gauss-Legendre nodes and weights on [-1, 1] (Newton on P_n; Abramowitz & Stegun 25.4.29).
struct GaussLegendre {
  std::vector<double> x, w;
  explicit GaussLegendre(int n) : x(n), w(n) {
    for (int i = 0; i < n; ++i) {
      double z = std::cos(kPi * (i + 0.75) / (n + 0.5)), dp = 0.0;
      for (int it = 0; it < 100; ++it) {
        double p0 = 1.0, p1 = 0.0;
        for (int k = 1; k <= n; ++k) {
          const double p2 = p1;
          p1 = p0;
          p0 = ((2.0 * k - 1.0) * z * p1 - (k - 1.0) * p2) / k;
        }
        dp = n * (z * p0 - p1) / (z * z - 1.0);
        const double dz = p0 / dp;
        z -= dz;
        if (std::abs(dz) < 1e-16) break;
      }
      x[i] = z;
      w[i] = 2.0 / ((1.0 - z * z) * dp * dp);
    }
  }
  template <class F>
  double integrate(double a, double b, F f) const {
    const double h = 0.5 * (b - a), m = 0.5 * (a + b);
    double s = 0.0;
    for (std::size_t i = 0; i < x.size(); ++i) s += w[i] * f(m + h * x[i]);
    return s * h;
  }
};

const GaussLegendre& gauss_legendre_32() {
  static const GaussLegendre gl(32);
  return gl;
}

double lucy_cutoff_over_width(int dim) {
  // Per-axis variance of the Lucy kernel: 2 c^2/21 (1D), 5 c^2/56 (2D), c^2/12 (3D); see the
  // header and docs/bridge.md for the integrals.
  switch (dim) {
    case 1:
      return std::sqrt(21.0 / 2.0);
    case 2:
      return std::sqrt(56.0 / 5.0);
    default:
      return std::sqrt(12.0);
  }
}

}  // namespace

KernelShape parse_kernel_shape(std::string_view name) {
  if (name == "gaussian") return KernelShape::gaussian;
  if (name == "lucy") return KernelShape::lucy;
  throw InputError(
      {"coarse-graining kernel '" + std::string(name) + "': expected gaussian or lucy"});
}

std::vector<std::string> kernel_shape_names() {
  return {"gaussian", "lucy"};
}

std::string_view kernel_shape_name(KernelShape s) {
  return s == KernelShape::gaussian ? "gaussian" : "lucy";
}

Boundary parse_boundary(std::string_view name) {
  if (name == "none") return Boundary::none;
  if (name == "mirror_base") return Boundary::mirror_base;
  throw InputError(
      {"coarse-graining boundary '" + std::string(name) + "': expected none or mirror_base"});
}

std::string_view boundary_name(Boundary b) {
  return b == Boundary::none ? "none" : "mirror_base";
}

Kernel::Kernel(KernelShape shape, int dim, double width) : shape_(shape), dim_(dim), w_(width) {
  if (dim < 1 || dim > 3) throw InputError({"coarse-graining dimension must be 1, 2 or 3"});
  if (!(width > 0.0) || !std::isfinite(width))
    throw InputError({"coarse-graining width must be > 0"});
  if (shape == KernelShape::gaussian) {
    c_ = kGaussCut * w_;
    // Normalisation over the truncated ball r < 3w (integrals of exp(-r^2/2w^2) r^(D-1)).
    const double e = std::erf(kGaussCut / std::sqrt(2.0)),
                 t = std::exp(-0.5 * kGaussCut * kGaussCut);
    if (dim == 1) a_ = 1.0 / (std::sqrt(2.0 * kPi) * w_ * e);
    if (dim == 2) a_ = 1.0 / (2.0 * kPi * w_ * w_ * (1.0 - t));
    if (dim == 3)
      a_ = 1.0 /
           (std::pow(2.0 * kPi, 1.5) * w_ * w_ * w_ * (e - std::sqrt(2.0 / kPi) * kGaussCut * t));
  } else {
    c_ = lucy_cutoff_over_width(dim) * w_;
    if (dim == 1) a_ = 5.0 / (4.0 * c_);
    if (dim == 2) a_ = 5.0 / (kPi * c_ * c_);
    if (dim == 3) a_ = 105.0 / (16.0 * kPi * c_ * c_ * c_);
  }
  if (dim > 1) {
    // Table of the marginal's CDF: Gauss-Legendre integrals over each interval, normalised so
    // that the last entry is exactly 1 (profiles then conserve mass to round-off).
    const int n = 2048;
    table_step_ = 2.0 * c_ / n;
    cdf_table_.assign(n + 1, 0.0);
    pdf_table_.assign(n + 1, 0.0);
    const GaussLegendre& gl = gauss_legendre_32();
    for (int i = 0; i < n; ++i) {
      const double a = -c_ + i * table_step_, b = a + table_step_;
      cdf_table_[i + 1] =
          cdf_table_[i] + gl.integrate(a, b, [&](double z) { return marginal_direct(z); });
    }
    const double total = cdf_table_[n];
    for (int i = 0; i <= n; ++i) {
      cdf_table_[i] /= total;
      pdf_table_[i] = marginal_direct(-c_ + i * table_step_) / total;
    }
    cdf_table_[n] = 1.0;
  }
}

double Kernel::operator()(double r) const {
  r = std::abs(r);
  if (r >= c_) return 0.0;
  if (shape_ == KernelShape::gaussian) return a_ * std::exp(-0.5 * r * r / (w_ * w_));
  const double u = r / c_;
  return a_ * (1.0 + 3.0 * u) * (1.0 - u) * (1.0 - u) * (1.0 - u);
}

double Kernel::derivative(double r) const {
  r = std::abs(r);
  if (r >= c_) return 0.0;
  if (shape_ == KernelShape::gaussian) return -r / (w_ * w_) * (*this)(r);
  const double u = r / c_;
  return a_ / c_ * (-12.0 * u + 24.0 * u * u - 12.0 * u * u * u);
}

double Kernel::second_derivative(double r) const {
  r = std::abs(r);
  if (r >= c_) return 0.0;
  if (shape_ == KernelShape::gaussian) return (r * r / (w_ * w_) - 1.0) / (w_ * w_) * (*this)(r);
  const double u = r / c_;
  return a_ / (c_ * c_) * (-12.0 + 48.0 * u - 36.0 * u * u);
}

// d^2 phi/dx_a^2 = phi'' x_a^2/r^2 + (phi'/r)(1 - x_a^2/r^2), a convex combination of phi'' and
// phi'/r, so its sup is the larger of their sups: A/w^2 for the Gaussian (both at r = 0) and
// 12 C_D/c^2 for Lucy (phi'/r = -12 C (1-u)^2/c^2 and phi'' = C (-12 + 48u - 36u^2)/c^2, at u = 0).
double Kernel::max_second_derivative() const {
  return shape_ == KernelShape::gaussian ? a_ / (w_ * w_) : 12.0 * a_ / (c_ * c_);
}

// sup |phi'|: A e^(-1/2)/w at r = w (Gaussian); 16 C/(9 c) at u = 1/3 (Lucy).
double Kernel::max_gradient() const {
  return shape_ == KernelShape::gaussian ? a_ * std::exp(-0.5) / w_ : 16.0 * a_ / (9.0 * c_);
}

double Kernel::cutoff_jump() const {
  return shape_ == KernelShape::gaussian ? a_ * std::exp(-0.5 * kGaussCut * kGaussCut) : 0.0;
}

double Kernel::marginal_direct(double z) const {
  z = std::abs(z);
  if (z >= c_) return 0.0;
  if (dim_ == 1) return (*this)(z);
  if (dim_ == 3) {
    // Integral over the disc of radius sqrt(c^2 - z^2): closed forms.
    if (shape_ == KernelShape::gaussian)
      return 2.0 * kPi * w_ * w_ * a_ *
             (std::exp(-0.5 * z * z / (w_ * w_)) - std::exp(-0.5 * kGaussCut * kGaussCut));
    const double a = z / c_, a2 = a * a;
    return kPi * c_ * c_ * a_ * (0.2 - a2 + 3.0 * a2 * a2 - 3.2 * a2 * a2 * a + a2 * a2 * a2);
  }
  // 2D: over the chord |x| < sqrt(c^2 - z^2).
  const double half = std::sqrt(c_ * c_ - z * z);
  if (shape_ == KernelShape::gaussian)
    return a_ * std::sqrt(2.0 * kPi) * w_ * std::exp(-0.5 * z * z / (w_ * w_)) *
           std::erf(half / (std::sqrt(2.0) * w_));
  return 2.0 * gauss_legendre_32().integrate(
                   0.0, half, [&](double x) { return (*this)(std::sqrt(z * z + x * x)); });
}

double Kernel::marginal(double z) const {
  if (dim_ == 1) return (*this)(z);
  if (std::abs(z) >= c_) return 0.0;
  return marginal_direct(z);
}

double Kernel::marginal_cdf(double z) const {
  if (z <= -c_) return 0.0;
  if (z >= c_) return 1.0;
  if (dim_ == 1) {
    if (shape_ == KernelShape::gaussian) {
      const double e = std::erf(kGaussCut / std::sqrt(2.0));
      return 0.5 * (1.0 + std::erf(z / (std::sqrt(2.0) * w_)) / e);
    }
    // Integral of (5/4)(1 - 6u^2 + 8u^3 - 3u^4) du from 0 to |u|.
    const double a = std::abs(z) / c_;
    const double g = 1.25 * (a - 2.0 * a * a * a + 2.0 * a * a * a * a - 0.6 * a * a * a * a * a);
    return z < 0 ? 0.5 - g : 0.5 + g;
  }
  // Cubic Hermite on the table (values and exact derivatives).
  const double s = (z + c_) / table_step_;
  const std::size_t n = cdf_table_.size() - 1;
  const std::size_t i = std::min(static_cast<std::size_t>(s), n - 1);
  const double t = s - static_cast<double>(i), h = table_step_;
  const double t2 = t * t, t3 = t2 * t;
  return (2 * t3 - 3 * t2 + 1) * cdf_table_[i] + (t3 - 2 * t2 + t) * h * pdf_table_[i] +
         (-2 * t3 + 3 * t2) * cdf_table_[i + 1] + (t3 - t2) * h * pdf_table_[i + 1];
}

std::size_t UniformGrid::size() const {
  std::size_t n = 1;
  for (int a = 0; a < dim; ++a) n *= count[a];
  return n;
}

std::array<double, 3> UniformGrid::node(std::size_t flat) const {
  std::array<double, 3> x{};
  for (int a = dim - 1; a >= 0; --a) {
    x[a] = origin[a] + static_cast<double>(flat % count[a]) * spacing[a];
    flat /= count[a];
  }
  return x;
}

namespace {

void check_particles(const Particles& p, int dim) {
  if (p.dim != dim)
    throw InputError({"coarse-graining: particles are " + std::to_string(p.dim) +
                      "D, the kernel or grid " + std::to_string(dim) + "D"});
  if (p.x.size() != p.size() * dim || p.v.size() != p.size() * dim)
    throw InputError({"coarse-graining: x and v must hold D values per particle"});
}

double mean_mass(const Particles& p) {
  double s = 0.0;
  for (double m : p.m) s += m;
  return p.size() ? s / static_cast<double>(p.size()) : 0.0;
}

Fields empty_fields(int dim, std::size_t n, double floor) {
  Fields f;
  f.dim = dim;
  f.points = n;
  f.density.assign(n, 0.0);
  f.momentum.assign(n * dim, 0.0);
  f.velocity.assign(n * dim, 0.0);
  f.kinetic_stress.assign(n * dim * dim, 0.0);
  f.granular_temperature.assign(n, 0.0);
  f.density_floor = floor;
  return f;
}

// V = j/rho where rho >= floor, else 0 (the documented empty-region convention).
void derive_velocity(Fields& f) {
  const int d = f.dim;
  for (std::size_t k = 0; k < f.points; ++k)
    for (int a = 0; a < d; ++a)
      f.velocity[k * d + a] =
          f.density[k] >= f.density_floor ? f.momentum[k * d + a] / f.density[k] : 0.0;
}

// T = tr(sigma)/(D rho) where rho >= floor, else 0.
void derive_temperature(Fields& f) {
  const int d = f.dim;
  for (std::size_t k = 0; k < f.points; ++k) {
    double tr = 0.0;
    for (int a = 0; a < d; ++a) tr += f.kinetic_stress[(k * d + a) * d + a];
    f.granular_temperature[k] = f.density[k] >= f.density_floor ? tr / (d * f.density[k]) : 0.0;
  }
}

// Calls body(x) with the position of particle i and, with mirror_base, with that of its image
// below the base (z -> 2 z_b - z; the image carries the particle's mass and velocity).
template <class Body>
void for_particle_and_image(const Particles& p, std::size_t i, const CgOptions& o, Body&& body) {
  const int d = p.dim;
  std::array<double, 3> pos{};
  for (int a = 0; a < d; ++a) pos[a] = p.x[i * d + a];
  body(pos);
  if (o.boundary == Boundary::mirror_base) {
    pos[d - 1] = 2.0 * o.base - pos[d - 1];
    body(pos);
  }
}

// The two passes shared by every evaluation: `visit(pos, add)` calls add(k, weight) for each
// point k that the source at pos (a particle or its image) reaches. Pass 1 sums rho and j; pass 2
// the kinetic stress about each point's own V (exact form, no cancellation).
template <class Visit>
Fields accumulate(const Particles& p, std::size_t n, double floor, const CgOptions& o,
                  Visit visit) {
  const int d = p.dim;
  Fields f = empty_fields(d, n, floor);
  for (std::size_t i = 0; i < p.size(); ++i) {
    const double m = p.m[i];
    const double* v = &p.v[i * d];
    for_particle_and_image(p, i, o, [&](const std::array<double, 3>& x) {
      visit(x, [&](std::size_t k, double w) {
        f.density[k] += m * w;
        for (int a = 0; a < d; ++a) f.momentum[k * d + a] += m * v[a] * w;
      });
    });
  }
  derive_velocity(f);
  for (std::size_t i = 0; i < p.size(); ++i) {
    const double m = p.m[i];
    const double* v = &p.v[i * d];
    for_particle_and_image(p, i, o, [&](const std::array<double, 3>& x) {
      visit(x, [&](std::size_t k, double w) {
        const double* V = &f.velocity[k * d];
        for (int a = 0; a < d; ++a)
          for (int b = 0; b < d; ++b)
            f.kinetic_stress[(k * d + a) * d + b] += m * w * (v[a] - V[a]) * (v[b] - V[b]);
      });
    });
  }
  derive_temperature(f);
  return f;
}

double default_floor(const Particles& p, double peak, const CgOptions& o) {
  return o.density_floor > 0.0 ? o.density_floor : 1e-12 * mean_mass(p) * peak;
}

}  // namespace

Fields profile_cells(const Particles& p, const Kernel& k, std::span<const double> edges,
                     const CgOptions& o) {
  check_particles(p, k.dim());
  if (edges.size() < 2) throw InputError({"coarse-graining: a profile needs at least 2 edges"});
  for (std::size_t i = 1; i < edges.size(); ++i)
    if (!(edges[i] > edges[i - 1]))
      throw InputError({"coarse-graining: cell edges must increase strictly"});
  const int d = p.dim;
  const std::size_t n = edges.size() - 1;
  const double c = k.cutoff(), lat = o.lateral_area;
  const bool mirror = o.boundary == Boundary::mirror_base;
  const double floor = default_floor(p, k.marginal(0.0) / lat, o);
  return accumulate(p, n, floor, o, [&](const std::array<double, 3>& x, auto&& add) {
    const double z = x[d - 1];
    // First cell whose upper edge lies above z - c.
    std::size_t j = static_cast<std::size_t>(std::upper_bound(edges.begin(), edges.end(), z - c) -
                                             edges.begin());
    j = j == 0 ? 0 : j - 1;
    auto clip = [&](double e) { return mirror ? std::max(e, o.base) : e; };
    double f_lo = k.marginal_cdf(clip(edges[j]) - z);
    for (; j < n && edges[j] < z + c; ++j) {
      const double f_hi = k.marginal_cdf(clip(edges[j + 1]) - z);
      const double w = (f_hi - f_lo) / ((edges[j + 1] - edges[j]) * lat);
      f_lo = f_hi;
      if (w != 0.0) add(j, w);
    }
  });
}

Fields profile_points(const Particles& p, const Kernel& k, std::span<const double> z,
                      const CgOptions& o) {
  check_particles(p, k.dim());
  const int d = p.dim;
  const double c = k.cutoff(), lat = o.lateral_area;
  const bool mirror = o.boundary == Boundary::mirror_base;
  const double floor = default_floor(p, k.marginal(0.0) / lat, o);
  return accumulate(p, z.size(), floor, o, [&](const std::array<double, 3>& x, auto&& add) {
    const double zs = x[d - 1];
    for (std::size_t j = 0; j < z.size(); ++j) {
      if (std::abs(z[j] - zs) >= c || (mirror && z[j] < o.base)) continue;
      add(j, k.marginal(z[j] - zs) / lat);
    }
  });
}

namespace {

void check_grid(const Kernel& k, const UniformGrid& g) {
  if (g.dim != k.dim()) throw InputError({"coarse-graining: grid and kernel dimensions differ"});
  for (int a = 0; a < g.dim; ++a)
    if (!(g.spacing[a] > 0.0) || g.count[a] == 0)
      throw InputError({"coarse-graining: grid spacing must be > 0 and counts >= 1"});
}

}  // namespace

Fields grid_fields(const Particles& p, const Kernel& k, const UniformGrid& g, const CgOptions& o) {
  check_particles(p, k.dim());
  check_grid(k, g);
  const int d = p.dim;
  const double c = k.cutoff();
  const bool mirror = o.boundary == Boundary::mirror_base;
  const double floor = default_floor(p, k(0.0), o);
  return accumulate(p, g.size(), floor, o, [&](const std::array<double, 3>& x, auto&& add) {
    // Node index box within c of x on each axis (unused axes: [0, 0]).
    std::array<long, 3> lo{0, 0, 0}, hi{0, 0, 0};
    for (int a = 0; a < d; ++a) {
      lo[a] = std::max(0L, static_cast<long>(std::ceil((x[a] - c - g.origin[a]) / g.spacing[a])));
      hi[a] = std::min(static_cast<long>(g.count[a]) - 1,
                       static_cast<long>(std::floor((x[a] + c - g.origin[a]) / g.spacing[a])));
      if (lo[a] > hi[a]) return;
    }
    const long n1 = d > 1 ? static_cast<long>(g.count[1]) : 1;
    const long n2 = d > 2 ? static_cast<long>(g.count[2]) : 1;
    for (long i0 = lo[0]; i0 <= hi[0]; ++i0)
      for (long i1 = lo[1]; i1 <= hi[1]; ++i1)
        for (long i2 = lo[2]; i2 <= hi[2]; ++i2) {
          const std::array<long, 3> idx{i0, i1, i2};
          double r2 = 0.0, zn = 0.0;
          for (int a = 0; a < d; ++a) {
            const double xa = g.origin[a] + static_cast<double>(idx[a]) * g.spacing[a];
            r2 += (xa - x[a]) * (xa - x[a]);
            if (a == d - 1) zn = xa;
          }
          if (mirror && zn < o.base) continue;
          const double w = k(std::sqrt(r2));
          if (w != 0.0) add(static_cast<std::size_t>((i0 * n1 + i1) * n2 + i2), w);
        }
  });
}

double fft_error_bound(const Kernel& k, const UniformGrid& g) {
  double smooth = 0.0, diag2 = 0.0;
  for (int a = 0; a < g.dim; ++a) {
    smooth += g.spacing[a] * g.spacing[a] / 8.0 * k.max_second_derivative();
    diag2 += g.spacing[a] * g.spacing[a];
  }
  if (k.cutoff_jump() == 0.0) return smooth;
  // A cell straddling the cutoff: multilinear interpolation stays within the values at its
  // vertices, all in [0, phi(c - diag)], and so does phi on the cell.
  const double diag = std::sqrt(diag2);
  const double straddle = diag < k.cutoff() ? k(k.cutoff() - diag) : k(0.0);
  return std::max(smooth, straddle);
}

namespace {

// FFTW's planner is not thread-safe and sweeps run engines in threads: one mutex for the whole
// program, shared with the continuum's kernel sums.
using bsr::grid::fftw_planner_mutex;

// The zero-padded box of the FFT path: P = K + 1 nodes per side, K = ceil(c/h), so that outputs
// never see the circular wrap, and a source whose cloud-in-cell nodes fall outside the padded box
// is farther than c from every output node (docs/bridge.md, "The FFT path and its error bound").
struct FftBox {
  int dim = 1;
  std::array<long, 3> reach{0, 0, 0}, pad{0, 0, 0}, len{1, 1, 1};  // K, P, padded node counts
  std::size_t total = 0;                                           // real values
  std::size_t ctotal = 0;  // complex values of the r2c transform (the last axis len/2 + 1)

  FftBox(const Kernel& k, const UniformGrid& g) : dim(g.dim) {
    for (int a = 0; a < dim; ++a) {
      reach[a] = static_cast<long>(std::ceil(k.cutoff() / g.spacing[a]));
      pad[a] = reach[a] + 1;
      len[a] = static_cast<long>(g.count[a]) + 2 * pad[a];
    }
    total = static_cast<std::size_t>(len[0] * len[1] * len[2]);
    const long half = len[dim - 1] / 2 + 1;
    ctotal = total / static_cast<std::size_t>(len[dim - 1]) * half;
  }
  std::size_t flat(long i0, long i1, long i2) const {
    return static_cast<std::size_t>((i0 * len[1] + i1) * len[2] + i2);
  }
};

// The mass-weighted mean velocity of all particles: the FFT path deposits velocities relative to
// it, which keeps sigma = S - j j/rho free of the cancellation of a fast bed.
std::vector<double> mean_velocity(const Particles& p) {
  const int d = p.dim;
  std::vector<double> vref(d, 0.0);
  double mtot = 0.0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    mtot += p.m[i];
    for (int a = 0; a < d; ++a) vref[a] += p.m[i] * p.v[i * d + a];
  }
  for (int a = 0; a < d; ++a) vref[a] = mtot > 0 ? vref[a] / mtot : 0.0;
  return vref;
}

// The moments a source deposits: mass, momentum' and second moment' (upper triangle), the primes
// relative to vref; 1 + D + D (D + 1)/2 values.
int moment_count(int d) {
  return 1 + d + d * (d + 1) / 2;
}

void source_moments(const double* v, double m, const std::vector<double>& vref,
                    std::vector<double>& q) {
  const int d = static_cast<int>(vref.size());
  q[0] = m;
  for (int a = 0; a < d; ++a) q[1 + a] = m * (v[a] - vref[a]);
  int s = 1 + d;
  for (int a = 0; a < d; ++a)
    for (int b = a; b < d; ++b) q[s++] = m * (v[a] - vref[a]) * (v[b] - vref[b]);
}

// Adds q at x to the 2^D nodes around it with multilinear (cloud-in-cell) weights; a source
// whose nodes fall outside the padded box is dropped (exact, FftBox).
void deposit_cloud_in_cell(std::vector<std::vector<double>>& dep, const FftBox& box,
                           const UniformGrid& g, const double* x, const std::vector<double>& q) {
  const int d = box.dim;
  std::array<long, 3> base{0, 0, 0};
  std::array<double, 3> frac{0, 0, 0};
  for (int a = 0; a < d; ++a) {
    const double t = (x[a] - g.origin[a]) / g.spacing[a] + static_cast<double>(box.pad[a]);
    const double fl = std::floor(t);
    if (fl < 0.0 || fl + 1.0 > static_cast<double>(box.len[a] - 1)) return;
    base[a] = static_cast<long>(fl);
    frac[a] = t - fl;
  }
  for (int corner = 0; corner < (1 << d); ++corner) {
    std::array<long, 3> idx{0, 0, 0};
    double w = 1.0;
    for (int a = 0; a < d; ++a) {
      const int up = (corner >> a) & 1;
      idx[a] = base[a] + up;
      w *= up ? frac[a] : 1.0 - frac[a];
    }
    const std::size_t f = box.flat(idx[0], idx[1], idx[2]);
    for (std::size_t s = 0; s < q.size(); ++s) dep[s][f] += w * q[s];
  }
}

// The moments of every source (particles and, with mirror_base, their images) on the padded box.
std::vector<std::vector<double>> deposit_moments(const Particles& p, const FftBox& box,
                                                 const UniformGrid& g,
                                                 const std::vector<double>& vref,
                                                 const CgOptions& o) {
  const int n_fields = moment_count(p.dim);
  std::vector<std::vector<double>> dep(n_fields, std::vector<double>(box.total, 0.0));
  std::vector<double> q(n_fields);
  for (std::size_t i = 0; i < p.size(); ++i) {
    source_moments(&p.v[i * p.dim], p.m[i], vref, q);
    for_particle_and_image(p, i, o, [&](const std::array<double, 3>& x) {
      deposit_cloud_in_cell(dep, box, g, x.data(), q);
    });
  }
  return dep;
}

// The kernel sampled at node offsets within its reach, stored with wrap-around.
std::vector<double> sampled_kernel(const Kernel& k, const UniformGrid& g, const FftBox& box) {
  const int d = box.dim;
  const std::array<long, 3>& kk = box.reach;
  const std::array<long, 3>& len = box.len;
  std::vector<double> kern(box.total, 0.0);
  for (long q0 = -kk[0]; q0 <= kk[0]; ++q0)
    for (long q1 = -kk[1]; q1 <= kk[1]; ++q1)
      for (long q2 = -kk[2]; q2 <= kk[2]; ++q2) {
        const std::array<long, 3> qq{q0, q1, q2};
        double r2 = 0.0;
        for (int a = 0; a < d; ++a) {
          const double s = static_cast<double>(qq[a]) * g.spacing[a];
          r2 += s * s;
        }
        const long w0 = (q0 + len[0]) % len[0], w1 = (q1 + len[1]) % len[1],
                   w2 = (q2 + len[2]) % len[2];
        kern[box.flat(w0, w1, w2)] = k(std::sqrt(r2));
      }
  return kern;
}

// Circular convolution of fields on the padded box with one kernel, by FFTW r2c/c2r transforms
// (buffers and plans owned here; the planner calls are serialised).
class FftConvolver {
 public:
  FftConvolver(const FftBox& box, const std::vector<double>& kernel) : box_(box) {
    spec_ = fftw_alloc_complex(box.ctotal);
    kspec_ = fftw_alloc_complex(box.ctotal);
    real_ = fftw_alloc_real(box.total);
    if (!spec_ || !kspec_ || !real_) {
      free_buffers();
      throw std::runtime_error("coarse-graining FFT: out of memory");
    }
    int dims[3];
    for (int a = 0; a < box.dim; ++a) dims[a] = static_cast<int>(box.len[a]);
    {
      std::lock_guard<std::mutex> lock(fftw_planner_mutex());
      fwd_ = fftw_plan_dft_r2c(box.dim, dims, real_, spec_, FFTW_ESTIMATE);
      bwd_ = fftw_plan_dft_c2r(box.dim, dims, spec_, real_, FFTW_ESTIMATE);
    }
    std::copy(kernel.begin(), kernel.end(), real_);
    fftw_execute_dft_r2c(fwd_, real_, kspec_);
  }
  ~FftConvolver() {
    {
      std::lock_guard<std::mutex> lock(fftw_planner_mutex());
      fftw_destroy_plan(fwd_);
      fftw_destroy_plan(bwd_);
    }
    free_buffers();
  }
  FftConvolver(const FftConvolver&) = delete;
  FftConvolver& operator=(const FftConvolver&) = delete;

  // field := kernel * field (normalised: FFTW's transforms are unscaled).
  void convolve(std::vector<double>& field) {
    const double scale = 1.0 / static_cast<double>(box_.total);
    std::copy(field.begin(), field.end(), real_);
    fftw_execute_dft_r2c(fwd_, real_, spec_);
    for (std::size_t i = 0; i < box_.ctotal; ++i) {
      const double re = spec_[i][0] * kspec_[i][0] - spec_[i][1] * kspec_[i][1];
      const double im = spec_[i][0] * kspec_[i][1] + spec_[i][1] * kspec_[i][0];
      spec_[i][0] = re * scale;
      spec_[i][1] = im * scale;
    }
    fftw_execute_dft_c2r(bwd_, spec_, real_);  // c2r destroys its input: spec is rebuilt each pass
    std::copy(real_, real_ + box_.total, field.begin());
  }

 private:
  void free_buffers() { fftw_free(spec_), fftw_free(kspec_), fftw_free(real_); }
  const FftBox& box_;
  fftw_complex* spec_ = nullptr;
  fftw_complex* kspec_ = nullptr;
  double* real_ = nullptr;
  fftw_plan fwd_ = nullptr, bwd_ = nullptr;
};

// Fields at the output nodes from the convolved moments: V = Vref + j'/rho and
// sigma = S' - j' j'/rho where rho >= floor; else V = 0 and
// sigma = sum m v v phi = S' + Vref j' + j' Vref + rho Vref Vref.
Fields read_back(const std::vector<std::vector<double>>& dep, const std::vector<double>& vref,
                 const UniformGrid& g, const FftBox& box, double floor, const CgOptions& o) {
  const int d = g.dim;
  const bool mirror = o.boundary == Boundary::mirror_base;
  const std::size_t n = g.size();
  Fields f = empty_fields(d, n, floor);
  for (std::size_t node = 0; node < n; ++node) {
    std::array<long, 3> idx{0, 0, 0};
    std::size_t r = node;
    for (int a = d - 1; a >= 0; --a) {
      idx[a] = static_cast<long>(r % g.count[a]) + box.pad[a];
      r /= g.count[a];
    }
    if (mirror &&
        g.origin[d - 1] + static_cast<double>(idx[d - 1] - box.pad[d - 1]) * g.spacing[d - 1] <
            o.base)
      continue;
    const std::size_t src = box.flat(idx[0], idx[1], idx[2]);
    const double rho = dep[0][src];
    f.density[node] = rho;
    const bool filled = rho >= floor;
    std::array<double, 3> jp{};
    for (int a = 0; a < d; ++a) {
      jp[a] = dep[1 + a][src];
      f.momentum[node * d + a] = jp[a] + rho * vref[a];
      f.velocity[node * d + a] = filled ? vref[a] + jp[a] / rho : 0.0;
    }
    int s = 1 + d;
    for (int a = 0; a < d; ++a)
      for (int b = a; b < d; ++b, ++s) {
        const double sp = dep[s][src];
        const double sig = filled
                               ? sp - jp[a] * jp[b] / rho
                               : sp + vref[a] * jp[b] + jp[a] * vref[b] + rho * vref[a] * vref[b];
        f.kinetic_stress[(node * d + a) * d + b] = sig;
        f.kinetic_stress[(node * d + b) * d + a] = sig;
      }
  }
  derive_temperature(f);
  return f;
}

}  // namespace

Fields grid_fields_fft(const Particles& p, const Kernel& k, const UniformGrid& g,
                       const CgOptions& o) {
  check_particles(p, k.dim());
  check_grid(k, g);
  const double floor = default_floor(p, k(0.0), o);
  const FftBox box(k, g);
  const std::vector<double> vref = mean_velocity(p);
  std::vector<std::vector<double>> dep = deposit_moments(p, box, g, vref, o);
  {
    FftConvolver conv(box, sampled_kernel(k, g, box));
    for (std::vector<double>& field : dep) conv.convolve(field);
  }
  return read_back(dep, vref, g, box, floor, o);
}

std::vector<Fields> time_smooth(std::span<const Fields> series, std::span<const double> times,
                                double tau) {
  if (series.size() != times.size())
    throw InputError({"coarse-graining: one time per snapshot is needed for time smoothing"});
  std::vector<Fields> out(series.begin(), series.end());
  if (!(tau > 0.0) || series.empty()) return out;
  const int d = series[0].dim;
  const std::size_t n = series[0].points;
  for (const Fields& f : series)
    if (f.dim != d || f.points != n)
      throw InputError({"coarse-graining: time smoothing needs snapshots on one grid"});
  // Raw second moments S = sigma + j j/rho (sigma itself where rho < floor, V = 0 there).
  std::vector<std::vector<double>> raw(series.size());
  for (std::size_t s = 0; s < series.size(); ++s) {
    const Fields& f = series[s];
    raw[s] = f.kinetic_stress;
    for (std::size_t k = 0; k < n; ++k)
      if (f.density[k] >= f.density_floor)
        for (int a = 0; a < d; ++a)
          for (int b = 0; b < d; ++b)
            raw[s][(k * d + a) * d + b] +=
                f.momentum[k * d + a] * f.momentum[k * d + b] / f.density[k];
  }
  for (std::size_t t = 0; t < series.size(); ++t) {
    Fields& f = out[t];
    std::fill(f.density.begin(), f.density.end(), 0.0);
    std::fill(f.momentum.begin(), f.momentum.end(), 0.0);
    std::fill(f.kinetic_stress.begin(), f.kinetic_stress.end(), 0.0);
    double wsum = 0.0;
    for (std::size_t s = 0; s < series.size(); ++s) {
      const double dt = times[s] - times[t];
      if (std::abs(dt) > 3.0 * tau * (1.0 + 1e-12)) continue;  // round-off at the edge
      const double w = std::exp(-0.5 * dt * dt / (tau * tau));
      wsum += w;
      for (std::size_t k = 0; k < n; ++k) f.density[k] += w * series[s].density[k];
      for (std::size_t k = 0; k < n * d; ++k) f.momentum[k] += w * series[s].momentum[k];
      for (std::size_t k = 0; k < n * d * d; ++k) f.kinetic_stress[k] += w * raw[s][k];
    }
    for (double& x : f.density) x /= wsum;
    for (double& x : f.momentum) x /= wsum;
    for (double& x : f.kinetic_stress) x /= wsum;
    derive_velocity(f);
    for (std::size_t k = 0; k < n; ++k)
      if (f.density[k] >= f.density_floor)
        for (int a = 0; a < d; ++a)
          for (int b = 0; b < d; ++b)
            f.kinetic_stress[(k * d + a) * d + b] -=
                f.momentum[k * d + a] * f.momentum[k * d + b] / f.density[k];
    derive_temperature(f);
  }
  return out;
}

}  // namespace tapdecay::bridge
