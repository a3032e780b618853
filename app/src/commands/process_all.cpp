#include "commands/process_all.hpp"

#include <algorithm>
#include <atomic>
#include <condition_variable>
#include <mutex>
#include <optional>
#include <thread>

#include <fmt/core.h>
#include <nlohmann/json.hpp>

#include "analysis/stored_walk_analysis.hpp"
#include "analysis/stored_walk_samples.hpp"
#include "exit_codes.hpp"
#include "storage_cli/storage_cli.hpp"
#include "stepcal/storage/users.hpp"
#include "stepcal/storage/walks.hpp"

namespace stepcal::app {

namespace cal = nav::calibration;

namespace {

constexpr std::string_view kCmdProcessAll = "process";

enum class Outcome { ok, failed, skipped };

struct WalkLine {
  Outcome outcome = Outcome::ok;
  std::string text;
  nlohmann::json json;
};

WalkLine skipped_line(const storage::Walk& w, const std::string& why) {
  return {Outcome::skipped, fmt::format("walk {} ({}): skipped: {}", w.id, w.user_name, why),
          {{"walk_id", w.id}, {"user", w.user_name}, {"status", "skipped"}, {"reason", why}}};
}

WalkLine failed_line(const storage::Walk& w, const std::string& why) {
  return {Outcome::failed, fmt::format("walk {} ({}): failed: {}", w.id, w.user_name, why),
          {{"walk_id", w.id}, {"user", w.user_name}, {"status", "failed"}, {"error", why}}};
}

// One walk, on the worker's own connection.
WalkLine process_one(storage::Database& db, const storage::Walk& w, const std::vector<cal::Mode>& modes) {
  StoredAnalysisRequest rq;
  rq.modes = modes;
  rq.tolerate_skips = true;  // a walk without foot data still gets its universal track
  auto a = analyse_stored_walk(db, w.id, rq);
  if (!a) return failed_line(w, a.error().message);
  auto ids = store_mode_results(db, *a, rq, "process --all");
  if (!ids) return failed_line(w, ids.error().message);
  WalkLine line;
  line.json = {{"walk_id", w.id},
               {"user", w.user_name},
               {"status", "ok"},
               {"walk_status", storage::walk_status_name(a->walk.status)},
               {"profile_id", a->profile ? nlohmann::json(a->profile->id) : nlohmann::json(nullptr)}};
  auto jm = nlohmann::json::array();
  std::string text;
  for (std::size_t i = 0; i < a->run.modes.size(); ++i) {
    const ModeReport& m = a->run.modes[i];
    nlohmann::json e = {{"mode", std::string(cal::mode_name(m.mode))}};
    if (!m.run) {
      e["skipped"] = m.skipped;
    } else {
      e["distance_m"] = m.run->track.distance_m();
      e["slope_m_per_deg"] = m.run->result.model.slope_m_per_deg;
      e["offset_m"] = m.run->result.model.offset_m;
      e["result_id"] = (*ids)[i];
      text += fmt::format("{}{} {:.2f} m", text.empty() ? "" : ", ", cal::mode_name(m.mode), m.run->track.distance_m());
    }
    jm.push_back(std::move(e));
  }
  line.json["modes"] = std::move(jm);
  if (a->run.foot_distance_m) line.json["foot_distance_m"] = *a->run.foot_distance_m;
  line.text = fmt::format("walk {} ({}, {}): {}{}", w.id, w.user_name, storage::walk_status_name(a->walk.status),
                          text.empty() ? "no mode could run" : text,
                          a->run.foot_distance_m ? fmt::format("; foot INS {:.2f} m", *a->run.foot_distance_m) : "");
  return line;
}

}  // namespace

int run_process_all(storage::Database& db, const ProcessOptions& o, const std::vector<cal::Mode>& modes,
                    const BatchProgress& progress) {
  storage::WalkFilter filter;
  if (!o.user.empty()) {
    auto u = storage::find_user(db, o.user);
    if (!u) return fail(kCmdProcessAll, u.error());
    filter.user_id = u->id;
  }
  auto listed = storage::list_walks(db, filter);
  if (!listed) return fail(kCmdProcessAll, listed.error());
  std::vector<storage::Walk> walks = std::move(*listed);
  std::sort(walks.begin(), walks.end(), [](const auto& a, const auto& b) { return a.id < b.id; });

  // Walks a live recorder is writing are decided here, before any worker starts.
  std::vector<std::optional<WalkLine>> lines(walks.size());
  std::vector<std::size_t> todo;
  for (std::size_t i = 0; i < walks.size(); ++i) {
    auto live = storage::walk_is_being_recorded(db, walks[i].id);
    if (!live) return fail(kCmdProcessAll, live.error());
    if (*live) {
      lines[i] = skipped_line(walks[i], "being recorded right now; process it when the recording has ended");
    } else {
      todo.push_back(i);
    }
  }

  const unsigned hw = std::max(1U, std::thread::hardware_concurrency());
  const std::size_t n_workers = std::max<std::size_t>(1, std::min<std::size_t>(o.jobs != 0 ? o.jobs : hw, todo.size()));
  std::mutex mutex;
  std::condition_variable ready;
  std::atomic<std::size_t> next{0};
  auto worker = [&] {
    storage::OpenOptions open;
    open.create = false;
    auto conn = storage::Database::open(db.path(), open);
    std::size_t k = 0;
    while ((k = next.fetch_add(1)) < todo.size()) {
      const std::size_t i = todo[k];
      WalkLine line = conn ? process_one(*conn, walks[i], modes) : failed_line(walks[i], conn.error().to_string());
      std::lock_guard lock(mutex);
      lines[i] = std::move(line);
      ready.notify_all();
    }
  };
  std::vector<std::thread> pool;
  if (!todo.empty()) {
    for (std::size_t t = 0; t < n_workers; ++t) pool.emplace_back(worker);
  }

  // Print in walk-id order as soon as each line is known.
  int ok = 0, failed = 0, skipped = 0;
  std::vector<std::string> failures;
  for (std::size_t i = 0; i < walks.size(); ++i) {
    WalkLine line;
    {
      std::unique_lock lock(mutex);
      ready.wait(lock, [&] { return lines[i].has_value(); });
      line = std::move(*lines[i]);
    }
    if (progress.before_output) progress.before_output();
    if (o.json) {
      fmt::print("{}\n", line.json.dump());
    } else {
      fmt::print("{}\n", line.text);
    }
    std::fflush(stdout);
    switch (line.outcome) {
      case Outcome::ok: ++ok; break;
      case Outcome::failed:
        ++failed;
        failures.push_back(line.text);
        break;
      case Outcome::skipped: ++skipped; break;
    }
    if (progress.walks) progress.walks(i + 1, walks.size());
  }
  for (auto& t : pool) t.join();
  if (progress.before_output) progress.before_output();

  if (o.json) {
    fmt::print("{}\n", nlohmann::json{{"summary",
                                       {{"walks", walks.size()},
                                        {"processed", ok},
                                        {"failed", failed},
                                        {"skipped", skipped},
                                        {"jobs", n_workers}}}}
                           .dump());
  } else {
    fmt::print("{} walk(s): {} processed, {} failed, {} skipped (being recorded); {} worker thread(s)\n", walks.size(),
               ok, failed, skipped, n_workers);
  }
  for (const auto& f : failures) fmt::print(stderr, "stepcal {}: {}\n", kCmdProcessAll, f);
  return failed > 0 ? kExitFailure : kExitOk;
}

}  // namespace stepcal::app
