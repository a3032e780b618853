#pragma once
// Error-state (indirect) Kalman filter around the strapdown mechanization, with closed-
// loop correction: after every update the estimated errors are fed back into the
// nominal state and reset to zero (OpenShoe's structure, Nilsson et al. 2012).
//
// Error state δx = [δp, δv, δθ, δb_a, δb_g] (N = 15) or [δp, δv, δθ] (N = 9), with
// δθ the attitude error in n: R_nb = (I + [δθ]×)·R̂_nb, and δb = b − b̂. Dynamics over
// one interval dt (first order):
//   δp ← δp + dt·δv
//   δv ← δv − dt·[f_n]×·δθ − dt·R_nb·δb_a + w_v,   E[w_v²] = q_a²·dt
//   δθ ← δθ − dt·R_nb·δb_g + w_θ,                   E[w_θ²] = q_g²·dt
//   δb ← δb + w_b,                                  E[w_b²] = q_b²·dt
// Updates use the Joseph form P = (I−KH)P(I−KH)ᵀ + KRKᵀ, and P is symmetrised after
// every step, so it stays symmetric positive semi-definite through thousands of
// zero-velocity updates per minute.

#include <cstdint>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "stepcal/nav/foot/options.hpp"
#include "stepcal/nav/foot/strapdown.hpp"

namespace stepcal::nav::foot {

// What one prediction step used (kept by the smoother to rebuild the transition).
struct StepRecord {
  Eigen::Matrix3d r_nb = Eigen::Matrix3d::Identity();
  Eigen::Vector3d f_n = Eigen::Vector3d::Zero();
  double dt_s = 0.0;
};

template <int N>
class ErrorStateFilter {
  static_assert(N == 9 || N == 15, "9 or 15 error states");

 public:
  using Matrix = Eigen::Matrix<double, N, N>;
  using Vector = Eigen::Matrix<double, N, 1>;
  static constexpr bool kBiases = N == 15;
  static constexpr int kP = 0, kV = 3, kTh = 6, kBa = 9, kBg = 12;

  ErrorStateFilter(const FilterOptions& options, double gravity_mps2);

  // Starts at `x` with bias estimates and the initial covariance of the options.
  void initialize(const NavState& x, const Eigen::Vector3d& acc_bias, const Eigen::Vector3d& gyr_bias,
                  double yaw_sigma_rad);

  // Mechanizes one interval-mean sample (raw rate and specific force; the filter
  // removes its bias estimates and `w_extra_n`, a rate in n to remove such as the
  // Earth's) and propagates the covariance.
  void predict(std::int64_t t_ns, const Eigen::Vector3d& gyr_radps, const Eigen::Vector3d& acc_mps2, double dt_s,
               const Eigen::Vector3d& w_extra_n);

  // A sample with no interval to integrate (same time as the previous one, or the first
  // after a break): only the time moves.
  void hold(std::int64_t t_ns);

