# app/: the stepcal command-line program.
add_library(stepcal_app_lib STATIC
  src/commands/decode.cpp
  src/commands/devices.cpp
  src/commands/device_probe.cpp
  src/commands/sim.cpp
  src/commands/stream.cpp
  src/command_error.cpp
  src/session_exit_code.cpp
  src/format/device_packet_format.cpp
  src/format/message_json.cpp
  src/format/message_text.cpp)
target_include_directories(stepcal_app_lib PUBLIC src)
target_link_libraries(stepcal_app_lib
  PUBLIC stepcal::xbus stepcal::sim stepcal::transport stepcal::device CLI11::CLI11 fmt::fmt nlohmann_json::nlohmann_json
  PRIVATE stepcal_options)

# The storage commands (users, profiles, walks, import, db) and what they share.
target_sources(stepcal_app_lib PRIVATE
  src/commands/db.cpp
  src/commands/import.cpp
  src/commands/profiles.cpp
  src/commands/users.cpp
  src/commands/walks.cpp
  src/storage_cli/csv_to_xbus.cpp
  src/storage_cli/mtb_chunks.cpp
  src/storage_cli/storage_cli.cpp)
target_link_libraries(stepcal_app_lib PUBLIC stepcal::storage)

# The foot INS command and its input readers (CSV, MT Manager text, Xbus .mtb → nav samples).
target_sources(stepcal_app_lib PRIVATE
  src/commands/foot.cpp
  src/input/imu_csv_reader.cpp
  src/input/imu_mtmanager_reader.cpp
  src/input/imu_mtb_reader.cpp)
target_link_libraries(stepcal_app_lib PUBLIC stepcal::nav_foot)

# The pocket INS command: calibration modes and the paper's evaluation.
target_sources(stepcal_app_lib PRIVATE
  src/commands/pocket.cpp
  src/format/pocket_report.cpp
  src/input/gt_points_csv.cpp
  src/input/imu_file.cpp)
target_link_libraries(stepcal_app_lib PUBLIC stepcal::nav_calibration stepcal::nav_eval)

# The analysis of a walk shared by pocket, process, evaluate and calibrate; stored walks
# as sample sources; the Xbus → sample conversion every reader shares; a simulated
# walk's true strides against the detections (the realistic tests and the paper's bench).
target_sources(stepcal_app_lib PRIVATE
  src/analysis/walk_analysis.cpp
  src/analysis/sim_recording.cpp
  src/analysis/sim_truth_strides.cpp
  src/analysis/sim_walk_time.cpp
  src/analysis/file_source.cpp
  src/simulated/simulated_pair.cpp
  src/input/device_clock.cpp
  src/input/xbus_samples.cpp)

# The commands on stored walks: process (one or all, trajectory files), evaluate, calibrate.
target_sources(stepcal_app_lib PRIVATE
  src/analysis/calibrate_walk.cpp
  src/analysis/stored_walk_analysis.cpp
  src/analysis/stored_walk_samples.cpp
  src/commands/calibrate.cpp
  src/commands/evaluate.cpp
  src/commands/process.cpp
  src/commands/process_all.cpp
  src/format/stored_walk_report.cpp
  src/output/atomic_file.cpp
  src/output/geodetic.cpp
  src/output/track_files.cpp
  src/output/xml_escape.cpp)
find_package(Threads REQUIRED)
target_link_libraries(stepcal_app_lib PUBLIC Threads::Threads)
# Live recording and navigation (record, navigate) and their reusable pieces in live/.
target_sources(stepcal_app_lib PRIVATE
  src/commands/navigate.cpp
  src/commands/record.cpp
  src/live/calibration_guidance.cpp
  src/live/frame_chunker.cpp
  src/live/live_navigator.cpp
  src/live/live_runner.cpp
  src/live/packet_sample.cpp
  src/live/walk_writer.cpp)
# What is shown on a terminal only: status line, progress bar, colour (NO_COLOR).
target_sources(stepcal_app_lib PRIVATE src/ui/terminal.cpp)
# SVG charts and the evaluation figures.
target_sources(stepcal_app_lib PRIVATE src/plot/svg_chart.cpp src/plot/evaluation_plots.cpp)

# `stepcal demo`: the main job on simulated hardware, run as ordinary child commands.
target_sources(stepcal_app_lib PRIVATE src/commands/demo.cpp src/demo/child_process.cpp)

add_executable(stepcal src/main.cpp)
target_link_libraries(stepcal PRIVATE stepcal_app_lib stepcal_options)
