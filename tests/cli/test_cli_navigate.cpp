// `stepcal navigate` against `stepcal sim --pty`: with a stored profile it prints one
// position per gait cycle and the distance of the simulated route within a few percent
// (pocket only, and hybrid with the foot IMU); without a profile it refuses with the fix.
#include <doctest/doctest.h>

#include <fcntl.h>
#include <poll.h>
#include <stdlib.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <thread>

#include <algorithm>
#include <filesystem>
#include <regex>
#include <string>

#include <nlohmann/json.hpp>

#include "child_process.hpp"
#include "json_lines.hpp"
#include "run_command.hpp"
#include "sim_process.hpp"
#include "stepcal/storage/database.hpp"
#include "stepcal/storage/profiles.hpp"
#include "stepcal/storage/users.hpp"
#include "test_paths.hpp"

using namespace stepcal;
using nlohmann::json;
using stepcal::test::SimProcess;
namespace fs = std::filesystem;

namespace {

std::string exe() { return STEPCAL_EXE; }

struct Lab {
  std::string dir, db;
  Lab() {
    std::string tmpl = (fs::temp_directory_path() / "stepcal-navigate-XXXXXX").string();
    REQUIRE(::mkdtemp(tmpl.data()) != nullptr);
    dir = tmpl;
    db = dir + "/walks.db";
    auto r = test::run_command(exe() + " users add anna --db " + db);
    REQUIRE_MESSAGE(r.exit_code == 0, r.err);
  }
  ~Lab() {
    std::error_code ec;
    fs::remove_all(dir, ec);
  }
  // A trustworthy full calibration: the simulated user 2's true model.
  void add_profile(double slope, double offset) const {
    auto d = storage::Database::open(db);
    REQUIRE(d);
    auto u = storage::find_user(*d, "anna");
    REQUIRE(u);
    storage::Profile p;
    p.user_id = u->id;
    p.method = storage::CalibrationMethod::full;
    p.slope_m_per_deg = slope;
    p.offset_m = offset;
    p.offset_se_m = 0.01;
    p.n_strides = 150;
    p.trustworthy = true;
    REQUIRE(storage::add_profile(*d, p));
  }
};

// "route corridor: 217.0 s, 157 strides, 221.3 m; ..." from the simulator's stderr.
double route_distance_m(const std::string& sim_err) {
  std::smatch m;
  REQUIRE_MESSAGE(std::regex_search(sim_err, m, std::regex(R"(strides, ([0-9.]+) m;)")), sim_err);
  return std::stod(m[1]);
}

void check_track(const std::string& out, double true_distance_m, double tolerance) {
  const auto lines = test::json_lines(out);
  REQUIRE(lines.size() > 100);  // 157 strides of the pocket leg
  double last_t = -1.0;
  for (const auto& l : lines) {
    for (const char* k : {"t_s", "x_m", "y_m", "z_m", "heading_deg", "distance_m", "slope_m_per_deg", "offset_m"}) {
      REQUIRE(l.contains(k));
    }
    CHECK(l["t_s"].get<double>() >= last_t - 5.0);  // replayed first cycles may come a little late
    last_t = std::max(last_t, l["t_s"].get<double>());
  }
  const double d = lines.back()["distance_m"].get<double>();
  CHECK(d == doctest::Approx(true_distance_m).epsilon(tolerance).scale(0));
  CHECK(lines.back()["slope_m_per_deg"].get<double>() == doctest::Approx(0.0523));
}

// Reads and discards a port in the background: the simulator paces both devices by their
// reader, so a foot IMU nobody listens to would hold the pocket back.
class PortDrain {
 public:
  explicit PortDrain(const std::string& path) : fd_(::open(path.c_str(), O_RDONLY | O_NOCTTY | O_NONBLOCK)) {
    REQUIRE(fd_ >= 0);
    thread_ = std::thread([this] {
      char buf[4096];
      while (!stop_.load()) {
        pollfd p{fd_, POLLIN, 0};
        if (::poll(&p, 1, 50) <= 0) continue;
        if (::read(fd_, buf, sizeof buf) <= 0 && (p.revents & (POLLHUP | POLLERR)) != 0) break;
      }
    });
  }
  ~PortDrain() {
    stop_.store(true);
    thread_.join();
    ::close(fd_);
  }
  PortDrain(const PortDrain&) = delete;
  PortDrain& operator=(const PortDrain&) = delete;