  // Zero-velocity update: v = 0 with σ² = zupt_sigma_mps² + (zupt_sigma_per_radps·|ω|)²,
  // ω the bias-corrected rate of this sample (a rolling foot moves its IMU).
  void zupt(const Eigen::Vector3d& gyr_radps);
  // Zero angular rate update (15 states only; a no-op for 9): the raw rate, less
  // w_extra_b (the Earth's rate in b), is the gyro bias; σ = zaru_sigma_radps ×
  // sigma_scale (1/√n for the mean of n samples).
  void zaru(const Eigen::Vector3d& gyr_radps, const Eigen::Vector3d& w_extra_b, double sigma_scale = 1.0);
  // Heading hold: the horizontal direction of body axis `axis` (0, 1, 2) stays at
  // yaw_ref_rad. Returns false (no update) if that axis is too close to vertical.
  bool heading_hold(int axis, double yaw_ref_rad);
  // After a break: velocity unknown (σ_v), attitude less certain (σ_θ added).
  void restart_velocity(double sigma_v, double sigma_theta);
  // Tilt from gravity (the first still samples after lost data): rotates the attitude
  // about the horizontal axis that takes the mean specific force `f_b` (bias-corrected
  // here) to the vertical, by the smallest angle, and sets the horizontal attitude
  // variance to sigma_tilt² (its correlations dropped); the yaw part is left as it was.
  // Returns the tilt angle corrected [rad].
  double relevel(const Eigen::Vector3d& f_b, double sigma_tilt);
  // Lost rotation about the vertical (samples lost while the foot turned): adds var to
  // the yaw variance.
  void add_yaw_variance(double var_rad2) { p_(kTh + 2, kTh + 2) += var_rad2; }
  // Samples lost for t_s while the foot moved: its mean acceleration over them is off
  // the interpolated one by an unknown amount of σ sigma_a per axis, which makes the
  // velocity (σ_a·t) and position (σ_a·t²/2) errors, fully correlated; a ZUPT after it
  // then corrects velocity and position rather than the attitude.
  void add_lost_acceleration(double sigma_a, double t_s) {
    const double s2 = sigma_a * sigma_a;
    for (int i = 0; i < 3; ++i) {
      p_(kV + i, kV + i) += s2 * t_s * t_s;
      p_(kP + i, kV + i) += 0.5 * s2 * t_s * t_s * t_s;
      p_(kV + i, kP + i) += 0.5 * s2 * t_s * t_s * t_s;
      p_(kP + i, kP + i) += 0.25 * s2 * t_s * t_s * t_s * t_s;
    }
  }
  // A measurement of the yaw error δθ_z (rotation about the vertical, true minus
  // estimate) with variance var_rad2 that corrects the yaw alone: the error it measures
  // was made by rotation lost just now, not by the path walked, so position, velocity
  // and the other states keep their estimates (their correlation with the yaw shrinks as
  // the yaw variance does). Returns the gain.
  double yaw_update(double innovation_rad, double var_rad2);
  // The angle between the estimated vertical and the one `f_b` (bias-corrected) shows [rad].
  [[nodiscard]] double tilt_error(const Eigen::Vector3d& f_b) const;
  // A known trend of the gyro bias [rad/s²] (a warming sensor), added to the bias
  // estimate at every predict() (15 states only). Default zero.
  void set_gyr_bias_drift(const Eigen::Vector3d& drift_radps2) { b_g_drift_ = drift_radps2; }
  // A direct measurement of the gyro bias's component along the unit vector u_b [rad/s]
  // with variance var_rad2ps2 (15 states only): the mean rate of a still foot, as a
  // trend of them sees it.
  void gyr_bias_update(const Eigen::Vector3d& u_b, double bias_along_u_radps, double var_rad2ps2);

  [[nodiscard]] const NavState& nav() const { return x_; }
  // The next predict() integrates without the previous interval (after a gap).
  void reset_strapdown_history() { strapdown_.reset_history(); }
  [[nodiscard]] const Eigen::Vector3d& acc_bias() const { return b_a_; }
  [[nodiscard]] const Eigen::Vector3d& gyr_bias() const { return b_g_; }
  [[nodiscard]] const Matrix& covariance() const { return p_; }
  [[nodiscard]] const StepRecord& last_step() const { return step_; }
  // Sum of the corrections fed back since the last predict() (for the smoother).
  [[nodiscard]] const Vector& corrections() const { return dx_sum_; }
  // Process-noise diagonal of a step (for the smoother).
  [[nodiscard]] Vector process_noise(const StepRecord& step) const;
  // P ← F·P·Fᵀ + diag(q) for the transition F of `step` (exactly symmetric result).
  static void propagate(Matrix& p, const StepRecord& step, const Vector& q);
  // F·P (for the smoother's gain).
  static Matrix f_times(const Matrix& p, const StepRecord& step);
  // Applies an error estimate to a nominal state (the closed-loop feedback).
  static void inject(const Vector& dx, NavState& x, Eigen::Vector3d& b_a, Eigen::Vector3d& b_g);
  // The yaw of a body axis and its derivative with respect to δθ.
  static bool axis_heading(const Eigen::Matrix3d& r_nb, int axis, double& yaw, Eigen::Vector3d& h_theta);

 private:
  template <int S>
  void update_block(const Eigen::Vector3d& innovation, double r);
  template <int S>
  void update_row(const Eigen::Vector3d& h, double innovation, double r);
  void feed_back(const Vector& dx);
  void mirror_upper();

  FilterOptions o_;
  Strapdown strapdown_;
  NavState x_;
  Eigen::Vector3d b_a_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d b_g_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d b_g_drift_ = Eigen::Vector3d::Zero();
  Matrix p_ = Matrix::Zero();
  Vector dx_sum_ = Vector::Zero();
  StepRecord step_;
};

extern template class ErrorStateFilter<9>;
extern template class ErrorStateFilter<15>;

}  // namespace stepcal::nav::foot
