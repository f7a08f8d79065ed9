// Coarse-graining of slot2d and box3d runs (docs/bridge.md): the laterally averaged
// profiles and the full grids of /coarse_grain against the run's own independent records (N m,
// the particles' momenta and kinetic energy from /trajectories), the FFT path against the direct
// sum within its bound, the lateral image treatment (walls and periodic sides) and the errors for
// bad keys (the key named, exit code 2).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>

#include "run_folder.hpp"
#include "tapdecay/app/run.hpp"
#include "tapdecay/core/error.hpp"
#include "tapdecay/io/hdf5.hpp"

namespace tapdecay {
namespace {

namespace fs = std::filesystem;

constexpr double kD = 0.005;  // the default particle diameter (m)

class CgMulti : public bridge_test::RunFolder {
 protected:
  // A few spheres, a short relaxation and tap: the bed is thrown and lands within 0.06 s.
  core::Case make_case(const std::string& type, const std::vector<std::string>& extra) const {
    std::vector<std::string> sets{"scene.type=\"" + type + "\"",
                                  "scene.n_particles=12",
                                  "scene.width_x_over_d=4",
                                  "scene.width_y_over_d=3",
                                  "contact.restitution=0.9",
                                  "contact.contact_time=1e-4",
                                  "tap.amplitude_over_d=1.0",
                                  "protocol.relax_max_time=0.05",
                                  "protocol.max_time=0.06",
                                  "parallel.threads=1",
                                  "output.sample_interval=0.005",
                                  "output.trajectories=true",
                                  "output.directory=\"" + dir_.string() + "\""};
    sets.insert(sets.end(), extra.begin(), extra.end());
    return core::Case::from_string("", "cg", sets);
  }
};

// The particles' own totals per sample, from /trajectories (independent of the coarse-graining):
// momentum per axis (x, [y,] z) and kinetic energy of translation.
struct Totals {
  std::vector<std::vector<double>> momentum;
  std::vector<double> kinetic;
};
Totals particle_totals(io::File& f, int dim) {
  io::Group traj = f.open_group("trajectories");
  const double m = f.open_group("summary").attr_real("mass");
  const auto vz = traj.read_reals("v"), vx = traj.read_reals("vx"), vy = traj.read_reals("vy");
  const std::size_t nt = f.open_group("series").read_reals("time").size(), n = vz.size() / nt;
  Totals t;
  for (std::size_t r = 0; r < nt; ++r) {
    std::vector<double> p(static_cast<std::size_t>(dim), 0.0);
    double ke = 0.0;
    for (std::size_t i = r * n; i < (r + 1) * n; ++i) {
      p[0] += m * vx[i];
      if (dim == 3) p[1] += m * vy[i];
      p[dim - 1] += m * vz[i];
      // A slot's fields are 2D in (x, z): v_y is left out (it is checked to vanish below).
      ke += 0.5 * m * (vx[i] * vx[i] + vz[i] * vz[i] + (dim == 3 ? vy[i] * vy[i] : 0.0));
    }
    t.momentum.push_back(p);
    t.kinetic.push_back(ke);
  }
  return t;
}

// Mass, momentum and kinetic energy of the stored profiles, summed here from the datasets.
void check_profiles(io::Group& g, double mass, const Totals& tot, int dim, double lateral) {
  EXPECT_EQ(g.attr_integer("dimension"), dim);
  EXPECT_NEAR(g.attr_real("lateral_area"), lateral, 1e-15 * lateral);
  const auto edges = g.read_reals("z_edges"), rho = g.read_reals("density"),
             j = g.read_reals("momentum"), vel = g.read_reals("velocity"),
             sig = g.read_reals("kinetic_stress"), time = g.read_reals("time");
  const std::size_t nz = edges.size() - 1, nt = time.size(), d = static_cast<std::size_t>(dim);
  ASSERT_EQ(rho.size(), nt * nz);
  ASSERT_EQ(j.size(), nt * nz * d);
  ASSERT_EQ(sig.size(), nt * nz * d * d);
  ASSERT_EQ(tot.kinetic.size(), nt);  // interval 0: one snapshot per sample
  double worst_m = 0, worst_p = 0, worst_e = 0;
  for (std::size_t t = 0; t < nt; ++t) {
    double m = 0, ke = 0;
    std::vector<double> p(d, 0.0);
    for (std::size_t k = 0; k < nz; ++k) {
      const double dv = (edges[k + 1] - edges[k]) * lateral;
      const std::size_t q = t * nz + k;
      m += rho[q] * dv;
      for (std::size_t a = 0; a < d; ++a) {
        p[a] += j[q * d + a] * dv;
        ke += 0.5 * (rho[q] * vel[q * d + a] * vel[q * d + a] + sig[(q * d + a) * d + a]) * dv;
      }
    }
    double pscale = 1e-30;
    for (std::size_t a = 0; a < d; ++a) pscale = std::max(pscale, std::abs(tot.momentum[t][a]));
    worst_m = std::max(worst_m, std::abs(m - mass) / mass);
    for (std::size_t a = 0; a < d; ++a)
      worst_p = std::max(worst_p, std::abs(p[a] - tot.momentum[t][a]) / (mass * 1e-3 + pscale));
    worst_e = std::max(worst_e, std::abs(ke - tot.kinetic[t]) / (tot.kinetic[t] + 1e-30));
  }
  std::printf("  %dD profiles: max relative error mass %.2e, momentum %.2e, kinetic energy %.2e\n",
              dim, worst_m, worst_p, worst_e);
  EXPECT_LT(worst_m, 1e-13);
  EXPECT_LT(worst_p, 1e-12);
  EXPECT_LT(worst_e, 1e-11);
}

// Node sums of a full grid (each node the centre of a cell of volume prod h_a).
struct GridSums {
  std::vector<double> mass;
  std::vector<std::vector<double>> momentum;
};
GridSums grid_sums(io::Group& gg, int dim) {
  const char* names[3] = {"x", dim == 3 ? "y" : "z", "z"};
  double cell = 1.0;
  std::size_t nodes = 1;
  for (int a = 0; a < dim; ++a) {
    cell *= gg.attr_real(std::string("spacing_") + names[a]);
    nodes *= gg.read_reals(names[a]).size();
  }
  const auto rho = gg.read_reals("density"), j = gg.read_reals("momentum");
  const std::size_t nt = rho.size() / nodes, d = static_cast<std::size_t>(dim);
  GridSums s;
  for (std::size_t t = 0; t < nt; ++t) {
    double m = 0;
    std::vector<double> p(d, 0.0);
    for (std::size_t k = t * nodes; k < (t + 1) * nodes; ++k) {
      m += rho[k] * cell;
      for (std::size_t a = 0; a < d; ++a) p[a] += j[k * d + a] * cell;
    }
    s.mass.push_back(m);
    s.momentum.push_back(p);
  }
  return s;
}

// Mass and momentum of the node sums against the particles'. With the base at rest at z = 0 (a
// cell face, after the tap) what is left is the kernel's quadrature error on the nodes: `tol`;
// there the stored total_mass is the same uniform node sum. While the base moves during the tap
// the mirror plane cuts a cell: the uniform sums then carry a first-order error, which the stored
// integrals remove by giving the lowest node the height from the base to its upper face
// (docs/bridge.md); they are held to `moving_tol`.
void check_grid(io::Group& g, io::Group& gg, double mass, const Totals& tot, int dim, double tol,
                double moving_tol) {
  const GridSums s = grid_sums(gg, dim);
  const auto base = g.read_reals("base"), stored = gg.read_reals("total_mass");
  const auto stored_p = gg.read_reals("total_momentum");
  ASSERT_EQ(s.mass.size(), tot.kinetic.size());
  ASSERT_EQ(stored.size(), s.mass.size());
  double worst_m = 0, worst_p = 0, uniform_moving = 0, stored_m = 0, stored_pm = 0;
  int at_rest = 0;
  for (std::size_t t = 0; t < s.mass.size(); ++t) {
    const double pscale = mass * std::sqrt(2 * tot.kinetic[t] / mass) + 1e-30;
    if (base[t] == 0.0) {
      ++at_rest;
      worst_m = std::max(worst_m, std::abs(s.mass[t] - mass) / mass);
      for (int a = 0; a < dim; ++a)
        worst_p = std::max(worst_p, std::abs(s.momentum[t][a] - tot.momentum[t][a]) / pscale);
      EXPECT_NEAR(stored[t], s.mass[t], 1e-13 * mass) << t;
    } else {
      uniform_moving = std::max(uniform_moving, std::abs(s.mass[t] - mass) / mass);
      stored_m = std::max(stored_m, std::abs(stored[t] - mass) / mass);
      for (int a = 0; a < dim; ++a)
        stored_pm =
            std::max(stored_pm, std::abs(stored_p[t * dim + a] - tot.momentum[t][a]) / pscale);
    }
  }
  std::printf(
      "  %dD grid (%s), %d snapshots with the base at z = 0: max relative error mass %.2e, "
      "momentum %.2e (of M |v|_rms); base moving: uniform node sums %.2e, stored integrals "
      "mass %.2e, momentum %.2e\n",
      dim, gg.attr_string("method").c_str(), at_rest, worst_m, worst_p, uniform_moving, stored_m,
      stored_pm);
  EXPECT_GE(at_rest, 5);
  EXPECT_LT(worst_m, tol);
  EXPECT_LT(worst_p, tol);
  EXPECT_LT(stored_m, moving_tol);
  EXPECT_LT(stored_pm, moving_tol);
}

TEST_F(CgMulti, Box3dRunStoresConservingProfilesAndGrid) {
  const auto c = make_case("box3d", {"coarse_grain.enabled=true", "coarse_grain.grid=true"});
  const fs::path file = run(c, "box");
  io::File f(file, io::File::Mode::read);
  const double mass = 12 * f.open_group("summary").attr_real("mass");
  const Totals tot = particle_totals(f, 3);
  io::Group g = f.open_group("coarse_grain");
  EXPECT_EQ(g.attr_string("sides"), "walls");
  check_profiles(g, mass, tot, 3, 4 * kD * 3 * kD);
  io::Group gg = g.open_group("grid");
  // Laterally the cells tile the footprint: 16 x 12 of spacing d/4.
  EXPECT_EQ(gg.read_reals("x").size(), 16u);
  EXPECT_EQ(gg.read_reals("y").size(), 12u);
  EXPECT_NEAR(gg.attr_real("spacing_x"), 0.25 * kD, 1e-18);
  // Every sphere lies within the kernel's reach (3w = 1.5 d) of a side wall here, so without the
  // wall images the node sums would miss a good fraction of the mass. With them, what is left is
  // the midpoint rule's error for the truncated Gaussian at h = w/2 (docs/bridge.md).
  check_grid(g, gg, mass, tot, 3, 2e-3, 2e-3);
}

TEST_F(CgMulti, Slot2dIsTwoDimensionalInXZ) {
  const auto c = make_case("slot2d", {"coarse_grain.enabled=true", "coarse_grain.grid=true",
                                      "coarse_grain.kernel=\"lucy\"", "scene.width_x_over_d=6"});
  const fs::path file = run(c, "slot");
  io::File f(file, io::File::Mode::read);
  // The premise of D = 2: every sphere sits at y = d/2 with v_y = 0 (the slot is one diameter
  // deep); measured here rather than assumed.
  io::Group traj = f.open_group("trajectories");
  double dy = 0, vy = 0;
  for (double y : traj.read_reals("y")) dy = std::max(dy, std::abs(y - 0.5 * kD));
  for (double v : traj.read_reals("vy")) vy = std::max(vy, std::abs(v));
  std::printf("  slot2d: max |y - d/2| = %.2e m, max |v_y| = %.2e m/s\n", dy, vy);
  EXPECT_LT(dy, 1e-12 * kD);
  EXPECT_LT(vy, 1e-12);
  const double mass = 12 * f.open_group("summary").attr_real("mass");
  const Totals tot = particle_totals(f, 2);
  io::Group g = f.open_group("coarse_grain");
  check_profiles(g, mass, tot, 2, 6 * kD);
  io::Group gg = g.open_group("grid");
  EXPECT_FALSE(gg.has("y"));
  // Lucy's kernel is C^2 at its cutoff: the node sums are far closer than the Gaussian's.
  check_grid(g, gg, mass, tot, 2, 2e-5, 1e-3);
}

TEST_F(CgMulti, CommandMakesGridsAndTheFftStaysWithinItsBound) {
  const fs::path file =
      run(make_case("box3d", {"scene.lateral_boundary=\"periodic\"", "scene.width_y_over_d=4",
                              "coarse_grain.kernel=\"lucy\""}),
          "per");
  const fs::path direct = dir_ / "direct.h5", fft = dir_ / "fft.h5";
  const std::string common = " --set coarse_grain.grid=true --set coarse_grain.interval=0.01";
  ASSERT_EQ(cli("cg '" + file.string() + "' -o '" + direct.string() + "'" + common), kExitOk);
  ASSERT_EQ(cli("cg '" + file.string() + "' -o '" + fft.string() + "'" + common +
                " --set coarse_grain.method=\"fft\""),
            kExitOk);
  io::File a(direct, io::File::Mode::read), b(fft, io::File::Mode::read);
  io::Group ga = a.open_group("coarse_grain"), gb = b.open_group("coarse_grain");
  EXPECT_EQ(ga.attr_string("sides"), "periodic");
  // The profiles do not depend on the grid's method.
  EXPECT_EQ(ga.read_reals("density"), gb.read_reals("density"));
  io::Group da = ga.open_group("grid"), db = gb.open_group("grid");
  EXPECT_EQ(db.attr_string("method"), "fft");
  const double bound = db.attr_real("fft_error_bound");
  const auto ra = da.read_reals("density"), rb = db.read_reals("density");
  ASSERT_EQ(ra.size(), rb.size());
  double worst = 0, peak = 0;
  for (std::size_t i = 0; i < ra.size(); ++i)
    worst = std::max(worst, std::abs(ra[i] - rb[i])), peak = std::max(peak, ra[i]);
  std::printf("  FFT vs direct: max |drho| = %.3e kg/m^3 (peak %.3e), bound %.3e\n", worst, peak,
              bound);
  EXPECT_GT(bound, 0.0);
  EXPECT_LE(worst, bound);
  EXPECT_GT(worst, 0.0);  // the two paths are distinct computations
  // Periodic images: the node sums of both paths hold the mass of the bed (12 spheres).
  const double mass = 12 * ga.attr_real("particle_mass");
  for (io::Group* g : {&da, &db}) {
    const GridSums s = grid_sums(*g, 3);
    double w = 0;
    for (double m : s.mass) w = std::max(w, std::abs(m - mass) / mass);
    std::printf("  periodic grid (%s): max relative mass error %.2e\n",
                g->attr_string("method").c_str(), w);
    EXPECT_LT(w, 1e-3);
  }
}

TEST_F(CgMulti, BadKeysAreRejectedWithTheKeyNamed) {
  auto message = [&](const std::vector<std::string>& sets) -> std::string {
    try {
      app::validate_case(make_case("box3d", sets));
    } catch (const InputError& e) {
      std::string all;
      for (const auto& p : e.problems()) all += p + "\n";
      return all;
    }
    return "";
  };
  EXPECT_NE(
      message({"coarse_grain.grid_spacing_over_d=0"}).find("coarse_grain.grid_spacing_over_d"),
      std::string::npos);
  EXPECT_NE(message({"coarse_grain.method=\"spectral\""}).find("coarse_grain.method"),
            std::string::npos);
  // The kernel's support (3 w = 4.5 d) does not fit in a 4 d x 3 d box.
  EXPECT_NE(message({"coarse_grain.enabled=true", "coarse_grain.grid=true",
                     "coarse_grain.width_over_d=1.5"})
                .find("coarse_grain.width_over_d"),
            std::string::npos);
  EXPECT_EQ(message({"coarse_grain.enabled=true", "coarse_grain.grid=true"}), "");
  try {
    app::validate_case(
        core::Case::from_string("", "c", {"coarse_grain.enabled=true", "coarse_grain.grid=true"}));
    ADD_FAILURE() << "a full grid on the column was accepted";
  } catch (const InputError& e) {
    EXPECT_NE(e.problems().at(0).find("coarse_grain.grid"), std::string::npos);
  }
  // `tapdecay cg`: exit code 2, the key in the message, nothing written.
  const fs::path file = run(make_case("box3d", {}), "bad");
  const fs::path out = dir_ / "bad.cg.h5";
  std::string err;
  EXPECT_EQ(cli("cg '" + file.string() + "' -o '" + out.string() +
                    "' --set coarse_grain.grid_spacing_over_d=-1",
                &err),
            kExitBadInput);
  EXPECT_NE(err.find("coarse_grain.grid_spacing_over_d"), std::string::npos) << err;
  EXPECT_EQ(cli("cg '" + file.string() + "' -o '" + out.string() +
                    "' --set coarse_grain.grid=true --set coarse_grain.width_over_d=2",
                &err),
            kExitBadInput);
  EXPECT_NE(err.find("coarse_grain.width_over_d"), std::string::npos) << err;
  EXPECT_FALSE(fs::exists(out));
  EXPECT_FALSE(fs::exists(out.string() + ".part"));
}

}  // namespace
}  // namespace tapdecay
