// The 2D/3D Eulerian solver (include/tapdecay/bsr/grid/eulerian_grid.hpp): cost per right-hand
// side and per simulated time, CVODE's Adams against BDF + GMRES (band preconditioner of the
// vertical coupling) on one scene (docs/bsr.md, "The 2D/3D Eulerian solver").
//
//   tapdecay_bsr_grid_eulerian DIM WIDTH_D CELLS_PER_D LAYERS T_END METHODS [SIDES] [RTOL]
//
// The scene: a WIDTH_D d x WIDTH_D d (3D; 2D: WIDTH_D d wide) box, cells d/CELLS_PER_D, a bed of
// LAYERS d (the smooth kernel, steel d = 5 mm) at rest on the base with a cosine ripple of d/4 on
// its top, struck by a half-sine tap (f = 30 Hz, v_peak = 0.6 m/s) from t = 0 (the grid moves
// with the base), integrated to T_END s by each of METHODS (comma-separated: adams, bdf_gmres,
// bdf_band, bdf_gmres_col: BDF + GMRES with the column preconditioner of
// column_preconditioner.hpp instead of CVODE's band one). SIDES: periodic (default) or wall. Prints
// per method: steps, rhs calls (the integrator's and the preconditioner's), GMRES iterations, this
// thread's CPU time, per rhs and per simulated ms, and E(T_END) as a check that the methods agree.
// Environment: ATOLQ scales the absolute tolerance on q (default 1: 1e-2 rho_vac times 1 m/s, as
// the 1D grid), MAX_STEPS caps CVODE's steps (a method that stalls is reported as failed), DIRECT
// uses the direct stencil for the kernel sum instead of the FFT, UNIFORM drops the ripple (a
// laterally uniform bed), REST leaves the base at rest (no strike: the bed, started at rho = m/d^D,
// settles on the base).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <memory>
#include <numbers>
#include <span>
#include <sstream>
#include <string>
#include <vector>

#include "tapdecay/bsr/grid/column_preconditioner.hpp"
#include "tapdecay/bsr/grid/eulerian_grid.hpp"
#include "tapdecay/bsr/kernels.hpp"
#include "tapdecay/bsr/kernels/smooth.hpp"
#include "tapdecay/core/physics.hpp"
#include "tapdecay/core/tap.hpp"

using namespace tapdecay;
using namespace tapdecay::bsr;
using namespace tapdecay::bsr::grid;

