#include "stepcal/nav/foot/error_state_filter.hpp"

#include <cmath>

#include "stepcal/nav/rotation.hpp"

namespace stepcal::nav::foot {

template <int N>
ErrorStateFilter<N>::ErrorStateFilter(const FilterOptions& options, double gravity_mps2)
    : o_(options), strapdown_(gravity_mps2) {}

template <int N>
void ErrorStateFilter<N>::initialize(const NavState& x, const Eigen::Vector3d& acc_bias,
                                     const Eigen::Vector3d& gyr_bias, double yaw_sigma_rad) {
  x_ = x;
  b_a_ = acc_bias;
  b_g_ = gyr_bias;
  strapdown_.reset_history();
  p_.setZero();
  const auto sq = [](double v) { return v * v; };
  p_.diagonal().template segment<3>(kP).setConstant(sq(o_.init_pos_sigma_m));
  p_.diagonal().template segment<3>(kV).setConstant(sq(o_.init_vel_sigma_mps));
  p_(kTh, kTh) = p_(kTh + 1, kTh + 1) = sq(o_.init_tilt_sigma_rad);
  p_(kTh + 2, kTh + 2) = sq(yaw_sigma_rad);
  if constexpr (kBiases) {
    p_.diagonal().template segment<3>(kBa).setConstant(sq(o_.init_acc_bias_sigma_mps2));
    p_.diagonal().template segment<3>(kBg).setConstant(sq(o_.init_gyr_bias_sigma_radps));
  }
  dx_sum_.setZero();
}

namespace {

// A 3×3 block held in registers (column-major), with the few operations the covariance
// propagation needs written out element by element: Eigen's generic kernels for 3×3
// blocks of a 15×15 matrix are not inlined and cost several times more, and loops of
// three are not always unrolled at -O2 (bench/bench_foot.cpp measures this).
struct B3 {
  double a0, a1, a2, b0, b1, b2, c0, c1, c2;  // columns a, b, c
};

template <int N>
inline B3 load(const double* p, int i, int j) {
  const double* q = p + 3 * i + N * 3 * j;
  return {q[0], q[1], q[2], q[N], q[N + 1], q[N + 2], q[2 * N], q[2 * N + 1], q[2 * N + 2]};
}

// Stores b at block (i, j) and its transpose at (j, i) (i < j).
template <int N>
inline void store_pair(double* p, int i, int j, const B3& b) {
  double* q = p + 3 * i + N * 3 * j;
  q[0] = b.a0, q[1] = b.a1, q[2] = b.a2;
  q[N] = b.b0, q[N + 1] = b.b1, q[N + 2] = b.b2;
  q[2 * N] = b.c0, q[2 * N + 1] = b.c1, q[2 * N + 2] = b.c2;
  double* t = p + 3 * j + N * 3 * i;
  t[0] = b.a0, t[1] = b.b0, t[2] = b.c0;
  t[N] = b.a1, t[N + 1] = b.b1, t[N + 2] = b.c1;
  t[2 * N] = b.a2, t[2 * N + 1] = b.b2, t[2 * N + 2] = b.c2;
}

// Stores the symmetric part of b at the diagonal block (i, i).
template <int N>
inline void store_diag(double* p, int i, const B3& b) {
  double* q = p + 3 * i + N * 3 * i;
  const double ab = 0.5 * (b.a1 + b.b0), ac = 0.5 * (b.a2 + b.c0), bc = 0.5 * (b.b2 + b.c1);
  q[0] = b.a0, q[1] = ab, q[2] = ac;
  q[N] = ab, q[N + 1] = b.b1, q[N + 2] = bc;
  q[2 * N] = ac, q[2 * N + 1] = bc, q[2 * N + 2] = b.c2;
}

inline B3 from(const Eigen::Matrix3d& e) {
  const double* d = e.data();
  return {d[0], d[1], d[2], d[3], d[4], d[5], d[6], d[7], d[8]};
}

// x + s·y
inline B3 axpy(const B3& x, double s, const B3& y) {
  return {x.a0 + s * y.a0, x.a1 + s * y.a1, x.a2 + s * y.a2, x.b0 + s * y.b0, x.b1 + s * y.b1,
          x.b2 + s * y.b2, x.c0 + s * y.c0, x.c1 + s * y.c1, x.c2 + s * y.c2};
}

// x + m·y
inline B3 add_mul(const B3& x, const B3& m, const B3& y) {
  auto col = [&m](double y0, double y1, double y2, double& r0, double& r1, double& r2) {
    r0 += m.a0 * y0 + m.b0 * y1 + m.c0 * y2;
    r1 += m.a1 * y0 + m.b1 * y1 + m.c1 * y2;
    r2 += m.a2 * y0 + m.b2 * y1 + m.c2 * y2;
  };
  B3 r = x;
  col(y.a0, y.a1, y.a2, r.a0, r.a1, r.a2);
  col(y.b0, y.b1, y.b2, r.b0, r.b1, r.b2);
  col(y.c0, y.c1, y.c2, r.c0, r.c1, r.c2);
  return r;
}

// x + y·mᵀ: column k of y·mᵀ is Σ_l y_col(l)·m(k, l).
inline B3 add_mul_t(const B3& x, const B3& y, const B3& m) {
  auto col = [&y](double m0, double m1, double m2, double& r0, double& r1, double& r2) {
    r0 += y.a0 * m0 + y.b0 * m1 + y.c0 * m2;
    r1 += y.a1 * m0 + y.b1 * m1 + y.c1 * m2;
    r2 += y.a2 * m0 + y.b2 * m1 + y.c2 * m2;
  };
  B3 r = x;
  col(m.a0, m.b0, m.c0, r.a0, r.a1, r.a2);  // row 0 of m
  col(m.a1, m.b1, m.c1, r.b0, r.b1, r.b2);  // row 1
  col(m.a2, m.b2, m.c2, r.c0, r.c1, r.c2);  // row 2
  return r;
}

}  // namespace

template <int N>
void ErrorStateFilter<N>::propagate(Matrix& p, const StepRecord& s, const Vector& q) {
  // Y = F·P·Fᵀ + Q by 3×3 blocks (0 = δp, 1 = δv, 2 = δθ, 3 = δb_a, 4 = δb_g), with
  // F = I + dt·A: G = F·P has the block rows
  //   G0j = P0j + dt·P1j,  G1j = P1j + S·P2j + B·P3j,  G2j = P2j + B·P4j,  G3j, G4j = P3j, P4j
  // (S = −dt·[f_n]×, B = −dt·R_nb), and Y = G·Fᵀ has the block columns
  //   Yi0 = Gi0 + dt·Gi1,  Yi1 = Gi1 + Gi2·Sᵀ + Gi3·Bᵀ,  Yi2 = Gi2 + Gi4·Bᵀ.
  // Only the upper blocks are computed; the lower ones are their transposes, so the
  // result is exactly symmetric (18 3×3 products instead of a dense 15×15 triple; the
  // δb blocks do not change but for Q).
  const double dt = s.dt_s;
  const B3 sm = from(skew(s.f_n) * (-dt));
  double* d = p.data();
  if constexpr (kBiases) {
    const B3 b = from(s.r_nb * (-dt));
    B3 g0[5];
    for (int j = 0; j < 5; ++j) g0[j] = axpy(load<N>(d, 0, j), dt, load<N>(d, 1, j));
    B3 g1[5];
    for (int j = 1; j < 5; ++j) g1[j] = add_mul(add_mul(load<N>(d, 1, j), sm, load<N>(d, 2, j)), b, load<N>(d, 3, j));
    B3 g2[5];
    for (int j = 2; j < 5; ++j) g2[j] = add_mul(load<N>(d, 2, j), b, load<N>(d, 4, j));
    store_diag<N>(d, 0, axpy(g0[0], dt, g0[1]));
    store_pair<N>(d, 0, 1, add_mul_t(add_mul_t(g0[1], g0[2], sm), g0[3], b));
    store_pair<N>(d, 0, 2, add_mul_t(g0[2], g0[4], b));
    store_pair<N>(d, 0, 3, g0[3]);
    store_pair<N>(d, 0, 4, g0[4]);
    store_diag<N>(d, 1, add_mul_t(add_mul_t(g1[1], g1[2], sm), g1[3], b));
    store_pair<N>(d, 1, 2, add_mul_t(g1[2], g1[4], b));
    store_pair<N>(d, 1, 3, g1[3]);
    store_pair<N>(d, 1, 4, g1[4]);
    store_diag<N>(d, 2, add_mul_t(g2[2], g2[4], b));
    store_pair<N>(d, 2, 3, g2[3]);
    store_pair<N>(d, 2, 4, g2[4]);
  } else {
    B3 g0[3];
    for (int j = 0; j < 3; ++j) g0[j] = axpy(load<N>(d, 0, j), dt, load<N>(d, 1, j));
    const B3 g11 = add_mul(load<N>(d, 1, 1), sm, load<N>(d, 2, 1));
    const B3 g12 = add_mul(load<N>(d, 1, 2), sm, load<N>(d, 2, 2));
    store_diag<N>(d, 0, axpy(g0[0], dt, g0[1]));
    store_pair<N>(d, 0, 1, add_mul_t(g0[1], g0[2], sm));
    store_pair<N>(d, 0, 2, g0[2]);
    store_diag<N>(d, 1, add_mul_t(g11, g12, sm));
    store_pair<N>(d, 1, 2, g12);
  }
  p.diagonal() += q;
}

template <int N>
typename ErrorStateFilter<N>::Matrix ErrorStateFilter<N>::f_times(const Matrix& p, const StepRecord& s) {
  // G = F·P by block rows (see propagate); for the smoother, not on the hot path.
  const double dt = s.dt_s;
  const Eigen::Matrix3d sm = skew(s.f_n) * (-dt);
  Matrix g = p;
  g.template middleRows<3>(kP) += dt * p.template middleRows<3>(kV);
  g.template middleRows<3>(kV) += sm * p.template middleRows<3>(kTh);
  if constexpr (kBiases) {
    const Eigen::Matrix3d b = s.r_nb * (-dt);
    g.template middleRows<3>(kV) += b * p.template middleRows<3>(kBa);
    g.template middleRows<3>(kTh) += b * p.template middleRows<3>(kBg);
  }
  return g;
}

template <int N>
typename ErrorStateFilter<N>::Vector ErrorStateFilter<N>::process_noise(const StepRecord& s) const {
  Vector q = Vector::Zero();
  const double dt = s.dt_s;
  q.template segment<3>(kV).setConstant(o_.acc_noise_density * o_.acc_noise_density * dt);
  q.template segment<3>(kTh).setConstant(o_.gyr_noise_density * o_.gyr_noise_density * dt);
  if constexpr (kBiases) {
    q.template segment<3>(kBa).setConstant(o_.acc_bias_random_walk * o_.acc_bias_random_walk * dt);
    q.template segment<3>(kBg).setConstant(o_.gyr_bias_random_walk * o_.gyr_bias_random_walk * dt);
  }
  return q;
}

template <int N>
void ErrorStateFilter<N>::predict(std::int64_t t_ns, const Eigen::Vector3d& gyr_radps,
                                  const Eigen::Vector3d& acc_mps2, double dt_s, const Eigen::Vector3d& w_extra_n) {
  dx_sum_.setZero();
  if constexpr (kBiases) b_g_ += b_g_drift_ * dt_s;
  Eigen::Vector3d w_b = gyr_radps - b_g_;
  if (!w_extra_n.isZero()) w_b -= x_.q_nb.conjugate() * w_extra_n;
  const Eigen::Vector3d f_b = acc_mps2 - b_a_;
  const StepResult r = strapdown_.step(x_, w_b, f_b, dt_s);
  x_.t_ns = t_ns;
  step_.r_nb = r.r_nb;
  step_.f_n = r.f_n;
  step_.dt_s = dt_s;

  propagate(p_, step_, process_noise(step_));
}

template <int N>
void ErrorStateFilter<N>::hold(std::int64_t t_ns) {
  x_.t_ns = t_ns;
  dx_sum_.setZero();
  step_ = StepRecord{};
  step_.r_nb = x_.q_nb.toRotationMatrix();
}

template <int N>
void ErrorStateFilter<N>::inject(const Vector& dx, NavState& x, Eigen::Vector3d& b_a, Eigen::Vector3d& b_g) {
  x.p_n += dx.template segment<3>(kP);
  x.v_n += dx.template segment<3>(kV);
  x.q_nb = (quat_from_rotvec(dx.template segment<3>(kTh)) * x.q_nb).normalized();
  if constexpr (kBiases) {
    b_a += dx.template segment<3>(kBa);
    b_g += dx.template segment<3>(kBg);
  }
}

template <int N>
void ErrorStateFilter<N>::feed_back(const Vector& dx) {
  inject(dx, x_, b_a_, b_g_);
  dx_sum_ += dx;
}

// Joseph-form update for a measurement of the three states S..S+2 (H = [0 … I … 0]),
// multiplied out so that only one triangle has to be computed:
//   (I − KH) P (I − KH)ᵀ + K R Kᵀ = P − K Uᵀ − U Kᵀ + K (H P Hᵀ + R) Kᵀ,  U = P Hᵀ,
// i.e. P ← P − K Uᵀ + W Kᵀ with W = K (H P Hᵀ + R) − U. Valid for any gain K (the point
// of the Joseph form; here the optimal K = U (H P Hᵀ + R)⁻¹). The upper triangle is
// computed column by column and mirrored, so P stays exactly symmetric.
template <int N>
template <int S>
void ErrorStateFilter<N>::update_block(const Eigen::Vector3d& innovation, double r) {
  const Eigen::Matrix<double, N, 3> u = p_.template middleCols<3>(S);
  Eigen::Matrix3d s = u.template middleRows<3>(S);
  s.diagonal().array() += r;
  const Eigen::Matrix<double, N, 3> k = u.lazyProduct(s.inverse());
  const Vector dx = k.lazyProduct(innovation);
  const Eigen::Matrix<double, N, 3> w = k.lazyProduct(s) - u;
  const double* k0 = k.data();  // column-major: column c of K at k.data() + c·N
  const double* k1 = k0 + N;
  const double* k2 = k0 + 2 * N;
  const double* w0 = w.data();
  const double* w1 = w0 + N;
  const double* w2 = w0 + 2 * N;
  for (int j = 0; j < N; ++j) {
    double* col = p_.data() + static_cast<std::ptrdiff_t>(j) * N;
    const double a0 = -u(j, 0), a1 = -u(j, 1), a2 = -u(j, 2);
    const double b0 = k0[j], b1 = k1[j], b2 = k2[j];
    for (int i = 0; i <= j; ++i) {
      col[i] += k0[i] * a0 + k1[i] * a1 + k2[i] * a2 + w0[i] * b0 + w1[i] * b1 + w2[i] * b2;
    }
  }
  mirror_upper();
  feed_back(dx);
}

// The same for one scalar measurement whose H row is h on the three states S..S+2 only.
template <int N>
template <int S>
void ErrorStateFilter<N>::update_row(const Eigen::Vector3d& h, double innovation, double r) {
  const Vector u = p_.template middleCols<3>(S).lazyProduct(h);
  const double s = h.dot(u.template segment<3>(S)) + r;
  const Vector k = u / s;
  const Vector dx = k * innovation;
  const Vector w = k * s - u;
  for (int j = 0; j < N; ++j) {
    double* col = p_.data() + static_cast<std::ptrdiff_t>(j) * N;
    for (int i = 0; i <= j; ++i) col[i] += -k(i) * u(j) + w(i) * k(j);
  }
  mirror_upper();
  feed_back(dx);
}

template <int N>
void ErrorStateFilter<N>::mirror_upper() {
  for (int j = 0; j < N; ++j) {
    for (int i = j + 1; i < N; ++i) p_(i, j) = p_(j, i);
  }
}

template <int N>
void ErrorStateFilter<N>::zupt(const Eigen::Vector3d& gyr_radps) {
  const double roll = o_.zupt_sigma_per_radps * (gyr_radps - b_g_).norm();
  update_block<kV>(-x_.v_n, o_.zupt_sigma_mps * o_.zupt_sigma_mps + roll * roll);
}

template <int N>
void ErrorStateFilter<N>::zaru(const Eigen::Vector3d& gyr_radps, const Eigen::Vector3d& w_extra_b, double sigma_scale) {
  if constexpr (kBiases) {
    const double sigma = o_.zaru_sigma_radps * sigma_scale;
    update_block<kBg>(gyr_radps - w_extra_b - b_g_, sigma * sigma);
  }
}

template <int N>
bool ErrorStateFilter<N>::axis_heading(const Eigen::Matrix3d& r_nb, int axis, double& yaw, Eigen::Vector3d& h_theta) {
  const Eigen::Vector3d a = r_nb.col(axis);
  const double h2 = a.x() * a.x() + a.y() * a.y();
  // Within ~25° of vertical the horizontal direction is ill-defined.
  if (h2 < 0.18) return false;
  yaw = std::atan2(a.y(), a.x());
  // ψ = atan2(a_y, a_x), δa = δθ × a  ⇒  δψ = δθ_z − a_z (a_x δθ_x + a_y δθ_y) / h².
  h_theta = Eigen::Vector3d(-a.z() * a.x() / h2, -a.z() * a.y() / h2, 1.0);
  return true;
}

template <int N>
bool ErrorStateFilter<N>::heading_hold(int axis, double yaw_ref_rad) {
  double yaw = 0.0;
  Eigen::Vector3d h;
  if (!axis_heading(x_.q_nb.toRotationMatrix(), axis, yaw, h)) return false;
  update_row<kTh>(h, wrap_pi(yaw_ref_rad - yaw), o_.heading_sigma_rad * o_.heading_sigma_rad);
  return true;
}

template <int N>
void ErrorStateFilter<N>::restart_velocity(double sigma_v, double sigma_theta) {
  x_.v_n.setZero();
  p_.template middleRows<3>(kV).setZero();
  p_.template middleCols<3>(kV).setZero();
  p_.diagonal().template segment<3>(kV).setConstant(sigma_v * sigma_v);
  p_.diagonal().template segment<3>(kTh).array() += sigma_theta * sigma_theta;
  strapdown_.reset_history();
  dx_sum_.setZero();
}

template <int N>
double ErrorStateFilter<N>::yaw_update(double innovation_rad, double var_rad2) {
  constexpr int i = kTh + 2;
  const double k = p_(i, i) / (p_(i, i) + var_rad2);
  x_.q_nb = (quat_from_rotvec(Eigen::Vector3d(0.0, 0.0, k * innovation_rad)) * x_.q_nb).normalized();
  // (I − K H) P (I − K H)ᵀ + K R Kᵀ with K = k in the yaw row only.
  const double d = (1.0 - k) * p_(i, i);
  p_.row(i) *= 1.0 - k;
  p_.col(i) *= 1.0 - k;
  p_(i, i) = d;
  return k;
}

template <int N>
double ErrorStateFilter<N>::tilt_error(const Eigen::Vector3d& f_b) const {
  const Eigen::Vector3d f_n = x_.q_nb * (f_b - b_a_);
  return std::atan2(f_n.head<2>().norm(), f_n.z());
}

template <int N>
double ErrorStateFilter<N>::relevel(const Eigen::Vector3d& f_b, double sigma_tilt) {
  const Eigen::Vector3d f_n = (x_.q_nb * (f_b - b_a_)).normalized();
  const Eigen::Vector3d axis = f_n.cross(Eigen::Vector3d::UnitZ());
  const double angle = std::atan2(axis.norm(), f_n.z());
  if (axis.norm() > 1e-12) {
    x_.q_nb = (quat_from_rotvec(axis.normalized() * angle) * x_.q_nb).normalized();
  }
  // The horizontal attitude errors are now those of the level from gravity; their
  // correlations with everything else are gone. The yaw error is kept.
  for (int i = kTh; i < kTh + 2; ++i) {
    p_.row(i).setZero();
    p_.col(i).setZero();
    p_(i, i) = sigma_tilt * sigma_tilt;
  }
  strapdown_.reset_history();
  return angle;
}

template <int N>
void ErrorStateFilter<N>::gyr_bias_update(const Eigen::Vector3d& u, double bias_along_u, double var) {
  if constexpr (kBiases) update_row<kBg>(u, bias_along_u - u.dot(b_g_), var);
}

template class ErrorStateFilter<9>;
template class ErrorStateFilter<15>;

}  // namespace stepcal::nav::foot
