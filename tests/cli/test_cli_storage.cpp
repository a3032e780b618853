// The storage commands end to end: users, profiles, import of simulated .mtb logs,
// walks list/show/export (byte-identical to the input, readable by `stepcal decode`),
// db info/check/backup, where the database lives, and bad input with its exit codes.
#include <doctest/doctest.h>

#include <signal.h>
#include <stdlib.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>

#include <SQLiteCpp/Database.h>
#include <nlohmann/json.hpp>

#include "run_command.hpp"
#include "stepcal/storage/profiles.hpp"
#include "stepcal/storage/users.hpp"
#include "stepcal/storage/walk_recorder.hpp"
#include "stepcal/xbus/mtdata2.hpp"
#include "stepcal/xbus/parser.hpp"
#include "test_paths.hpp"

using namespace stepcal;
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

std::string exe() { return STEPCAL_EXE; }

class TempDir {
 public:
  TempDir() {
    std::string tmpl = (fs::temp_directory_path() / "stepcal-cli-storage-XXXXXX").string();
    REQUIRE(::mkdtemp(tmpl.data()) != nullptr);
    path_ = tmpl;
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(path_, ec);
  }
  [[nodiscard]] std::string operator/(const std::string& name) const { return (path_ / name).string(); }

 private:
  fs::path path_;
};

// One short simulated walk for the whole file: foot.mtb and pocket.mtb.
const std::string& sim_dir() {
  static TempDir dir;
  static const std::string path = [] {
    const std::string route = dir / "route.json";
    std::ofstream(route) << R"({"name": "short", "start": {"stand_s": 10},
      "segments": [{"type": "straight", "length_m": 12}, {"type": "stand", "duration_s": 2}]})";
    const auto r = test::run_command(exe() + " sim --realism ideal --route " + route + " --user 2 --seed 3 --out " + (dir / "mtb"));
    REQUIRE_MESSAGE(r.exit_code == 0, r.err);
    return dir / "mtb";
  }();
  return path;
}

test::CommandResult run(const std::string& args, const std::string& db) {
  return test::run_command(exe() + " " + args + " --db " + db);
}

json parse_json(const test::CommandResult& r) {
  REQUIRE_MESSAGE(r.exit_code == 0, r.err);
  return json::parse(r.out);
}

bool one_line(const std::string& err) {
  return !err.empty() && err.find('\n') == err.size() - 1;
}

}  // namespace

TEST_CASE("users add, list, show and remove; duplicates, unknown users and removal without --force") {
  TempDir dir;
  const std::string db = dir / "s.db";
  auto r = run("users list", db);
  CHECK(r.exit_code == 3);  // no database yet: reported, not created
  CHECK(r.err.find("users add") != std::string::npos);
  CHECK_FALSE(fs::exists(db));

  r = run("users add anna --height 1.68 --notes 'left foot'", db);
  REQUIRE_MESSAGE(r.exit_code == 0, r.err);
  CHECK(r.out.find("added user 'anna'") != std::string::npos);
  struct stat st {};
  REQUIRE(::stat(db.c_str(), &st) == 0);
  CHECK((st.st_mode & 0777) == 0600);
  REQUIRE(run("users add ben", db).exit_code == 0);

  r = run("users add anna", db);
  CHECK(r.exit_code == 1);
  CHECK(r.err.find("already exists: user 'anna'") != std::string::npos);
  CHECK(one_line(r.err));
  r = run("users add 'x' --height 17", db);
  CHECK(r.exit_code == 1);
  CHECK(r.err.find("metres") != std::string::npos);

  const auto list = parse_json(run("users list --json", db));
  REQUIRE(list.size() == 2);
  CHECK(list[0]["name"] == "anna");
  CHECK(list[0]["height_m"].get<double>() == doctest::Approx(1.68));
  CHECK(list[0]["slope_m_per_deg"].is_null());
  r = run("users list", db);
  CHECK(r.out.find("anna") != std::string::npos);
  CHECK(r.out.find("1.68") != std::string::npos);

  const auto shown = parse_json(run("users show anna --json", db));
  CHECK(shown["notes"] == "left foot");
  r = run("users show carl", db);
  CHECK(r.exit_code == 1);
  CHECK(r.err.find("no user 'carl'") != std::string::npos);
  CHECK(one_line(r.err));

  // A user with a walk is removed only with --force.
  REQUIRE(run("import --user ben --foot " + sim_dir() + "/foot.mtb", db).exit_code == 0);
  r = run("users remove ben", db);
  CHECK(r.exit_code == 1);
  CHECK(r.err.find("1 walk(s)") != std::string::npos);
  CHECK(r.err.find("--force") != std::string::npos);
  CHECK(parse_json(run("walks list --json", db)).size() == 1);
  r = run("users remove ben --force", db);
  REQUIRE_MESSAGE(r.exit_code == 0, r.err);
  CHECK(parse_json(run("walks list --json", db)).empty());
  CHECK(run("users remove anna", db).exit_code == 0);
  CHECK(parse_json(run("users list --json", db)).empty());
}

