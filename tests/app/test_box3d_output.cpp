// The multi-column scenes' time series in the run file (docs/output.md): granular temperatures,
// collision counts and rates, packing fraction and profile, checked against what they must add up
// to (counts against the summary, the profile against the spheres' volume).
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <numbers>

#include "tapdecay/app/run.hpp"
#include "tapdecay/core/case.hpp"
#include "tapdecay/io/hdf5.hpp"

namespace tapdecay::app {
namespace {

namespace fs = std::filesystem;

TEST(Box3DOutput, SeriesHoldTemperaturesCollisionsAndPackingProfile) {
  const fs::path dir = fs::temp_directory_path() / ("tapdecay_box3d_out_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const auto c = core::Case::from_string(
      "", "t",
      {"scene.type=box3d", "scene.n_particles=200", "scene.width_x_over_d=5",
       "scene.width_y_over_d=4", "contact.contact_time=1e-4", "protocol.relax_max_time=0.05",
       "protocol.max_time=0.05", "output.sample_interval=0.005"});
  const RunRecord rec = run_case(c, {dir / "b.h5", nullptr});
  io::File f(dir / "b.h5", io::File::Mode::read);
  io::Group s = f.open_group("series");
  const auto t = s.read_reals("time"), tx = s.read_reals("temperature_x"),
             tz = s.read_reals("temperature_z"), an = s.read_reals("anisotropy"),
             cpp = s.read_reals("collisions_pp"), cpw = s.read_reals("collisions_pw"),
             zpp = s.read_reals("rate_pp"), phi = s.read_reals("packing_fraction");
  ASSERT_GE(t.size(), 10u);
  ASSERT_EQ(tx.size(), t.size());
  for (std::size_t k = 0; k < t.size(); ++k) {
    EXPECT_GE(tx[k], 0.0);
    EXPECT_NEAR(an[k], tz[k] / tx[k], 1e-12 * std::abs(an[k]));
    if (k > 0) {
      EXPECT_GE(cpp[k], cpp[k - 1]);
      EXPECT_NEAR(zpp[k], (cpp[k] - cpp[k - 1]) / (200 * (t[k] - t[k - 1])), 1e-9 * (1 + zpp[k]));
    }
    EXPECT_GT(phi[k], 0.0);
    EXPECT_LT(phi[k], 0.75);
  }
  // The counts run up to at most the summary's (the last sample is at or before the end).
  EXPECT_LE(cpp.back(), static_cast<double>(rec.collisions_pp));
  EXPECT_LE(cpw.back(), static_cast<double>(rec.collisions_pw));
  EXPECT_GT(cpp.back(), 0.0);
  // The profile integrates to the spheres' volume (those above the last slab excepted: none here
  // at the start of the tap, when the bed rests on the base).
  const auto prof = s.read_reals("packing_profile");
  const std::size_t bins = prof.size() / t.size();
  ASSERT_EQ(bins * t.size(), prof.size());
  const double d = c.real("particles.diameter");
  double volume = 0;
  for (std::size_t k = 0; k < bins; ++k) volume += prof[k] * 5 * d * 4 * d * d;
  const double vp = std::numbers::pi * d * d * d / 6;
  // Spheres overlapping the base by delta ~ m g/k lose a cap below z = 0: ~1e-6 of their volume.
  EXPECT_NEAR(volume / (200 * vp), 1.0, 1e-4);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace tapdecay::app
