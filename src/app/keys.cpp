// The app's case keys (scene selection, output) and the one place that assembles every module's
// key table into the case schema.
#include "tapdecay/app/keys.hpp"

#include <mutex>

#include "tapdecay/bridge/keys.hpp"
#include "tapdecay/bsr/keys.hpp"
#include "tapdecay/core/protocol_keys.hpp"
#include "tapdecay/dem/keys.hpp"
#include "tapdecay/dem/run.hpp"

namespace tapdecay::app {

using namespace core;

std::vector<std::string> engine_names() {
  return {"dem", "bsr"};
}

std::vector<KeySpec> selection_keys() {
  return {
      choice_key("scene.type", "column1d", dem::scene_names,
                 "The system: column1d, a 1D column of N spheres on a tapped base; slot2d, a "
                 "quasi-2D slot of width L1 and depth d; box3d, a box of L1 x L2 with an open top "
                 "(keys scene.width_*, scene.lateral_boundary, walls.*, packing.*)."),
      choice_key("scene.engine", "dem", engine_names,
                 "The engine: dem (particles) or bsr (the continuum BSR model, Eq. 16; "
                 "docs/bsr.md)."),
  };
}

std::vector<KeySpec> output_keys() {
  return {
      string_key("output.directory", "runs",
                 "Folder for run files (created); no NUL, newline or other control character.",
                 control_character_problem),
      string_key("output.name", "",
                 "Run name, the file name of the run (NAME.h5) or sweep folder in "
                 "output.directory: only letters, digits and . _ -, not starting with '.', at most "
                 "200 characters (no path: a name cannot leave output.directory); empty: the case "
                 "file's name, which must then be such a name.",
                 file_name_problem),
      real_key("output.sample_interval", 1e-2, 0.0, 1e6, false, false, "s",
               "Time between samples of the /series datasets; 0 disables them. A run's estimated "
               "output, protocol.max_time / this samples, may not exceed 8 GiB (docs/cases.md, "
               "\"Limits\")."),
      bool_key("output.trajectories", false,
               "Also store z and v of every particle at each sample (slot2d/box3d: x, y, v_x, "
               "v_y too)."),
      bool_key("output.write_file", true,
               "Write the HDF5 run file (sweeps always write one per run)."),
  };
}

std::vector<std::vector<KeySpec>> case_key_tables() {
  return {selection_keys(), dem::scene_keys(), protocol_keys(),     dem::integrator_keys(),
          bsr::case_keys(), output_keys(),     bridge::case_keys(), sweep_keys()};
}

void register_case_keys() {
  static std::once_flag once;
  std::call_once(once, [] {
    for (auto& table : case_key_tables()) register_keys(std::move(table));
  });
}

}  // namespace tapdecay::app
