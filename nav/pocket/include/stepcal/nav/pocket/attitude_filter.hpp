#pragma once
// Gravity-referenced attitude of the thigh IMU: the gyro is integrated and the tilt is
// pulled towards the measured specific force with a gain that depends on how much that
// measurement can be trusted — high when the thigh has been quasi-static for a moment
// (standing, sitting), a small floor while it moves: the swing's tangential and
// centripetal accelerations (several m/s²) and the centripetal acceleration of turns
// would otherwise tilt the estimate, and they largely average out over gait cycles
// (a complementary filter with adaptive accelerometer weighting, Mahony-style
// correction: ω_c = k·(f̂_b × û_b), û_b the estimated "up" in b).
// The yaw is not observable from gravity: it is the integrated rate about the vertical
// (plus optional corrections from outside, e.g. the magnetometer aid).

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "stepcal/nav/pocket/options.hpp"

namespace stepcal::nav::pocket {

class AttitudeFilter {
 public:
  explicit AttitudeFilter(const AttitudeOptions& options, double gravity_mps2 = 9.80665);

  // Level from a mean specific force (roll, pitch), yaw as given [rad, ENU].
  void initialize(const Eigen::Vector3d& acc_mean_mps2, double yaw_rad = 0.0);
  [[nodiscard]] bool initialized() const { return initialized_; }

  // One sample: bias-corrected rate [rad/s], specific force [m/s²], interval [s].
  void update(const Eigen::Vector3d& gyr_radps, const Eigen::Vector3d& acc_mps2, double dt_s);

  // Rotates the estimate about the navigation z axis (a heading correction) [rad].
  void rotate_yaw(double dpsi_rad);
  // Over a whole gait cycle of steady walking the thigh returns to where it was, so its
  // mean acceleration is ≈ 0 and the mean specific force is gravity: the tilt of that
  // mean from the vertical is the attitude's own tilt error. Removes `gain` (0..1) of it
  // when the span since the last mark lasted min_s..max_s and the mean's norm is within
  // norm_tolerance of g (a start or stop accelerates the body); always starts a new span.
  // Returns the tilt error found [rad] (0 if the span was not used).
  double level_over_span(double gain, double min_s, double max_s, double norm_tolerance);
  // Forget the span (a still period, a break: levelled otherwise).
  void reset_span() {
    span_f_n_.setZero();
    span_s_ = 0.0;
  }
  // |g| used by the weighting (e.g. the mean |f| measured while still).
  void set_gravity(double gravity_mps2) { g_ = gravity_mps2; }
  [[nodiscard]] double gravity_mps2() const { return g_; }

  [[nodiscard]] const Eigen::Quaterniond& q_nb() const { return q_; }
  // The navigation frame's up axis (0, 0, 1) seen in the body frame.
  [[nodiscard]] Eigen::Vector3d up_b() const;
  // The accelerometer weight used at the last update (0…1).
  [[nodiscard]] double last_weight() const { return weight_; }

 private:
  AttitudeOptions o_;
  double g_;
  double inv_acc_scale2_;
  double inv_rate_scale2_;
  double e_f_ = 0.0;  // moving average of (‖f‖ − g)²
  double e_w_ = 0.0;  // moving average of |ω|²
  Eigen::Quaterniond q_ = Eigen::Quaterniond::Identity();
  bool initialized_ = false;
  double weight_ = 0.0;
  Eigen::Vector3d span_f_n_ = Eigen::Vector3d::Zero();  // ∫ R_nb·f dt since the last mark
  double span_s_ = 0.0;
};

}  // namespace stepcal::nav::pocket
