#include "live/packet_sample.hpp"

#include "stepcal/xbus/mtdata2.hpp"

namespace stepcal::app {

namespace {
Eigen::Vector3d vec(const std::array<double, 3>& v) { return {v[0], v[1], v[2]}; }
}  // namespace

std::optional<nav::ImuSample> to_imu_sample(const device::DevicePacket& p) {
  if (!p.t_device_ns || !p.acc_mps2 || !p.gyr_radps) return std::nullopt;
  nav::ImuSample s;
  s.t_ns = *p.t_device_ns;
  s.acc_mps2 = vec(*p.acc_mps2);
  s.gyr_radps = vec(*p.gyr_radps);
  if (p.mag) s.mag_b = vec(*p.mag);
  if (p.status_word) {
    s.acc_clipped = (*p.status_word & xbus::kStatusAccClipped) != 0U;
    s.gyr_clipped = (*p.status_word & xbus::kStatusGyrClipped) != 0U;
  }
  return s;
}

}  // namespace stepcal::app
