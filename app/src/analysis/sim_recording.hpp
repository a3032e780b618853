#pragma once
// One simulated walk as the bytes `stepcal sim --out DIR` writes to foot.mtb and
// pocket.mtb (the same devices, seeds and output configuration: MTw-grade sensors at
// 100 Hz), kept in memory, and read back through the app's Xbus decoder
// (input/xbus_samples.hpp, the conversion `stepcal pocket` applies to an .mtb file).
// The ground truth comes straight from the walk, as gt_points.csv would carry it.
#include <cstdint>
#include <string>
#include <vector>

#include <tl/expected.hpp>

#include "analysis/walk_analysis.hpp"
#include "stepcal/nav/eval/gt_points.hpp"
#include "stepcal/sim/walker.hpp"

namespace stepcal::app {

struct SimRecording {
  std::string name;  // e.g. "user 2, building, seed 22"
  std::vector<std::uint8_t> foot_mtb, pocket_mtb;
  std::vector<nav::eval::GtPoint> points;
  double duration_s = 0.0;
  double true_distance_m = 0.0;  // Σ true stride lengths (horizontal), as `stepcal sim` prints it
  int true_strides = 0;
};

// Generates the walk of `route` ("calibration", "building", ...) for preset user 1..4.
tl::expected<SimRecording, std::string> simulate_recording(const std::string& route, int user, std::uint64_t seed);

// The recording's bytes of one IMU as an analysis source (`mtb` is referenced: it must
// outlive the source).
SampleSource mtb_source(const std::string& name, const std::vector<std::uint8_t>& mtb);

}  // namespace stepcal::app
