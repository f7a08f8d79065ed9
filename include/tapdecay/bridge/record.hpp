// Coarse-grained time series of a DEM run, column, slot or box: the [coarse_grain] case keys, a
// recorder that collects snapshots while a run streams its samples, the /coarse_grain group of a
// run file, and `tapdecay cg` on an existing run file's /trajectories. docs/output.md lists the
// datasets, docs/bridge.md the definitions.
#pragma once

#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "tapdecay/bridge/coarse_grain.hpp"
#include "tapdecay/core/case.hpp"
#include "tapdecay/core/protocol.hpp"
#include "tapdecay/core/tap.hpp"
#include "tapdecay/io/hdf5.hpp"

namespace tapdecay::bridge {

enum class GridMethod { direct, fft };  // coarse_grain.method: grid_fields or grid_fields_fft
std::vector<std::string> grid_method_names();  // "direct", "fft"

// The sides of a multi-column scene as the full grid treats them (docs/bridge.md): walls get
// mirror images at x = 0, L1 (y = 0, L2), periodic sides periodic images; none: the column.
enum class Sides { none, walls, periodic };

// The [coarse_grain] keys, resolved to SI, with the scene geometry they act on.
struct CgSettings {
  bool enabled = false;
  KernelShape kernel = KernelShape::gaussian;
  Boundary boundary = Boundary::mirror_base;
  double width = 0.0;         // w, m
  double spacing = 0.0;       // cell width of the profiles, m
  double interval = 0.0;      // s between snapshots; 0: every sample of /series
  double time_width = 0.0;    // tau of the Gaussian time smoothing, s; 0: none
  bool grid = false;          // full grids (slot2d, box3d only)
  double grid_spacing = 0.0;  // target node spacing of the full grid, m
  GridMethod method = GridMethod::direct;
  // The scene: D = 1 (column1d), 2 (slot2d, in (x, z): its spheres all sit at y = d/2, so y
  // carries nothing and the fields are per unit area of the x-z plane), 3 (box3d, (x, y, z)).
  int dim = 1;
  double width_x = 0.0, width_y = 0.0;  // L1, L2 (m); the footprint is [0, L1] x [0, L2]
  Sides sides = Sides::none;
  // The profiles' lateral average: 1 (1D, kg/m), L1 (2D, kg/m^2), L1 L2 (3D, kg/m^3).
  double lateral_area() const;
};

// Reads the keys; throws InputError when they cannot work with the rest of the case (coarse
// graining asks for samples: output.sample_interval > 0; DEM engine only; a full grid needs a
// multi-column scene and a kernel no wider than the box).
CgSettings cg_settings(const core::Case& c);

// Snapshots of a DEM run and the fields made from them: laterally averaged profiles on one fixed
// grid of cells along z (every scene) and, when settings.grid, full grids (slot2d, box3d).
struct CgSeries {
  CgSettings settings;
  double mass = 0.0;                      // particle mass, kg
  std::vector<double> time, base;         // per snapshot: t (s) and the base position z_b (m)
  std::vector<std::vector<double>> z, v;  // per snapshot: particle heights and vertical velocities
  // Per snapshot, D >= 2: x and v_x; D = 3: y and v_y too (empty otherwise).
  std::vector<std::vector<double>> x, vx, y, vy;
  std::vector<double> edges;          // cell edges (m), multiples of the spacing
  std::vector<Fields> fields;         // profiles per snapshot, after time smoothing
  UniformGrid grid;                   // the full grid (settings.grid only)
  std::vector<Fields> grid_fields;    // per snapshot, after time smoothing
  double grid_fft_error_bound = 0.0;  // fft only: fft_error_bound() x the mass of all sources
};

// The particles of snapshot t as a D-dimensional set (positions and velocities (x, [y,] z)).
Particles snapshot_particles(const CgSeries& s, std::size_t t);

// Chooses the grid of cells (from the lowest base position, or the lowest kernel reach without
// the mirror, to the highest kernel reach over all snapshots, edges at multiples of the spacing
// from z = 0 so that the cells are those of a continuum grid on [0, H]) and coarse-grains every
// snapshot into profiles and, when asked, full grids (nodes at the centres of cells that tile the
// footprint exactly and, along z, the multiples of the grid spacing).
void coarse_grain_series(CgSeries& s);

// Writes /coarse_grain (attributes and datasets of docs/output.md) under `where`.
void write_coarse_grain(io::Location& where, const CgSeries& s);

// The base position z_b(t) the DEM engine uses at a sample time (position(end + 1) after the tap).
double base_position(const core::Waveform& tap, double t);

// Collects snapshots from the samples of a running DEM run (which must carry z and v, and x, y,
// v_x, v_y in slot2d/box3d: the run's protocol.trajectories is switched on for it) and forwards
// every call to `forward`.
class CgRecorder final : public core::SampleSink {
 public:
  CgRecorder(const CgSettings& s, double mass, const core::Waveform& tap,
             core::SampleSink* forward);
  void sample(const core::Sample& smp) override;
  void progress(double t, double e, double thr) override;
  // Coarse-grains the snapshots and writes /coarse_grain into f.
  void finish(io::Location& f);
  const CgSeries& series() const { return series_; }

 private:
  CgSeries series_;
  const core::Waveform& tap_;
  core::SampleSink* forward_;
  double next_ = 0.0;
};

struct ContinuumStart;
struct ContinuumComparison;

// What `tapdecay cg` wrote.
struct CgFileResult {
  CgSeries series;
  std::shared_ptr<ContinuumComparison> continuum;  // with a continuum start only
};

// `tapdecay cg`: coarse-grains /trajectories of the run file `run` with the run's case and the
// overrides (e.g. "coarse_grain.width_over_d=1"), and writes `out` atomically (out.part, renamed
// when complete; nothing is left on failure). Throws InputError if the run has no trajectories.
// With `continuum`, also runs the continuum from a snapshot and writes /continuum
// (continuum.hpp).
CgFileResult coarse_grain_run_file(const std::filesystem::path& run,
                                   const std::filesystem::path& out,
                                   const std::vector<std::string>& overrides,
                                   const ContinuumStart* continuum = nullptr);

}  // namespace tapdecay::bridge
