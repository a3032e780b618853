#pragma once
// Reads IMU samples from raw Xbus bytes (an .mtb log as `stepcal sim --out` or an Xsens
// recorder writes it) into nav::ImuSample, through the conversion of xbus_samples.hpp
// (the one stored walks use too). Protocol work is drivers/xbus's (Parser, MTData2
// decoder); turning packets into nav samples is the app's job, so that nav/ never sees
// a driver type. A file whose packets cannot be timed is refused.

#include <cstdint>
#include <functional>
#include <string>

#include <tl/expected.hpp>

#include "input/xbus_samples.hpp"
#include "stepcal/nav/imu_sample.hpp"

namespace stepcal::app {

using ImuMtbStats = XbusSampleStats;

// `rate_hz` (> 0) is only used when packets carry no SampleTimeFine. on_sample returns
// false to stop early. Errors name the file and what to do.
tl::expected<ImuMtbStats, std::string> read_imu_mtb(const std::string& path, double rate_hz,
                                                    const std::function<bool(const nav::ImuSample&)>& on_sample);

}  // namespace stepcal::app