TEST_CASE("where the database is: --db, else STEPCAL_DB, else XDG_DATA_HOME, else HOME") {
  TempDir dir;
  const std::string env = "env -u STEPCAL_DB -u XDG_DATA_HOME HOME=" + (dir / "home") + " ";
  REQUIRE(test::run_command(env + exe() + " users add h").exit_code == 0);
  CHECK(fs::exists(dir / "home/.local/share/stepcal/stepcal.db"));
  REQUIRE(test::run_command(env + "XDG_DATA_HOME=" + (dir / "xdg") + " " + exe() + " users add x").exit_code == 0);
  CHECK(fs::exists(dir / "xdg/stepcal/stepcal.db"));
  REQUIRE(test::run_command(env + "STEPCAL_DB=" + (dir / "env.db") + " " + exe() + " users add e").exit_code == 0);
  CHECK(fs::exists(dir / "env.db"));
  REQUIRE(test::run_command(env + "STEPCAL_DB=" + (dir / "env.db") + " " + exe() + " users add d --db " + (dir / "flag.db"))
              .exit_code == 0);
  const auto flag = parse_json(run("users list --json", dir / "flag.db"));
  REQUIRE(flag.size() == 1);
  CHECK(flag[0]["name"] == "d");
  CHECK(parse_json(run("users list --json", dir / "env.db")).size() == 1);
}

TEST_CASE("import .mtb logs as a walk; export gives the same bytes back, readable by decode") {
  TempDir dir;
  const std::string db = dir / "w.db";
  REQUIRE(run("users add anna", db).exit_code == 0);
  auto r = run("import --user anna --foot " + sim_dir() + "/foot.mtb --pocket " + sim_dir() + "/pocket.mtb --notes 'short walk'", db);
  REQUIRE_MESSAGE(r.exit_code == 0, r.err);
  CHECK(r.out.find("imported walk") != std::string::npos);

  const auto walks = parse_json(run("walks list --json", db));
  REQUIRE(walks.size() == 1);
  const auto& w = walks[0];
  CHECK(w["status"] == "complete");
  CHECK(w["source"] == "import");
  CHECK(w["notes"] == "short walk");
  CHECK(w["foot_device_id"] == "00B42A01");
  CHECK(w["lost_samples"] == 0);
  const auto id = w["id"].get<std::int64_t>();

  xbus::ParserStats foot_stats;
  const auto foot_msgs = xbus::parse_all(test::read_bytes(sim_dir() + "/foot.mtb"), &foot_stats);
  const auto show = parse_json(run("walks show " + std::to_string(id) + " --json", db));
  REQUIRE(show["roles"].size() == 2);
  CHECK(show["roles"][0]["role"] == "foot");
  CHECK(show["roles"][0]["samples"].get<std::size_t>() == foot_msgs.size() - 2);  // all but Configuration, eMTS
  // About one chunk per second of device time, plus the header chunk.
  const double seconds = static_cast<double>(show["duration_ns"].get<std::int64_t>()) * 1e-9;
  CHECK(show["roles"][0]["chunks"].get<double>() == doctest::Approx(seconds + 2).epsilon(0.1).scale(0));
  r = run("walks show " + std::to_string(id), db);
  CHECK(r.out.find("00B42A02") != std::string::npos);

  const std::string out = dir / "export";
  r = run("walks export " + std::to_string(id) + " " + out, db);
  REQUIRE_MESSAGE(r.exit_code == 0, r.err);
  for (const char* role : {"foot", "pocket"}) {
    CAPTURE(role);
    CHECK(test::read_bytes(out + "/" + role + ".mtb") == test::read_bytes(sim_dir() + "/" + role + ".mtb"));
  }
  const auto meta = json::parse(test::read_text(out + "/walk.json"));
  CHECK(meta["id"] == id);
  CHECK(meta["user"] == "anna");
  CHECK(meta["roles"][1]["file"] == "pocket.mtb");
  CHECK(meta["roles"][1]["file_bytes"].get<std::uintmax_t>() == fs::file_size(out + "/pocket.mtb"));
  r = test::run_command(exe() + " decode " + out + "/pocket.mtb --json");
  REQUIRE(r.exit_code == 0);
  CHECK(r.err.find("0 checksum errors, 0 skipped bytes") != std::string::npos);

  // No silent overwrite.
  r = run("walks export " + std::to_string(id) + " " + out, db);
  CHECK(r.exit_code == 1);
  CHECK(r.err.find("--force") != std::string::npos);
  CHECK(run("walks export " + std::to_string(id) + " " + out + " --force", db).exit_code == 0);

  // The export imports again as an equal walk.
  r = run("import --user anna --pocket " + out + "/pocket.mtb", db);
  REQUIRE_MESSAGE(r.exit_code == 0, r.err);
  const auto again = parse_json(run("walks list --json", db));
  REQUIRE(again.size() == 2);
  CHECK(again[0]["samples"] == show["roles"][1]["samples"]);

  r = run("walks remove " + std::to_string(id), db);
  REQUIRE_MESSAGE(r.exit_code == 0, r.err);
  CHECK(run("walks show " + std::to_string(id), db).exit_code == 1);
}

