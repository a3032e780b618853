// The live recording path end to end in-process (LiveRunner + LiveWalkWriter over the real
// serial code on pseudo-terminals): two simulated IMUs found streaming, one unplugged
// mid-walk and replugged at the same path; the walk goes on with both roles, nothing
// stale is stored, and every delivered packet is in the walk exactly once.
#include <doctest/doctest.h>

#include <stdlib.h>

#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "../device/device_test_support.hpp"
#include "live/live_runner.hpp"
#include "live/walk_writer.hpp"
#include "stepcal/storage/users.hpp"
#include "stepcal/storage/walks.hpp"
#include "stepcal/xbus/messages.hpp"
#include "stepcal/xbus/parser.hpp"

using namespace stepcal;
using namespace std::chrono_literals;
using device::SessionEventKind;
using test::kSecond;
namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

TEST_CASE("live: a device unplugged and replugged mid-walk keeps recording into the same walk") {
  std::string tmpl = (fs::temp_directory_path() / "stepcal-live-XXXXXX").string();
  REQUIRE(::mkdtemp(tmpl.data()) != nullptr);
  const std::string foot_path = tmpl + "/foot", pocket_path = tmpl + "/pocket";

  test::WaveSource foot_src(3600 * kSecond), pocket_src(3600 * kSecond, 1.0);
  sim::SimDeviceConfig c;
  c.baud = 921600;
  c.power_up = sim::PowerUp::measurement;  // found streaming: that data must not be stored
  c.source = &foot_src;
  c.device_id = 0x00B42A01;
  c.faults.ignore_go_to_config = 3;  // keeps streaming through the first GoToConfigs
  sim::SimDevice foot(c);
  c.faults.ignore_go_to_config = 0;
  c.source = &pocket_src;
  c.device_id = 0x00B42A02;
  // Unplugged after 200 packets of the measurement the runner started: whenever the
  // handshake ends on a busy machine, the walk has data of both roles before the unplug.
  c.faults.disconnect_after_packets = 200;
  sim::SimDevice pocket1(c);
  c.faults.disconnect_after_packets = 0;
  sim::SimDevice pocket2(c);
  transport::PtyPair foot_pty = test::open_pty({foot_path});
  transport::PtyPair pocket_pty1 = test::open_pty({pocket_path});
  transport::PtyPair pocket_pty2;
  test::ServerThread foot_server({test::pty_link(foot_pty, foot, "foot")}, {});
  auto pocket_server1 = std::make_unique<test::ServerThread>(
      std::vector<sim::SimLink>{test::pty_link(pocket_pty1, pocket1, "pocket")}, sim::SimServerOptions{});
  std::unique_ptr<test::ServerThread> pocket_server2;

  auto db = storage::Database::open(tmpl + "/walks.db");
  REQUIRE(db);
  auto user = storage::add_user(*db, storage::User{0, "anna", std::nullopt, "", 0});
  REQUIRE(user);

  app::LiveWalkWriter writer({{storage::Role::foot, {}}, {storage::Role::pocket, {}}});
  app::LiveRunnerOptions ro;
  ro.roles = {{"foot", foot_path}, {"pocket", pocket_path}};
  ro.session = test::quick_options();
  ro.session.baud = 921600;
  ro.session.reconnect_period = 100ms;
  ro.session.reconnect_timeout = 10000ms;
  ro.tick = 50ms;
  std::vector<int> connects(2, 0), disconnects(2, 0);
  std::vector<std::int64_t> packets(2, 0);
  std::int64_t pocket_packets_at_replug = 0;
  std::optional<Clock::time_point> unplugged_at;
  std::unique_ptr<app::LiveRunner> runner;
  bool storage_ok = true;

  app::LiveHandlers h;
  h.on_new_connection = [&](std::size_t r) { writer.new_connection(r); };
  h.on_bytes = [&](std::size_t r, std::span<const std::uint8_t> b) { storage_ok = writer.feed(r, b).has_value() && storage_ok; };
  h.on_packet = [&](std::size_t r, const device::DevicePacket&) { ++packets[r]; };
  h.on_event = [&](std::size_t r, const device::SessionEvent& e) {
    if (e.kind == SessionEventKind::connected) {
      ++connects[r];
      if (!writer.started() && connects[0] > 0 && connects[1] > 0) {
        storage::NewWalk w;
        w.user_id = user->id;
        w.roles = {storage::RoleStart{storage::Role::foot, 0x00B42A01, {}, "", ""},
                   storage::RoleStart{storage::Role::pocket, 0x00B42A02, {}, "", ""}};
        REQUIRE(writer.start(*db, w));
      }
    }
    if (e.kind == SessionEventKind::disconnected) {
      ++disconnects[r];
      unplugged_at = Clock::now();
      storage_ok = writer.flush(r).has_value() && storage_ok;
    }
  };
  h.on_tick = [&] {
    // "Replugged" half a second after the unplug: a new pty takes over the path.
    if (unplugged_at && !pocket_server2 && Clock::now() - *unplugged_at > 500ms) {
      pocket_packets_at_replug = packets[1];
      pocket_server1->join();  // it ended by itself (the link hung up)
      pocket_pty2 = test::open_pty({pocket_path});
      pocket_server2 = std::make_unique<test::ServerThread>(
          std::vector<sim::SimLink>{test::pty_link(pocket_pty2, pocket2, "pocket")}, sim::SimServerOptions{});
    }
    // Stopped once the replugged device has delivered a second of data (an event, not a
    // wall-clock wait: a starved test process may take longer to read it).
    if (connects[1] == 2 && packets[1] > pocket_packets_at_replug + 100) runner->stop();
  };
  runner = std::make_unique<app::LiveRunner>(ro, h);
  const app::LiveResult result = runner->run();
  CHECK(result.end == app::LiveEnd::stopped);
  REQUIRE(writer.started());
  auto walk = writer.finish();
  REQUIRE(walk);
  CHECK(storage_ok);
  CHECK(connects == std::vector<int>{1, 2});
  CHECK(disconnects == std::vector<int>{0, 1});
  CHECK(result.roles[0].ended_clean);
  CHECK(result.roles[1].ended_clean);
  CHECK(packets[1] > pocket_packets_at_replug + 50);  // data again after the replug
  CHECK(pocket_packets_at_replug > 100);

  // Stored = delivered, per role, in one walk; the stale data of the devices found
  // streaming (and of the replugged one before its handshake ended) is not in it.
  CHECK(walk->status == storage::WalkStatus::complete);
  CHECK(writer.stats(0).stale_packets > 10);
  auto roles = storage::walk_roles(*db, walk->id);
  REQUIRE(roles);
  REQUIRE(roles->size() == 2);
  for (std::size_t r = 0; r < 2; ++r) {
    CAPTURE(r);
    CHECK((*roles)[r].samples == packets[r]);
    CHECK((*roles)[r].lost_samples == 0);
    std::int64_t frames = 0, measurement_acks = 0;
    xbus::Parser parser;
    REQUIRE(storage::for_each_chunk(*db, walk->id, (*roles)[r].role, [&](const storage::ChunkView& ch) {
      parser.feed(ch.bytes, [&](const xbus::MessageView& m) {
        frames += m.mid == xbus::kMidMTData2 ? 1 : 0;
        measurement_acks += m.mid == xbus::mid::go_to_measurement_ack ? 1 : 0;
      });
      return true;
    }));
    CHECK(frames == packets[r]);
    CHECK(measurement_acks == connects[r]);  // each handshake's replies are in the log
  }
  pocket_server2->stop();
  foot_server.stop();
  fs::remove_all(tmpl);
}
