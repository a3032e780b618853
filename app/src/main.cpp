// stepcal: driver and app for a foot IMU and a pocket (thigh) IMU.
#include <cstdio>
#include <exception>

#include <CLI/CLI.hpp>
#include <fmt/core.h>

#include "commands/decode.hpp"
#include "commands/demo.hpp"
#include "commands/devices.hpp"
#include "commands/foot.hpp"
#include "commands/pocket.hpp"
#include "commands/sim.hpp"
#include "commands/stream.hpp"
#include "commands/db.hpp"
#include "commands/import.hpp"
#include "commands/profiles.hpp"
#include "commands/users.hpp"
#include "commands/walks.hpp"
#include "commands/record.hpp"
#include "commands/navigate.hpp"
#include "commands/process.hpp"
#include "commands/evaluate.hpp"
#include "commands/calibrate.hpp"
#include "exit_codes.hpp"

int main(int argc, char** argv) {
  using namespace stepcal::app;
  CLI::App app{"stepcal: foot and pocket IMU navigation with automatic step-length calibration"};
  app.require_subcommand(1);
  app.set_version_flag("--version", "stepcal 0.1.0");

  DecodeOptions decode;
  add_decode_command(app, decode);
  SimOptions sim;
  add_sim_command(app, sim);
  DevicesOptions devices;
  add_devices_command(app, devices);
  StreamOptions stream;
  add_stream_command(app, stream);

  UsersOptions users;
  add_users_command(app, users);
  ProfilesOptions profiles;
  add_profiles_command(app, profiles);
  WalksOptions walks;
  add_walks_command(app, walks);
  ImportOptions import_walk;
  add_import_command(app, import_walk);
  DbOptions db;
  add_db_command(app, db);
  FootOptions foot;
  add_foot_command(app, foot);
  PocketCliOptions pocket;
  add_pocket_command(app, pocket);
  RecordOptions record;
  add_record_command(app, record);
  NavigateOptions navigate;
  add_navigate_command(app, navigate);
  ProcessOptions process;
  add_process_command(app, process);
  EvaluateOptions evaluate;
  add_evaluate_command(app, evaluate);
  CalibrateOptions calibrate;
  add_calibrate_command(app, calibrate);
  DemoOptions demo;
  add_demo_command(app, demo);

  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    app.exit(e);
    return kExitUsage;
  }

  try {
    if (app.got_subcommand("decode")) return run_decode(decode);
    if (app.got_subcommand("sim")) return run_sim(sim);
    if (app.got_subcommand("devices")) return run_devices(devices);
    if (app.got_subcommand("stream")) return run_stream(stream);
    if (app.got_subcommand("users")) return run_users(users);
    if (app.got_subcommand("profiles")) return run_profiles(profiles);
    if (app.got_subcommand("walks")) return run_walks(walks);
    if (app.got_subcommand("import")) return run_import(import_walk);
    if (app.got_subcommand("db")) return run_db(db);
    if (app.got_subcommand("foot")) return run_foot(foot);
    if (app.got_subcommand("pocket")) return run_pocket(pocket);
    if (app.got_subcommand("record")) return run_record(record);
    if (app.got_subcommand("navigate")) return run_navigate(navigate);
    if (app.got_subcommand("process")) return run_process(process);
    if (app.got_subcommand("evaluate")) return run_evaluate(evaluate);
    if (app.got_subcommand("calibrate")) return run_calibrate(calibrate);
    if (app.got_subcommand("demo")) return run_demo(demo);
  } catch (const std::exception& e) {
    fmt::print(stderr, "stepcal: {}\n", e.what());
    return kExitFailure;
  }
  return kExitUsage;
}
