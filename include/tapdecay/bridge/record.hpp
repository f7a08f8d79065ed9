// Coarse-grained time series of a DEM column (issue #5 item 3): the [coarse_grain] case keys,
// a recorder that collects snapshots while a run streams its samples, the /coarse_grain group of
// a run file, and `tapdecay cg` on an existing run file's /trajectories. docs/output.md lists the
// datasets, docs/bridge.md the definitions.
#pragma once

#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "tapdecay/bridge/coarse_grain.hpp"
#include "tapdecay/core/case.hpp"
#include "tapdecay/core/tap.hpp"
#include "tapdecay/dem/engine.hpp"
#include "tapdecay/io/hdf5.hpp"

namespace tapdecay::bridge {

// The [coarse_grain] keys, resolved to SI.
struct CgSettings {
  bool enabled = false;
  KernelShape kernel = KernelShape::gaussian;
  Boundary boundary = Boundary::mirror_base;
  double width = 0.0;       // w, m
  double spacing = 0.0;     // cell width of the profiles, m
  double interval = 0.0;    // s between snapshots; 0: every sample of /series
  double time_width = 0.0;  // tau of the Gaussian time smoothing, s; 0: none
};

// Reads the keys; throws InputError when they cannot work with the rest of the case (coarse
// graining asks for samples: output.sample_interval > 0; DEM engine only).
CgSettings cg_settings(const core::Case& c);

// Snapshots of a 1D column and the profiles made from them on one fixed grid of cells.
struct CgSeries {
  CgSettings settings;
  double mass = 0.0;                      // particle mass, kg
  std::vector<double> time, base;         // per snapshot: t (s) and the base position z_b (m)
  std::vector<std::vector<double>> z, v;  // per snapshot: particle centres and velocities
  std::vector<double> edges;              // cell edges (m), multiples of the spacing
  std::vector<Fields> fields;             // per snapshot, after time smoothing
};

// Chooses the grid (from the lowest base position, or the lowest kernel reach without the
// mirror, to the highest kernel reach over all snapshots, edges at multiples of the spacing from
// z = 0 so that the cells are those of a continuum grid on [0, H]) and coarse-grains every
// snapshot.
void coarse_grain_column(CgSeries& s);

// Writes /coarse_grain (attributes and datasets of docs/output.md) under `where`.
void write_coarse_grain(io::Location& where, const CgSeries& s);

// The base position z_b(t) the DEM engine uses at a sample time (position(end + 1) after the tap).
double base_position(const core::Waveform& tap, double t);

// Collects snapshots from the samples of a running DEM run (which must carry z and v: the run's
// protocol.trajectories is switched on for it) and forwards every call to `forward`.
class CgRecorder final : public dem::Observer {
 public:
  CgRecorder(const CgSettings& s, double mass, const core::Waveform& tap, dem::Observer* forward);
  void sample(const dem::Sample& smp) override;
  void progress(double t, double e, double thr) override;
  // Coarse-grains the snapshots and writes /coarse_grain into f.
  void finish(io::Location& f);
  const CgSeries& series() const { return series_; }

 private:
  CgSeries series_;
  const core::Waveform& tap_;
  dem::Observer* forward_;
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
