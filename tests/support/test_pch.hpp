#pragma once
// The headers most test files include, precompiled once and reused by every test
// executable (tests/CMakeLists.txt, STEPCAL_TEST_PCH): a test file then costs its own
// code, not another parse of Eigen, Asio, nlohmann-json and the standard library.
// Only third-party and standard headers: a change to the project's own headers must not
// rebuild the precompiled header.
#include <algorithm>
#include <array>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <random>
#include <sstream>
#include <string>
#include <string_view>
#include <thread>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <boost/asio/io_context.hpp>
#include <boost/asio/post.hpp>
#include <boost/asio/steady_timer.hpp>
#include <doctest/doctest.h>
#include <fmt/core.h>
#include <nlohmann/json.hpp>
#include <tl/expected.hpp>