namespace {

double cpu_seconds() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 7) {
    std::fprintf(stderr, "usage: %s DIM WIDTH_D CELLS_PER_D LAYERS T_END METHODS [SIDES] [RTOL]\n",
                 argv[0]);
    return 2;
  }
  const int dim = std::stoi(argv[1]);
  const double width_d = std::stod(argv[2]), per_d = std::stod(argv[3]);
  const double layers = std::stod(argv[4]), t_end = std::stod(argv[5]);
  std::vector<std::string> methods;
  std::stringstream ms(argv[6]);
  for (std::string m; std::getline(ms, m, ',');) methods.push_back(m);
  const std::string sides = argc > 7 ? argv[7] : "periodic";
  const double rtol = argc > 8 ? std::stod(argv[8]) : 1e-6;

  const double d = 0.005;
  const Material mat{sphere_mass(d, 7850.0), d, 0.9, 0.9, 1e-5};
  const Smooth kernel(Smooth::Parameters::from_material(mat));
  const WallKernel wall = make_wall_kernel(mat);
  const core::HalfSine tap(30.0, 0.6 / (2.0 * std::numbers::pi * 30.0));
  const double h = d / per_d;
  const auto lateral = static_cast<std::size_t>(std::lround(width_d * per_d));
  const double height = 0.5 * d + layers * d + 2.5 * d;  // h_c, the bed, room to fly
  const auto nz = static_cast<std::size_t>(std::ceil(height / h));
  EulerianBoxGrid g;
  g.dim = dim;
  g.cells = dim == 3 ? std::array<std::size_t, 3>{lateral, lateral, nz}
                     : std::array<std::size_t, 3>{lateral, nz, 1};
  g.spacing = dim == 3 ? Vec{h, h, h} : Vec{h, h, 1.0};
  const LateralSide s = sides == "wall" ? LateralSide::wall : LateralSide::periodic;
  g.sides = {{{s, s}, {s, s}}};
  const double fill = mat.mass / std::pow(d, dim);
  g.vacuum_density = 1e-12 * fill;
  EulerianBox<Smooth> box(kernel, wall, wall, g, 9.81);
  if (std::getenv("DIRECT")) box.set_kernel_method(grid::Method::direct);

  // The bed: [h_c, h_c + LAYERS d + d/4 cos(2 pi x / W)] at rho = m/d^D, at rest.
  std::vector<double> y0(box.size(), 0.0);
  const CellGrid& cg = box.cell_grid();
  const int z = dim - 1;
  for (std::size_t c = 0; c < box.cells(); ++c) {
    const auto i = cg.index(c);
    const double x = cg.center(c)[0];
    const double ripple = std::getenv("UNIFORM") ? 0.0 : 0.25 * d;
    const double top =
        wall.support() + layers * d + ripple * std::cos(2.0 * std::numbers::pi * x / (width_d * d));
    const double lo = std::max(static_cast<double>(i[z]) * h, wall.support());
    const double hi = std::min(static_cast<double>(i[z] + 1) * h, top);
    if (hi > lo) y0[box.components() * c] = fill * (hi - lo) / h;
  }
  const bool rest = std::getenv("REST") != nullptr;
  auto frame = [&](double t) {
    if (rest) return GridFrame();
    return GridFrame(BaseMotion{tap.position(t), tap.velocity(t), tap.acceleration(t), t});
  };
  // The grid moves with the base, which starts at v_peak: the bed's velocity relative to it.
  for (std::size_t c = 0; c < box.cells(); ++c)
    y0[box.components() * c + 1 + z] = rest ? 0.0 : -y0[box.components() * c] * tap.velocity(0.0);

  std::printf(
      "# %dD, %zu x %s%zu cells (d/%g), %zu unknowns, reach K = (%ld, %ld, %ld), band %ld, "
      "sides %s, rtol %g, t_end %g s, %s, %s\n",
      dim, lateral, dim == 3 ? (std::to_string(lateral) + " x ").c_str() : "", nz, per_d,
      box.size(), box.kernel_reach()[0], box.kernel_reach()[1], box.kernel_reach()[2], box.band(),
      sides.c_str(), rtol, t_end, std::getenv("UNIFORM") ? "uniform bed" : "rippled bed",
      rest ? "base at rest" : "struck");
  std::printf("%-10s %8s %9s %9s %9s %10s %12s %14s %14s\n", "method", "steps", "rhs", "rhs_prec",
              "gmres", "cpu_s", "ms_per_rhs", "cpu_s_per_ms", "E_end_J");
  for (const std::string& name : methods) {
    CvodeOptions opt;
    const bool column_prec = name == "bdf_gmres_col";
    opt.method = column_prec ? bsr::Method::bdf_gmres : parse_method(name);
    opt.rtol = rtol;
    opt.max_steps = std::getenv("MAX_STEPS") ? std::atol(std::getenv("MAX_STEPS")) : 10000000;
    const double atol_scale = std::getenv("ATOLQ") ? std::atof(std::getenv("ATOLQ")) : 1.0;
    configure(box, opt, 1e-2 * g.vacuum_density, 1e-2 * g.vacuum_density * atol_scale);
    if (opt.method == bsr::Method::bdf_band)  // the whole coupling: the lateral reach's band
      opt.upper_band = opt.lower_band =
          static_cast<long>(box.components()) *
          (static_cast<long>(dim == 3 ? cg.cells[1] * nz : nz) * (box.kernel_reach()[0] + 1));
    std::shared_ptr<ColumnPreconditioner> prec;
    if (column_prec) {
      const std::size_t length = nz * box.components();
      prec = std::make_shared<ColumnPreconditioner>(box.size() / length, length, box.band(), 1.0);
      opt.preconditioner = make_user_preconditioner(prec, [&](double t) {
        return [&box, &frame, t](std::span<const double> yy, std::span<double> yd) {
          return box.rhs(frame(t), yy, yd);
        };
      });
    }
    std::vector<double> y = y0;
    const BoxRhsStats before = box.stats();
    const double c0 = cpu_seconds();
    CvodeStats st;
    try {
      st = integrate(box, frame, opt, 0.0, y, {t_end}, [](double, const auto&) {});
    } catch (const SolverError& e) {
      std::printf("%s failed after %ld rhs calls: %s\n", name.c_str(),
                  box.stats().calls - before.calls, e.what());
      continue;
    }
    const double cpu = cpu_seconds() - c0;
    const BoxRhsStats after = box.stats();
    const long calls = after.calls - before.calls;
    const double per_rhs = 1e3 * (after.total_seconds - before.total_seconds) /
                           static_cast<double>(std::max(calls, 1L));
    std::printf("%-10s %8ld %9ld %9ld %9ld %10.2f %12.3f %14.2f %14.6e\n", name.c_str(), st.steps,
                st.rhs_evals, st.rhs_evals_for_jacobian + (prec ? prec->rhs_evals() : 0),
                st.linear_iters, cpu, per_rhs, cpu / (1e3 * t_end),
                box.energies(frame(t_end), y).total());
    std::fflush(stdout);
  }
  return 0;
}