TEST_CASE("import a CSV recording of another sensor: stored as MTData2 with the CSV's values and units applied") {
  TempDir dir;
  const std::string db = dir / "csv.db";
  REQUIRE(run("users add anna", db).exit_code == 0);
  {
    std::ofstream f(dir / "foot.csv");
    f << "t_s,ax,ay,az,gx,gy,gz,mx,my,mz\n";
    for (int i = 0; i < 1000; ++i) {
      f << i * 0.01 << "," << 0.001 * i << ",0.25,9.81,0.01," << -0.002 * i << ",0.03,0.2,0.4,-0.9\n";
    }
    // Another sensor's layout: gyro first, in g and deg/s, no time column.
    std::ofstream g(dir / "pocket.txt");
    for (int i = 0; i < 400; ++i) g << "90,0,-45,0,0,1\n";
  }
  auto r = run("import --user anna --foot " + (dir / "foot.csv"), db);
  REQUIRE_MESSAGE(r.exit_code == 0, r.err);
  r = run("import --user anna --pocket " + (dir / "pocket.txt") + " --columns gx,gy,gz,ax,ay,az --acc-unit g --gyr-unit dps --rate 200",
          db);
  REQUIRE_MESSAGE(r.exit_code == 0, r.err);
  const auto walks = parse_json(run("walks list --json", db));
  REQUIRE(walks.size() == 2);
  CHECK(walks[1]["samples"] == 1000);
  CHECK(walks[1]["duration_ns"] == 9'990'000'000LL);
  CHECK(walks[0]["samples"] == 400);
  const auto foot_roles = parse_json(run("walks show " + walks[1]["id"].dump() + " --json", db))["roles"];
  REQUIRE(foot_roles.size() == 1);
  CHECK(foot_roles[0]["chunks"] == 11);  // the (empty) header and ten seconds

  REQUIRE(run("walks export " + walks[1]["id"].dump() + " " + (dir / "f"), db).exit_code == 0);
  REQUIRE(run("walks export " + walks[0]["id"].dump() + " " + (dir / "p"), db).exit_code == 0);
  xbus::ParserStats stats;
  const auto msgs = xbus::parse_all(test::read_bytes(dir / "f/foot.mtb"), &stats);
  CHECK(stats.skipped_bytes == 0);
  REQUIRE(msgs.size() == 1000);
  const auto p500 = xbus::decode_mtdata2(msgs[500].payload);
  REQUIRE(p500.has_value());
  CHECK(p500->sample_time_fine == 50'000U);  // 5 s in 0.1 ms ticks from the first row
  CHECK(p500->packet_counter == 500);
  CHECK(p500->acc_mps2->v[0] == doctest::Approx(0.5));
  CHECK(p500->acc_mps2->precision == xbus::Precision::float64);
  CHECK(p500->gyr_radps->v[1] == doctest::Approx(-1.0));
  REQUIRE(p500->mag.has_value());
  CHECK(p500->mag->v[2] == doctest::Approx(-0.9));
  const auto pocket = xbus::parse_all(test::read_bytes(dir / "p/pocket.mtb"));
  REQUIRE(pocket.size() == 400);
  const auto q = xbus::decode_mtdata2(pocket[1].payload);
  REQUIRE(q.has_value());
  CHECK(q->sample_time_fine == 50U);                                  // 200 Hz
  CHECK(q->gyr_radps->v[0] == doctest::Approx(3.14159265 / 2));       // 90 deg/s
  CHECK(q->acc_mps2->v[2] == doctest::Approx(9.80665));               // 1 g
  CHECK_FALSE(q->mag.has_value());

  // Bad CSV: the reader's line-numbered message, exit 3, nothing stored.
  std::ofstream(dir / "bad.csv") << "t_s,ax,ay,az,gx,gy,gz\n0,1,2,3,4,5,6\n0.01,1,2,x,4,5,6\n";
  r = run("import --user anna --foot " + (dir / "bad.csv"), db);
  CHECK(r.exit_code == 3);
  CHECK(r.err.find("line 3") != std::string::npos);
  CHECK(one_line(r.err));
  std::ofstream(dir / "back.csv") << "t_s,ax,ay,az,gx,gy,gz\n1,1,2,3,4,5,6\n0.5,1,2,3,4,5,6\n";
  r = run("import --user anna --foot " + (dir / "back.csv"), db);
  CHECK(r.exit_code == 3);
  CHECK(r.err.find("not after the one before") != std::string::npos);
  CHECK(parse_json(run("walks list --json", db)).size() == 2);
}

TEST_CASE("import refuses bad input and stores nothing") {
  TempDir dir;
  const std::string db = dir / "bad.db";
  REQUIRE(run("users add anna", db).exit_code == 0);
  auto r = run("import --user anna --foot " + (dir / "missing.mtb"), db);
  CHECK(r.exit_code == 3);
  CHECK(r.err.find("missing.mtb") != std::string::npos);
  std::ofstream(dir / "text.mtb") << "this is not an Xbus log\n";
  r = run("import --user anna --foot " + (dir / "text.mtb"), db);
  CHECK(r.exit_code == 3);
  CHECK(r.err.find("no MTData2") != std::string::npos);
  CHECK(one_line(r.err));
  r = run("import --user nobody --foot " + sim_dir() + "/foot.mtb", db);
  CHECK(r.exit_code == 1);
  CHECK(r.err.find("no user 'nobody'") != std::string::npos);
  r = run("import --user anna", db);
  CHECK(r.exit_code == 2);
  CHECK(parse_json(run("walks list --json", db)).empty());
}

TEST_CASE("profiles USER shows the calibration history and marks the current slope") {
  TempDir dir;
  const std::string db = dir / "p.db";
  REQUIRE(run("users add anna", db).exit_code == 0);
  {
    auto d = storage::Database::open(db);
    REQUIRE(d);
    const auto u = storage::find_user(*d, "anna");
    REQUIRE(u);
    storage::Profile p;
    p.user_id = u->id;
    p.slope_m_per_deg = 0.0512;
    p.offset_m = -0.58;
    p.n_strides = 74;
    p.dtheta_min_deg = 28.5;
    p.dtheta_max_deg = 51.0;
    p.r_squared = 0.94;
    p.trustworthy = true;
    p.created_unix_ns = 1'700'000'000'000'000'000;
    REQUIRE(storage::add_profile(*d, p));
    p.slope_m_per_deg = 0.07;
    p.trustworthy = false;  // a later but poorly conditioned fit
    p.created_unix_ns += 1'000'000'000;
    REQUIRE(storage::add_profile(*d, p));
  }
  const auto j = parse_json(run("profiles anna --json", db));
  REQUIRE(j["profiles"].size() == 2);
  CHECK(j["profiles"][0]["trustworthy"] == false);
  CHECK(j["profiles"][1]["current"] == true);
  CHECK(j["current_profile_id"] == j["profiles"][1]["id"]);
  CHECK(j["profiles"][1]["dtheta_min_deg"].get<double>() == doctest::Approx(28.5));
  auto r = run("profiles anna", db);
  REQUIRE(r.exit_code == 0);
  CHECK(r.out.find("slope 0.0512 m/deg") != std::string::npos);
  CHECK(r.out.find("28.5-51.0") != std::string::npos);
  const auto users = parse_json(run("users list --json", db));
  CHECK(users[0]["slope_m_per_deg"].get<double>() == doctest::Approx(0.0512));
  r = run("profiles bob", db);
  CHECK(r.exit_code == 1);
}

TEST_CASE("db info, check and backup; check reports a damaged chunk") {
  TempDir dir;
  const std::string db = dir / "d.db";
  REQUIRE(run("users add anna", db).exit_code == 0);
  REQUIRE(run("import --user anna --foot " + sim_dir() + "/foot.mtb", db).exit_code == 0);
  const auto info = parse_json(run("db info --json", db));
  CHECK(info["schema_version"] == info["latest_schema_version"]);
  CHECK(info["journal_mode"] == "wal");
  CHECK(info["users"] == 1);
  CHECK(info["walks"] == 1);
  CHECK(info["devices"] == 1);
  auto r = run("db check", db);
  REQUIRE_MESSAGE(r.exit_code == 0, r.err);
  CHECK(r.out.find("ok:") == 0);

  r = run("db backup " + (dir / "copy.db"), db);
  REQUIRE_MESSAGE(r.exit_code == 0, r.err);
  CHECK(parse_json(run("walks list --json", dir / "copy.db")).size() == 1);
  r = run("db backup " + (dir / "copy.db"), db);
  CHECK(r.exit_code == 1);
  CHECK(r.err.find("--force") != std::string::npos);

  {
    SQLite::Database raw(db, SQLite::OPEN_READWRITE);
    raw.exec("UPDATE chunks SET bytes = zeroblob(length(bytes)) WHERE seq = 3");
  }
  r = run("db check", db);
  CHECK(r.exit_code == 1);
  CHECK(r.out.find("chunk 3 has changed") != std::string::npos);
  CHECK(r.err.find("backup") != std::string::npos);
  CHECK(run("db info", dir / "nothing.db").exit_code == 3);
}

TEST_CASE("bad database files: a clear line, exit code 3, and the file is unchanged") {
  TempDir dir;
  const std::string good = dir / "good.db";
  REQUIRE(run("users add anna", good).exit_code == 0);
  REQUIRE(run("import --user anna --foot " + sim_dir() + "/foot.mtb", good).exit_code == 0);

  struct Case {
    const char* name;
    std::string path;
    const char* expect;
  };
  std::vector<Case> cases;
  {
    std::string junk(20000, '\0');
    for (std::size_t i = 0; i < junk.size(); ++i) junk[i] = static_cast<char>(i * 7 + 3);
    std::ofstream(dir / "junk.db", std::ios::binary) << junk;
    cases.push_back({"garbage", dir / "junk.db", "not a stepcal database"});
  }
  std::ofstream(dir / "notes.txt") << "just some text\n";
  cases.push_back({"text", dir / "notes.txt", "not a stepcal database"});
  {
    fs::copy_file(good, dir / "cut.db");
    fs::resize_file(dir / "cut.db", fs::file_size(good) / 3);
    cases.push_back({"truncated", dir / "cut.db", "damaged"});
  }
  {
    fs::copy_file(good, dir / "future.db");
    SQLite::Database raw(dir / "future.db", SQLite::OPEN_READWRITE);
    raw.exec("PRAGMA user_version = 42");
  }
  cases.push_back({"future", dir / "future.db", "newer stepcal"});
  for (const auto& c : cases) {
    CAPTURE(c.name);
    const auto before = test::read_bytes(c.path);
    for (const char* cmd : {"users list", "users add zoe", "walks list", "db check", "import --user anna --foot "}) {
      CAPTURE(cmd);
      std::string args = cmd;
      if (args.rfind("import", 0) == 0) args += sim_dir() + "/foot.mtb";
      const auto r = run(args, c.path);
      CHECK(r.exit_code == 3);
      CHECK(r.err.find(c.expect) != std::string::npos);
      CHECK(one_line(r.err));
    }
    CHECK(test::read_bytes(c.path) == before);
  }
}

TEST_CASE("a database this user may not write: writing says so, nothing changes") {
  TempDir dir;
  const std::string db = dir / "ro.db";
  REQUIRE(run("users add anna", db).exit_code == 0);
  REQUIRE(run("import --user anna --foot " + sim_dir() + "/foot.mtb", db).exit_code == 0);
  // The input must be readable for the user the child becomes.
  const std::string mtb = dir / "foot.mtb";
  fs::copy_file(sim_dir() + "/foot.mtb", mtb);
  REQUIRE(::chmod(mtb.c_str(), 0644) == 0);
  // The program too, since the build tree may sit in a folder only its owner can
  // enter (a fresh clone in a mktemp -d).
  const std::string prog = dir / "stepcal";
  fs::copy_file(exe(), prog);
  REQUIRE(::chmod(prog.c_str(), 0755) == 0);
  const auto as_child = [&](const std::string& args) { return test::run_command(prog + " " + args + " --db " + db); };
  const auto before = test::read_bytes(db);
  // As root, permissions do not stop writes: a child drops to nobody (65534) first.
  const bool root = ::geteuid() == 0;
  REQUIRE(::chmod((dir / "").c_str(), 0755) == 0);
  REQUIRE(::chmod(db.c_str(), root ? 0644 : 0444) == 0);
  if (!root) REQUIRE(::chmod((dir / "").c_str(), 0555) == 0);
  const pid_t pid = ::fork();
  REQUIRE(pid >= 0);
  if (pid == 0) {
    if (root && (::setgid(65534) != 0 || ::setuid(65534) != 0)) ::_exit(100);
    int failed = 0;
    const auto add = as_child("users add zoe");
    if (add.exit_code != 1 || add.err.find("cannot be written") == std::string::npos) failed |= 1;
    const auto imp = as_child("import --user anna --foot " + mtb);
    if (imp.exit_code != 1 || imp.err.find("cannot be written") == std::string::npos) failed |= 2;
    const auto rm = as_child("users remove anna --force");
    if (rm.exit_code != 1 || rm.err.find("cannot be written") == std::string::npos) failed |= 4;
    if (failed != 0) std::fprintf(stderr, "%s%s%s", add.err.c_str(), imp.err.c_str(), rm.err.c_str());
    ::_exit(failed);
  }
  int status = 0;
  REQUIRE(::waitpid(pid, &status, 0) == pid);
  ::chmod((dir / "").c_str(), 0700);
  REQUIRE(WIFEXITED(status));
  CHECK(WEXITSTATUS(status) == 0);
  CHECK(test::read_bytes(db) == before);
  CHECK(parse_json(run("users list --json", db)).size() == 1);
}

TEST_CASE("a recording killed with SIGKILL shows as interrupted and still exports") {
  TempDir dir;
  const std::string db = dir / "k.db";
  REQUIRE(run("users add anna", db).exit_code == 0);
  int fds[2];
  REQUIRE(::pipe(fds) == 0);
  const pid_t pid = ::fork();
  REQUIRE(pid >= 0);
  if (pid == 0) {
    auto d = storage::Database::open(db);
    if (!d) ::_exit(1);
    auto u = storage::find_user(*d, "anna");
    if (!u) ::_exit(2);
    storage::NewWalk w;
    w.user_id = u->id;
    w.roles.push_back({storage::Role::foot, std::nullopt, {}, "", ""});
    auto rec = storage::WalkRecorder::start(*d, w);
    if (!rec) ::_exit(3);
    const std::vector<std::uint8_t> bytes(700, 0xAB);
    for (int i = 1; i <= 3; ++i) {
      if (!rec->append(storage::Role::foot, {i * 1'000'000'000LL, i * 1'000'000'000LL + 990'000'000, 100, 0, bytes})) ::_exit(4);
    }
    const char ok = 'k';
    if (::write(fds[1], &ok, 1) != 1) ::_exit(5);
    for (;;) ::pause();  // "recording" until killed
  }
  ::close(fds[1]);
  char c = 0;
  REQUIRE(::read(fds[0], &c, 1) == 1);
  ::close(fds[0]);
  // While it lives, the walk is a live recording for everybody else.
  auto live = parse_json(run("walks list --json", db));
  REQUIRE(live.size() == 1);
  CHECK(live[0]["status"] == "recording");
  ::kill(pid, SIGKILL);
  int status = 0;
  REQUIRE(::waitpid(pid, &status, 0) == pid);

  const auto r = run("walks list --json", db);
  REQUIRE(r.exit_code == 0);
  CHECK(r.err.find("marked interrupted") != std::string::npos);
  const auto walks = json::parse(r.out);
  CHECK(walks[0]["status"] == "interrupted");
  CHECK(walks[0]["samples"] == 300);
  const auto id = std::to_string(walks[0]["id"].get<std::int64_t>());
  REQUIRE(run("walks export " + id + " " + (dir / "out"), db).exit_code == 0);
  CHECK(fs::file_size(dir / "out/foot.mtb") == 2100);
  CHECK(run("walks show " + id, db).out.find("interrupted") != std::string::npos);
}
