// The collisional kernel's restitution against eps at 1, 2, 4, 8 (and more) nodes per particle
// (docs/bsr.md, "collisional: measured"): two bodies meeting at a relative speed v_0, and one body
// on the fixed base, without gravity, integrated by CVODE (bdf_band, rtol 1e-10) until the contact
// has opened and stays open; the restitution is the ratio of the bodies' centre-of-mass velocities
// after and before. The reference is the closed form of a rigid pair (kernels/collisional.hpp),
// which equals eps by construction of the damping. Also printed: the contact time and the fraction
// of the kinetic energy left in the bodies' internal vibration.
//
//   build/bench/tapdecay_bsr_restitution [--rigidity R] [--nodes 1,2,4,8] > bench/results/...
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include "tapdecay/bsr/collisional.hpp"
#include "tapdecay/bsr/cvode.hpp"
#include "tapdecay/core/physics.hpp"

namespace {

using namespace tapdecay;
using namespace tapdecay::bsr;

struct Measured {
  double restitution = 0.0, contact_time = 0.0, vibration = 0.0;
};

// Integrates the free column (no gravity; the base at z_b, far below for the pair) from y until
// the contact of link `link` (or the base, link < 0) has closed and opened again, then returns
// the centre-of-mass velocities of the particles.
Measured collide(const CollisionalColumn& col, std::vector<double> y, double z_b, long link,
                 std::size_t per, double v0) {
  const BaseMotion base{z_b, 0.0, 0.0, 0.0};
  CvodeOptions opt;
  opt.rtol = 1e-10;
  opt.atol = 1e-15;
  opt.max_steps = 10'000'000;
  opt.upper_band = opt.lower_band = std::min<long>(3, static_cast<long>(y.size()) - 1);
  Cvode cv(
      y.size(),
      [&](double, std::span<const double> yy, std::span<double> yd) {
        return col.rhs(base, yy, yd);
      },
      opt);
  cv.initialize(0.0, y);
  const double h = col.spacing();
  auto overlap = [&](const std::vector<double>& s) {
    if (link < 0) return col.wall_overlap(base, s);
    const auto i = static_cast<std::size_t>(link);
    return h - (s[2 * i + 2] - s[2 * i]);
  };
  bool touched = false;
  double t = 0.0, t_in = 0.0, t_out = 0.0;
  while (t < 1.0) {
    t = cv.step(1.0, y);
    const double d = overlap(y);
    if (!touched && d > 0.0) touched = true, t_in = t;
    if (touched && d < 0.0) {
      t_out = t;
      break;
    }
  }
  // Centre-of-mass velocities and the kinetic energy relative to them (internal vibration, with
  // the internal potential energy as much again on average: reported as twice the kinetic part).
  const std::size_t bodies = col.nodes() / per;
  std::vector<double> v(bodies, 0.0);
  double internal = 0.0;
  for (std::size_t b = 0; b < bodies; ++b) {
    for (std::size_t i = 0; i < per; ++i) v[b] += y[2 * (b * per + i) + 1];
    v[b] /= static_cast<double>(per);
    for (std::size_t i = 0; i < per; ++i) {
      const double du = y[2 * (b * per + i) + 1] - v[b];
      internal += 0.5 * col.node_mass() * du * du;
    }
  }
  Measured m;
  const double mass = col.node_mass() * static_cast<double>(per);
  if (link < 0) {
    m.restitution = v[0] / v0;
    m.vibration = 2.0 * internal / (0.5 * mass * v0 * v0);
  } else {
    m.restitution = (v[1] - v[0]) / v0;
    m.vibration = 2.0 * internal / (0.25 * mass * v0 * v0);  // of the relative motion's energy
  }
  m.contact_time = t_out - t_in;
  return m;
}

Measured pair(const Collisional& k, std::size_t per, double v0) {
  const CollisionalColumn col(k, 2, per, 0.0);
  std::vector<double> y(col.size());
  const double h = col.spacing(), gap = 1e-3 * h;
  for (std::size_t i = 0; i < 2 * per; ++i) {
    y[2 * i] = (static_cast<double>(i) + 0.5) * h + (i >= per ? gap : 0.0);
    y[2 * i + 1] = i >= per ? -0.5 * v0 : 0.5 * v0;
  }
  return collide(col, y, -1.0, static_cast<long>(per) - 1, per, v0);
}

Measured wall(const Collisional& k, std::size_t per, double v0) {
  const CollisionalColumn col(k, 1, per, 0.0);
  std::vector<double> y(col.size());
  const double h = col.spacing(), gap = 1e-3 * h;
  for (std::size_t i = 0; i < per; ++i) {
    y[2 * i] = (static_cast<double>(i) + 0.5) * h + gap;
    y[2 * i + 1] = -v0;
  }
  return collide(col, y, 0.0, -1, per, v0);
}

std::vector<int> parse_list(const char* s) {
  std::vector<int> out;
  for (const char* p = s; *p;) {
    out.push_back(std::atoi(p));
    while (*p && *p != ',') ++p;
    if (*p == ',') ++p;
  }
  return out;
}

}  // namespace

int main(int argc, char** argv) {
  double rigidity = 30.0, tc = 1e-5;
  std::vector<int> nodes{1, 2, 4, 8};
  for (int i = 1; i + 1 < argc; i += 2) {
    if (!std::strcmp(argv[i], "--rigidity")) rigidity = std::atof(argv[i + 1]);
    if (!std::strcmp(argv[i], "--nodes")) nodes = parse_list(argv[i + 1]);
    if (!std::strcmp(argv[i], "--contact-time")) tc = std::atof(argv[i + 1]);
  }
  const double d = 0.005, m = sphere_mass(d, 7850.0), v0 = 1.0;
  std::printf(
      "# collisional kernel, steel d = 5 mm, t_c = %g s, rigidity R = %g, v_0 = %g m/s\n"
      "# eps nodes | pair: e e/eps-1 contact_time/t_c vibration | base: e e/eps-1 "
      "contact_time/t_c vibration\n",
      tc, rigidity, v0);
  for (double eps : {0.5, 0.9, 0.98, 1.0}) {
    auto p = Collisional::Parameters::from_material({m, d, eps, eps, tc});
    p.rigidity = rigidity;
    const Collisional k(p);
    for (int n : nodes) {
      const Measured a = pair(k, static_cast<std::size_t>(n), v0);
      const Measured b = wall(k, static_cast<std::size_t>(n), v0);
      std::printf("%5.2f %3d | %.6f %+.2e %.4f %.2e | %.6f %+.2e %.4f %.2e\n", eps, n,
                  a.restitution, a.restitution / eps - 1.0, a.contact_time / tc, a.vibration,
                  b.restitution, b.restitution / eps - 1.0, b.contact_time / tc, b.vibration);
    }
  }
  return 0;
}
