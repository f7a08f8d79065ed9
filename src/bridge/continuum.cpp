// A continuum run from a coarse-grained DEM state; see continuum.hpp.
#include "tapdecay/bridge/continuum.hpp"

#include <algorithm>
#include <cmath>
#include <variant>

#include "tapdecay/bsr/cvode.hpp"
#include "tapdecay/bsr/kernels.hpp"
#include "tapdecay/core/error.hpp"
#include "tapdecay/core/physics.hpp"

namespace tapdecay::bridge {
namespace {

std::size_t first_at_or_after(const std::vector<double>& t, double t0) {
  for (std::size_t i = 0; i < t.size(); ++i)
    if (t[i] >= t0 - 1e-12) return i;
  return t.size();
}

template <class K>
void run_column(const bsr::EulerianColumn<K>& col, const CgSeries& dem, const core::Waveform& tap,
                std::size_t i0, std::size_t i1, const ContinuumStart& s, double mass_total,
                ContinuumComparison& out) {
  const std::size_t n = col.cells(), n_cg = dem.edges.size() - 1;
  std::vector<double> y(2 * n, 0.0);
  const Fields& f0 = dem.fields[i0];
  for (std::size_t k = 0; k < n_cg; ++k) {
    y[2 * k] = f0.density[k];
    y[2 * k + 1] = f0.momentum[k];
  }
  // Tolerances as eulerian.hpp asks: atol on rho well below the vacuum floor, on q below the floor
  // times a velocity scale (1 m/s); rho >= 0 as CVODE constraints with outputs on accepted steps.
  const double rho_vac = col.grid().vacuum_density;
  bsr::CvodeOptions opt;
  opt.rtol = s.rtol;
  opt.atol_vector = col.absolute_tolerances(1e-2 * rho_vac, 1e-2 * rho_vac);
  opt.constraints = col.constraints();
  opt.stop_at_output = true;
  opt.upper_band = opt.lower_band = col.band();
  opt.max_steps = 10'000'000;
  auto base = [&](double t) {
    const bool tapping = t <= tap.end_time();
    return bsr::BaseMotion{base_position(tap, t), tapping ? tap.velocity(t) : 0.0};
  };
  bsr::Cvode* self = nullptr;
  bsr::Cvode cv(
      col.size(),
      [&](double t, std::span<const double> yy, std::span<double> yd) {
        const int rc = col.rhs(base(t), yy, yd);
        if (rc != 0 && self) self->set_rhs_failure_reason(col.last_failure());
        return rc;
      },
      opt);
  self = &cv;
  cv.initialize(dem.time[i0], y);
  for (std::size_t i = i0; i <= i1; ++i) {
    const double t = dem.time[i];
    if (i > i0) {
      cv.advance(t, y);
      if (cv.stats().current_time < t * (1.0 - 1e-12))
        throw SimulationError(
            "the continuum run stopped at t = " + std::to_string(cv.stats().current_time) +
            " s before " + std::to_string(t) + " s (CVODE step underflow)");
    }
    out.time.push_back(t);
    out.bsr_z_cm.push_back(col.center_of_mass(y));
    out.bsr_kinetic.push_back(col.energies(base(t), y).kinetic);
    out.bsr_mass.push_back(col.total_mass(y));
    std::vector<double> rho(n), u(n);
    double l1 = 0.0;
    for (std::size_t k = 0; k < n; ++k) {
      rho[k] = y[2 * k];
      u[k] = col.velocity(y, k);
      l1 += std::abs(rho[k] - (k < n_cg ? dem.fields[i].density[k] : 0.0)) * col.cell_width();
    }
    out.density_l1.push_back(l1 / mass_total);
    out.bsr_density.push_back(std::move(rho));
    out.bsr_velocity.push_back(std::move(u));
    // The DEM from its particles (independent of the coarse-graining).
    double zs = 0.0, ke = 0.0;
    for (std::size_t p = 0; p < dem.z[i].size(); ++p) {
      zs += dem.z[i][p];
      ke += 0.5 * dem.mass * dem.v[i][p] * dem.v[i][p];
    }
    out.dem_z_cm.push_back(zs / static_cast<double>(dem.z[i].size()));
    out.dem_kinetic.push_back(ke);
  }
  out.cvode_steps = cv.stats().steps;
}

}  // namespace

ContinuumComparison continue_with_bsr(const CgSeries& dem, const bsr::Material& material,
                                      double gravity, const core::Waveform& tap,
                                      const ContinuumStart& start) {
  if (dem.fields.empty() || dem.z.size() != dem.fields.size())
    throw InputError({"continuum start: the coarse-grained series holds no snapshots"});
  if (dem.settings.dim != 1)
    throw InputError({"continuum start: the continuum engine solves the 1D column only"});
  if (dem.settings.boundary != Boundary::mirror_base || std::abs(dem.edges.front()) > 1e-12)
    throw InputError(
        {"continuum start: needs profiles with coarse_grain.boundary = mirror_base on cells "
         "starting at z = 0 (the Eulerian grid [0, H])"});
  const std::size_t i0 = first_at_or_after(dem.time, start.start_time);
  if (i0 >= dem.time.size())
    throw InputError({"continuum start: no snapshot at or after t = " +
                      std::to_string(start.start_time) + " s"});
  std::size_t i1 = dem.time.size() - 1;
  if (start.end_time > 0.0)
    while (i1 > i0 && dem.time[i1] > start.end_time + 1e-12) --i1;
  const double dz = dem.settings.spacing;
  const auto n_cg = static_cast<double>(dem.edges.size() - 1);
  const auto n = static_cast<std::size_t>(std::ceil(std::max(1.0, start.height_factor) * n_cg));
  bsr::EulerianGrid grid;
  grid.cells = n;
  grid.height = static_cast<double>(n) * dz;
  grid.reconstruction = start.reconstruction;
  grid.vacuum_density = bsr::default_vacuum_density(material);
  const double mass_total = dem.mass * static_cast<double>(dem.z[i0].size());
  ContinuumComparison out;
  out.kernel = start.kernel;
  out.start_time = dem.time[i0];
  for (std::size_t k = 0; k <= n; ++k) out.z_edges.push_back(static_cast<double>(k) * dz);
  const bsr::AnyKernel kernel = bsr::make_kernel(start.kernel, material);
  const bsr::WallKernel wall = bsr::make_wall_kernel(material);
  std::visit(
      [&](const auto& k) {
        const bsr::EulerianColumn col(k, wall, grid, gravity);
        run_column(col, dem, tap, i0, i1, start, mass_total, out);
      },
      kernel);
  return out;
}

bsr::Material case_material(const core::Case& c) {
  const double d = c.real("particles.diameter");
  return {sphere_mass(d, c.real("particles.density")), d, c.real("contact.restitution"),
          c.real("contact.wall_restitution"), c.real("contact.contact_time")};
}

void write_continuum(io::Location& where, const ContinuumComparison& c) {
  io::Group g = where.create_group("continuum");
  g.attr("engine", std::string("bsr"));
  g.attr("discretisation", std::string("eulerian"));
  g.attr("kernel", c.kernel);
  g.attr("start_time", c.start_time);
  g.attr("cvode_steps", static_cast<std::int64_t>(c.cvode_steps));
  g.write("time", c.time);
  g.write("dem_z_cm", c.dem_z_cm);
  g.write("bsr_z_cm", c.bsr_z_cm);
  g.write("dem_kinetic", c.dem_kinetic);
  g.write("bsr_kinetic", c.bsr_kinetic);
  g.write("bsr_mass", c.bsr_mass);
  g.write("density_l1", c.density_l1);
  g.write("z_edges", c.z_edges);
  const std::size_t nt = c.time.size(), nz = nt ? c.bsr_density[0].size() : 0;
  std::vector<double> rho, u;
  for (std::size_t i = 0; i < nt; ++i) {
    rho.insert(rho.end(), c.bsr_density[i].begin(), c.bsr_density[i].end());
    u.insert(u.end(), c.bsr_velocity[i].begin(), c.bsr_velocity[i].end());
  }
  g.write_matrix("bsr_density", nt, nz, rho);
  g.write_matrix("bsr_velocity", nt, nz, u);
}

}  // namespace tapdecay::bridge
