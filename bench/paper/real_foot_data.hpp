#pragma once
// The foot INS (default options) on the real foot-mounted recordings in tests/data/foot-ins
// (copies of ../shared/data/foot-ins with their licences), read through the app's CSV
// reader with the columns, units and rates of the datasets' READMEs, as
// tests/nav_data/foot_datasets.hpp and `stepcal foot` read them.
#include <optional>
#include <string>
#include <vector>

#include <tl/expected.hpp>

namespace stepcal::bench {

struct FootDatasetResult {
  std::string name;       // e.g. "x-io gait tracking, long walk"
  std::string file;       // under tests/data/
  std::string published;  // what the dataset's README states, in its words
  std::optional<double> published_closure_m;  // a final displacement published with the data
  double rate_hz = 0.0;
  int strides = 0;
  double path_m = 0.0;        // Σ stride lengths
  double closure_m = 0.0;     // horizontal end − start
  double closure_3d_m = 0.0;
  double duration_s = 0.0;
};

// `data_dir` holds foot-ins/ (tests/data of the source tree).
tl::expected<std::vector<FootDatasetResult>, std::string> run_foot_datasets(const std::string& data_dir);

}  // namespace stepcal::bench
