#pragma once
// The estimators of a live walk, fed sample by sample: the foot INS (strides), the
// pocket INS (gait cycles, positions) and the online Calibrator that turns the pairs into
// the pocket INS's step model (design.md, "data flow of a live walk"). Used by
// `stepcal record` (status line) and `stepcal navigate` (positions); nav code only, no
// I/O: whoever reads the devices converts packets (live/packet_sample.hpp).
//
// Each push runs the INS and hands its events on at once: a stride or a gait cycle
// goes to the calibrator, and the calibrator's model is set on the pocket INS before
// the next cycle. Refused samples (nav input checks) are counted, the first reason kept.
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>

#include <tl/expected.hpp>

#include "stepcal/nav/calibration/calibrator.hpp"
#include "stepcal/nav/foot/foot_ins.hpp"
#include "stepcal/nav/imu_sample.hpp"
#include "stepcal/nav/pocket/pocket_ins.hpp"

namespace stepcal::app {

struct LiveNavigatorOptions {
  bool foot = true;  // a foot IMU is there (calibration from its strides)
  nav::calibration::CalibratorOptions calibration;
  nav::pocket::PocketInsOptions pocket;
  nav::foot::FootInsOptions foot_ins;
};

struct LiveNavigatorHandlers {
  std::function<void(const nav::pocket::GaitCycle&)> on_cycle;
  std::function<void(const nav::calibration::CalibrationEvent&)> on_calibration;
};

// What the status line shows.
struct LiveNavStatus {
  int foot_strides = 0;
  double foot_distance_m = 0.0;
  bool foot_aligned = false;
  int pocket_cycles = 0;
  double pocket_distance_m = 0.0;
  bool pocket_mounted = false;
  nav::calibration::Mode mode = nav::calibration::Mode::offset;
  nav::pocket::StepModel model;
  nav::calibration::OffsetStatus offset;
  bool converged = false;
  std::uint64_t foot_refused = 0, pocket_refused = 0;
};

class LiveNavigator {
 public:
  static tl::expected<LiveNavigator, std::string> create(const LiveNavigatorOptions& options,
                                                         LiveNavigatorHandlers handlers);
  LiveNavigator(LiveNavigator&&) noexcept;
  LiveNavigator& operator=(LiveNavigator&&) noexcept;
  ~LiveNavigator();

  void push_foot(const nav::ImuSample& s);
  void push_pocket(const nav::ImuSample& s);
  // End of the data: flushes both INS and the calibrator (their last events follow).
  void finish();

  [[nodiscard]] LiveNavStatus status() const;
  // The first refused sample's reason per INS (empty: none).
  [[nodiscard]] const std::string& foot_problem() const;
  [[nodiscard]] const std::string& pocket_problem() const;

 private:
  struct State;
  explicit LiveNavigator(std::unique_ptr<State> s);
  std::unique_ptr<State> s_;
};

}  // namespace stepcal::app
