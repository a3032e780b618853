// `stepcal record` against `stepcal sim --pty` children: a whole walk with nothing lost
// and exported as decodable .mtb files, Ctrl-C and SIGKILL in the middle of a walk, an
// IMU unplugged for good mid-walk, and the one-line errors (missing port, unknown user).
#include <doctest/doctest.h>

#include <signal.h>
#include <stdlib.h>
#include <unistd.h>

#include <chrono>
#include <cstdint>
#include <algorithm>
#include <filesystem>
#include <regex>
#include <string>
#include <thread>
#include <vector>

#include <nlohmann/json.hpp>

#include "child_process.hpp"
#include "run_command.hpp"
#include "sim_process.hpp"
#include "stepcal/storage/database.hpp"
#include "stepcal/storage/walks.hpp"
#include "stepcal/storage/crc32.hpp"
#include "stepcal/xbus/messages.hpp"
#include "stepcal/xbus/mtdata2.hpp"
#include "stepcal/xbus/parser.hpp"
#include "test_paths.hpp"

using namespace stepcal;
using nlohmann::json;
using stepcal::test::ChildProcess;
using stepcal::test::SimProcess;
namespace fs = std::filesystem;

namespace {

std::string exe() { return STEPCAL_EXE; }

// A private folder with a database holding the user "anna".
struct Lab {
  std::string dir;
  std::string db;
  Lab() {
    std::string tmpl = (fs::temp_directory_path() / "stepcal-record-XXXXXX").string();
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
  [[nodiscard]] storage::Database open() const {
    storage::OpenOptions o;
    o.create = false;
    auto d = storage::Database::open(db, o);
    REQUIRE_MESSAGE(d.has_value(), d.error().to_string());
    return std::move(*d);
  }
};

// What the recorder must store of `role`: "foot: 21690 MTData2 packets sent, 21686 of them in
// measurement the host started" from the simulator's stderr gives 21686. The rest were sent
// by the device found streaming before the recorder's GoToConfig reached it (none or a few,
// as the machine's load has it) and are rightly not stored.
std::int64_t packets_sent(const std::string& sim_err, const std::string& role) {
  std::smatch m;
  const std::regex re(role + ": [0-9]+ MTData2 packets sent, ([0-9]+) of them in measurement the host started");
  REQUIRE_MESSAGE(std::regex_search(sim_err, m, re), sim_err);
  return std::stoll(m[1]);
}

struct Decoded {
  std::int64_t data = 0;             // MTData2 frames
  std::int64_t before_data = 0;      // messages before the first MTData2 (the header)
  bool header_has_configuration = false, header_has_device_id = false;
  std::uint64_t checksum_errors = 0, skipped = 0;
};

Decoded decode_file(const std::string& path) {
  const auto bytes = test::read_bytes(path);
  Decoded d;
  xbus::Parser p;
  auto on = [&](const xbus::MessageView& m) {
    if (m.mid == xbus::kMidMTData2) {
      ++d.data;
      return;
    }
    if (d.data > 0) return;
    ++d.before_data;
    d.header_has_configuration = d.header_has_configuration || m.mid == xbus::mid::configuration;
    d.header_has_device_id = d.header_has_device_id || m.mid == xbus::mid::device_id;
  };
  p.feed(bytes, on);
  p.finish(on);
  d.checksum_errors = p.stats().checksum_errors;
  d.skipped = p.stats().skipped_bytes;
  return d;
}

// Waits until the walk being recorded has at least `samples` stored (or times out).
std::int64_t wait_for_samples(const Lab& lab, std::int64_t samples, std::chrono::seconds timeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  std::int64_t seen = 0;
  while (std::chrono::steady_clock::now() < deadline) {
    if (fs::exists(lab.db)) {
      storage::OpenOptions o;
      o.create = false;
      o.read_only = true;
      if (auto db = storage::Database::open(lab.db, o)) {
        if (auto walks = storage::list_walks(*db); walks && !walks->empty()) {
          seen = walks->front().samples;
          if (seen >= samples) return seen;
        }
      }
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  return seen;
}

}  // namespace

TEST_CASE("record: a whole simulated walk, both roles, nothing lost, exported as decodable .mtb") {
  Lab lab;
  const std::string sim_err = lab.dir + "/sim.err";
  const std::string truth = lab.dir + "/truth";
  SimProcess sim({"--route", "corridor", "--user", "2", "--seed", "7", "--pty", "--truth", truth}, 2, sim_err);
  auto r = test::run_command(exe() + " record --user anna --foot " + sim.paths.at(0) + " --pocket " + sim.paths.at(1) +
                             " --reconnect-timeout 1 --json --notes corridor --gt " + truth + "/gt_points.csv --db " +
                             lab.db);
  REQUIRE_MESSAGE(r.exit_code == 0, r.err);
  REQUIRE(sim.wait_exit() == 0);
  const std::string sim_text = test::read_text(sim_err);
  const json j = json::parse(r.out);
  const std::int64_t id = j["walk_id"].get<std::int64_t>();
  CHECK(j["status"] == "complete");
  CHECK(j["end"] == "devices_ended");
  CHECK(r.err.find("both devices have ended") != std::string::npos);
  // No status line without a terminal: no carriage returns or escapes on stderr.
  CHECK(r.err.find('\r') == std::string::npos);
  CHECK(r.err.find('\x1b') == std::string::npos);

  auto db = lab.open();
  auto walk = storage::find_walk(db, id);
  REQUIRE(walk);
  CHECK(walk->status == storage::WalkStatus::complete);
  CHECK(walk->notes == "corridor; ground truth: " + truth + "/gt_points.csv");  // no ground-truth table in storage
  CHECK(walk->foot_device_id == 0x00B42A01U);
  CHECK(walk->pocket_device_id == 0x00B42A02U);
  CHECK(walk->lost_samples == 0);
  auto roles = storage::walk_roles(db, id);
  REQUIRE(roles);
  REQUIRE(roles->size() == 2);
  for (const auto& role : *roles) {
    const std::string name(storage::role_name(role.role));
    CAPTURE(name);
    CHECK(role.samples == packets_sent(sim_text, name));  // every packet the simulator sent
    CHECK(role.lost_samples == 0);
    CHECK(role.chunks > 100);  // about one per second of the 217 s walk, plus the header
    // Chunks hold about a second of device time each, and their CRCs match.
    std::int64_t bad = 0;
    std::int64_t longest_ns = 0;
    REQUIRE(storage::for_each_chunk(db, id, role.role, [&](const storage::ChunkView& c) {
      if (storage::crc32(c.bytes) != c.crc32) ++bad;
      if (c.seq > 0 && c.first_device_ns && c.last_device_ns) longest_ns = std::max(longest_ns, *c.last_device_ns - *c.first_device_ns);
      return true;
    }));
    CHECK(bad == 0);
    CHECK(longest_ns < 1'000'000'000);
    CHECK(longest_ns >= 900'000'000);
  }
  // Both INS ran live: the corridor is 221 m.
  CHECK(j["foot_distance_m"].get<double>() == doctest::Approx(221.3).epsilon(0.05).scale(0));
  CHECK(j["pocket_distance_m"].get<double>() == doctest::Approx(221.3).epsilon(0.10).scale(0));
  CHECK(j["calibration"]["mode"] == "offset");  // anna has no calibration yet

  const std::string out = lab.dir + "/export";
  auto e = test::run_command(exe() + " walks export " + std::to_string(id) + " " + out + " --db " + lab.db);
  REQUIRE_MESSAGE(e.exit_code == 0, e.err);
  // Re-processing the stored walk gives what the live foot INS gave (same bytes, same code).
  auto f = test::run_command(exe() + " foot " + out + "/foot.mtb --json");
  REQUIRE_MESSAGE(f.exit_code == 0, f.err);
  const json offline = json::parse(f.out);
  CHECK(offline["strides"].get<int>() == j["foot_strides"].get<int>());
  CHECK(offline["distance_m"].get<double>() == doctest::Approx(j["foot_distance_m"].get<double>()).epsilon(1e-4).scale(0));
  for (const char* role : {"foot", "pocket"}) {
    CAPTURE(role);
    const Decoded d = decode_file(out + "/" + role + ".mtb");
    CHECK(d.data == packets_sent(sim_text, role));
    CHECK(d.header_has_device_id);
    CHECK(d.header_has_configuration);
    CHECK(d.checksum_errors == 0);
    CHECK(d.skipped == 0);
  }
}

TEST_CASE("record: Ctrl-C stops both devices, saves the walk and exits 130; SIGTERM exits 143") {
  for (const int signo : {SIGINT, SIGTERM}) {
    CAPTURE(signo);
    Lab lab;
    SimProcess sim({"--route", "corridor", "--user", "2", "--pty", "--realtime"}, 2);
    ChildProcess rec({"record", "--user", "anna", "--foot", sim.paths.at(0), "--pocket", sim.paths.at(1), "--json",
                      "--db", lab.db});
    REQUIRE(wait_for_samples(lab, 300, std::chrono::seconds(20)) >= 300);  // 1.5 s per device
    rec.signal(signo);
    REQUIRE(rec.wait(std::chrono::seconds(20)) == (signo == SIGINT ? 130 : 143));
    const json j = json::parse(rec.out());
    CHECK(j["status"] == "complete");
    CHECK(j["end"] == (signo == SIGINT ? "interrupted" : "terminated"));
    CHECK(rec.err().find("back in Config") != std::string::npos);
    auto db = lab.open();
    auto walk = storage::find_walk(db, j["walk_id"].get<std::int64_t>());
    REQUIRE(walk);
    CHECK(walk->status == storage::WalkStatus::complete);
    CHECK(walk->samples == j["samples"].get<std::int64_t>());
    CHECK(walk->samples >= 300);
    CHECK(walk->lost_samples == 0);
    const std::string out = lab.dir + "/export";
    auto e = test::run_command(exe() + " walks export " + std::to_string(walk->id) + " " + out + " --db " + lab.db);
    REQUIRE_MESSAGE(e.exit_code == 0, e.err);
    std::int64_t frames = 0;
    for (const char* role : {"foot", "pocket"}) {
      const Decoded d = decode_file(out + "/" + role + ".mtb");
      CHECK(d.checksum_errors == 0);
      CHECK(d.header_has_configuration);
      frames += d.data;
    }
    CHECK(frames == walk->samples);
  }
}

TEST_CASE("record: SIGKILL leaves an interrupted walk with everything up to about a second before") {
  Lab lab;
  SimProcess sim({"--route", "corridor", "--user", "2", "--pty", "--realtime"}, 2);
  ChildProcess rec({"record", "--user", "anna", "--foot", sim.paths.at(0), "--pocket", sim.paths.at(1), "--db", lab.db});
  const std::int64_t before = wait_for_samples(lab, 400, std::chrono::seconds(20));
  REQUIRE(before >= 400);
  std::this_thread::sleep_for(std::chrono::milliseconds(1100));
  rec.signal(SIGKILL);
  REQUIRE(rec.wait(std::chrono::seconds(10)) == 128 + SIGKILL);

  auto db = lab.open();  // a writable open marks walks whose recorder died
  auto walks = storage::list_walks(db);
  REQUIRE(walks);
  REQUIRE(walks->size() == 1);
  const auto& w = walks->front();
  CHECK(w.status == storage::WalkStatus::interrupted);
  CHECK(w.samples >= before);
  auto roles = storage::walk_roles(db, w.id);
  REQUIRE(roles);
  CHECK(roles->size() == 2);
  std::int64_t stored = 0, bad = 0;
  for (const auto& role : *roles) {
    REQUIRE(storage::for_each_chunk(db, w.id, role.role, [&](const storage::ChunkView& c) {
      if (storage::crc32(c.bytes) != c.crc32) ++bad;
      stored += c.samples;
      return true;
    }));
  }
  CHECK(bad == 0);
  CHECK(stored == w.samples);
}

TEST_CASE("record: a device unplugged for good mid-walk; the other one records to the end, the walk is saved") {
  Lab lab;
  const std::string sim_err = lab.dir + "/sim.err";
  SimProcess sim({"--route", "corridor", "--user", "2", "--pty", "--unplug", "pocket:30"}, 2, sim_err);
  auto r = test::run_command(exe() + " record --user anna --foot " + sim.paths.at(0) + " --pocket " + sim.paths.at(1) +
                             " --reconnect-timeout 1 --json --db " + lab.db);
  REQUIRE_MESSAGE(r.exit_code == 0, r.err);
  REQUIRE(sim.wait_exit() == 0);
  const std::string sim_text = test::read_text(sim_err);
  INFO(sim_text);  // on a failure: what the simulator sent, dropped, and when it unplugged
  INFO(r.err);
  CHECK(sim_text.find("pocket: unplugged at walk time 30.0 s") != std::string::npos);
  const json j = json::parse(r.out);
  CHECK(j["status"] == "complete");
  CHECK(j["foot"]["samples"].get<std::int64_t>() == packets_sent(sim_text, "foot"));
  // Packets still in the pty's buffer when it hung up would be gone with the "cable", as on
  // a real unplug; as fast as read the simulator waits for the recorder to read what was
  // sent before it unplugs, so at most the packet of the last step is lost, whatever the load.
  const std::int64_t pocket_sent = packets_sent(sim_text, "pocket");
  CHECK(j["pocket"]["samples"].get<std::int64_t>() <= pocket_sent);
  CHECK(j["pocket"]["samples"].get<std::int64_t>() >= pocket_sent - 100);
  CHECK(j["pocket"]["samples"].get<std::int64_t>() < j["foot"]["samples"].get<std::int64_t>() / 2);
  CHECK(j["pocket"]["samples"].get<std::int64_t>() > 2000);  // the 20 s or so before the unplug
  // One line when it went away, one when its part ended; the foot went on.
  CHECK(r.err.find("pocket: ") != std::string::npos);
  CHECK(r.err.find("recording goes on with the foot IMU") != std::string::npos);
  CHECK(r.err.find("its part of the walk ends here") != std::string::npos);
  auto db = lab.open();
  auto walk = storage::find_walk(db, j["walk_id"].get<std::int64_t>());
  REQUIRE(walk);
  CHECK(walk->status == storage::WalkStatus::complete);
  CHECK(walk->samples == packets_sent(sim_text, "foot") + j["pocket"]["samples"].get<std::int64_t>());
}

TEST_CASE("record: a missing port and an unknown user are one line with the fix") {
  Lab lab;
  auto r = test::run_command(exe() + " record --user anna --foot /dev/nonexistent-foot --pocket /dev/nonexistent-pocket "
                                     "--db " + lab.db);
  CHECK(r.exit_code == 3);
  CHECK(r.err.find("/dev/nonexistent") != std::string::npos);
  CHECK(std::count(r.err.begin(), r.err.end(), '\n') <= 2);  // the mode line and the error
  CHECK(r.out.empty());
  auto db = lab.open();
  auto walks = storage::list_walks(db);
  REQUIRE(walks);
  CHECK(walks->empty());  // nothing stored

  r = test::run_command(exe() + " record --user anna --foot /dev/null --pocket /dev/zero --gt " + lab.dir +
                        "/missing.csv --db " + lab.db);
  CHECK(r.exit_code == 3);
  CHECK(r.err.find("missing.csv") != std::string::npos);
  CHECK(std::count(r.err.begin(), r.err.end(), '\n') == 1);

  r = test::run_command(exe() + " record --user bob --foot /dev/null --pocket /dev/zero --db " + lab.db);
  CHECK(r.exit_code == 1);
  CHECK(r.err == "stepcal record: no user 'bob'; add them first: stepcal users add bob\n");

  r = test::run_command(exe() + " record --user anna --foot /dev/ttyX --pocket /dev/ttyX --db " + lab.db);
  CHECK(r.exit_code == 2);
  CHECK(r.err.find("both /dev/ttyX") != std::string::npos);

  r = test::run_command(exe() + " record --help");
  CHECK(r.exit_code == 0);
  CHECK(r.out.find("Examples:") != std::string::npos);
}