 private:
  int fd_;
  std::atomic<bool> stop_{false};
  std::thread thread_;
};

}  // namespace

TEST_CASE("navigate: with a stored profile, positions per gait cycle and the route's distance") {
  Lab lab;
  lab.add_profile(0.0523, -0.7);  // the simulated user 2's true model
  SUBCASE("pocket only: the stored model") {
    const std::string sim_err = lab.dir + "/sim.err";
    SimProcess sim({"--route", "corridor", "--user", "2", "--pty"}, 2, sim_err);
    PortDrain foot(sim.paths.at(0));
    auto r = test::run_command(exe() + " navigate --user anna --pocket " + sim.paths.at(1) +
                               " --reconnect-timeout 1 --json --db " + lab.db);
    REQUIRE_MESSAGE(r.exit_code == 0, r.err);
    sim.wait_exit();
    check_track(r.out, route_distance_m(test::read_text(sim_err)), 0.03);
    CHECK(test::json_lines(r.out).back()["offset_m"].get<double>() == doctest::Approx(-0.7));
  }
  SUBCASE("with the foot IMU: hybrid, the offset calibrated on the way") {
    const std::string sim_err = lab.dir + "/sim.err";
    SimProcess sim({"--route", "corridor", "--user", "2", "--pty"}, 2, sim_err);
    auto r = test::run_command(exe() + " navigate --user anna --pocket " + sim.paths.at(1) + " --foot " +
                               sim.paths.at(0) + " --reconnect-timeout 1 --json --db " + lab.db);
    REQUIRE_MESSAGE(r.exit_code == 0, r.err);
    sim.wait_exit();
    check_track(r.out, route_distance_m(test::read_text(sim_err)), 0.03);
    CHECK(r.err.find("offset converged") != std::string::npos);
  }
}

TEST_CASE("navigate: Ctrl-C stops the devices and exits 130; nothing is stored") {
  Lab lab;
  lab.add_profile(0.0523, -0.7);
  SimProcess sim({"--route", "corridor", "--user", "2", "--pty", "--realtime"}, 2);
  test::ChildProcess nav({"navigate", "--user", "anna", "--pocket", sim.paths.at(1), "--foot", sim.paths.at(0), "--json",
                          "--db", lab.db});
  // Wait for the devices to be measuring, then a little walking.
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(20);
  while (nav.err().find("pocket: device") == std::string::npos && std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  std::this_thread::sleep_for(std::chrono::seconds(2));
  nav.signal(SIGINT);
  CHECK(nav.wait(std::chrono::seconds(20)) == 130);
  CHECK(nav.err().find("gait cycles") != std::string::npos);  // the final summary
  auto r = test::run_command(exe() + " walks list --json --db " + lab.db);
  REQUIRE(r.exit_code == 0);
  CHECK(json::parse(r.out).empty());
}

TEST_CASE("navigate: without a calibration it refuses with the fix") {
  Lab lab;
  auto r = test::run_command(exe() + " navigate --user anna --pocket /dev/null --db " + lab.db);
  CHECK(r.exit_code == 1);
  CHECK(r.err.find("no calibration yet") != std::string::npos);
  CHECK(r.err.find("stepcal calibrate") != std::string::npos);
  CHECK(std::count(r.err.begin(), r.err.end(), '\n') == 1);
  r = test::run_command(exe() + " navigate --help");
  CHECK(r.exit_code == 0);
  CHECK(r.out.find("stores no walk") != std::string::npos);
  CHECK(r.out.find("Examples:") != std::string::npos);
}
