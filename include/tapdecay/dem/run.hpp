// Building and running a DEM case: the case loader picks one scene instantiation from a short
// explicit list (std::variant + std::visit), so that no virtual call happens per contact.
#pragma once

#include <optional>
#include <string>
#include <variant>
#include <vector>

#include "tapdecay/core/case.hpp"
#include "tapdecay/dem/box3d.hpp"
#include "tapdecay/dem/column1d.hpp"
#include "tapdecay/dem/engine.hpp"
#include "tapdecay/dem/scenes.hpp"

namespace tapdecay::dem {

// The physical parameters of a DEM case, resolved from the case file (SI units).
struct DemParameters {
  int n_particles;
  double diameter, density, mass, gravity;
  double restitution, wall_restitution, contact_time;
  double frequency, amplitude;  // amplitude in m, shift applied
  double dt;
  Protocol protocol;
  LinearSpringDashpot law;
  std::string contact_law{LinearSpringDashpot::name};  // a name of contact_law_names()
  std::string waveform;
  bool allow_unstable;
  std::vector<std::string> warnings;  // accepted but questionable settings, for the user
  // Multi-column scenes (slot2d, box3d).
  std::string scene_type = "column1d";
  BoxSpec box;
};

// Reads and cross-checks the parameters (dt against the stability limit). Throws InputError.
using AnyScene = SceneVariant;  // scenes.hpp

// The scene built for the stability check is moved into *built when given (built once per run).
DemParameters dem_parameters(const core::Case& c, std::optional<AnyScene>* built = nullptr);

// Box3D<true>: with friction (some mu > 0); Box3D<false>: without history and rotation.
AnyScene make_scene(const DemParameters& p);
// The scene types make_scene() builds (the choices of the case key scene.type): column1d, and
// slot2d and box3d, both a Box3D (slot2d with L2 = d).
std::vector<std::string> scene_names();

// Runs relaxation and tap of the case's scene (with the waveform of p, or `tap`).
TapResult run_dem(const DemParameters& p, core::SampleSink* observer = nullptr);
TapResult run_dem(const DemParameters& p, const Waveform& tap, core::SampleSink* sink);
// On a scene made by make_scene(p) (or dem_parameters(c, &scene)).
TapResult run_dem(const DemParameters& p, AnyScene& scene, const Waveform& tap,
                  core::SampleSink* sink, const core::RunControl& control = {});

}  // namespace tapdecay::dem
