// The MT Manager ASCII reader (app/src/input/imu_mtmanager_reader): the two real exports in
// tests/data/real-two-imu (comma-separated with empty SampleTimeFine; tab-separated without
// gyro), and small hand-made exports for line ends, cut-off files, empty and header-only
// files, bad rows, the time bases and their wraps, lost packets and empty values.
#include <doctest/doctest.h>

#include <cstdint>
#include <string>
#include <vector>

#include "input/imu_file.hpp"
#include "input/imu_mtmanager_reader.hpp"
#include "temp_dir.hpp"
#include "test_paths.hpp"

using namespace stepcal;

namespace {

std::string neura(const std::string& device) {
  return test::data_path("real-two-imu/neura-sparse-s02-walk/S02-Trial-Walk-1-000_" + device + ".txt");
}
std::string opensense(const std::string& device) {
  return test::data_path("real-two-imu/opensense-example/MT_012005D6_009-001_" + device + ".txt");
}

struct Read {
  tl::expected<app::MtManagerStats, std::string> result;
  std::vector<nav::ImuSample> samples;
};

Read read(const std::string& path, double rate_hz = 0.0) {
  Read r;
  r.result = app::read_imu_mtmanager(path, rate_hz, [&](const nav::ImuSample& s) {
    r.samples.push_back(s);
    return true;
  });
  return r;
}

bool contains(const std::string& s, const std::string& what) { return s.find(what) != std::string::npos; }

// The `//` lines MT Manager writes, as in the real files.
const std::string kPreamble =
    "// Start Time: Unknown\n// Update Rate: 100.0Hz\n// Filter Profile: human (46.1)\n"
    "// Option Flags: AHS Disabled ICC Disabled \n// Firmware Version: 4.3.4\n";
const std::string kHeader = "PacketCounter,SampleTimeFine,Acc_X,Acc_Y,Acc_Z,Gyr_X,Gyr_Y,Gyr_Z\n";

std::string row(int counter, const std::string& stf = "", const std::string& gyr_x = "0.01") {
  return std::to_string(counter) + "," + stf + ",0.1,0.2,9.8," + gyr_x + ",0.02,0.03\n";
}

}  // namespace

TEST_CASE("NeuRA right foot: every row, timed by PacketCounter at the header's 100 Hz, first row's values") {
  const auto r = read(neura("00B40C48"));
  REQUIRE_MESSAGE(r.result.has_value(), (r.result ? "" : r.result.error()));
  const auto& st = *r.result;
  CHECK(st.rows == 2503);
  CHECK(st.samples == 2503);
  CHECK(r.samples.size() == 2503);
  CHECK(st.lines == 2509);
  CHECK(st.separator == ',');
  CHECK(st.time == app::MtManagerTime::packet_counter);
  CHECK(st.header_rate_hz == doctest::Approx(100.0));
  CHECK(st.rate_hz == doctest::Approx(100.0));
  CHECK(st.lost_packets == 0);
  CHECK(st.without_imu == 0);
  CHECK(st.duplicates == 0);
  CHECK(st.clock_restarts == 0);
  CHECK_FALSE(st.truncated_last_line);
  CHECK(st.has_mag);
  // Device time: PacketCounter 27626 at 100 Hz, then every 10 ms.
  CHECK(r.samples.front().t_ns == 276'260'000'000LL);
  CHECK(r.samples.back().t_ns == 301'280'000'000LL);
  for (std::size_t i = 1; i < r.samples.size(); ++i) {
    if (r.samples[i].t_ns - r.samples[i - 1].t_ns != 10'000'000) FAIL("interval at sample " << i);
  }
  // First row: 27626,,3.917751,-1.584855,8.973488,-0.000075,0.027538,-0.017477,0.760254,-0.376465,0.691895,...
  const auto& s = r.samples.front();
  CHECK(s.acc_mps2.x() == doctest::Approx(3.917751));
  CHECK(s.acc_mps2.y() == doctest::Approx(-1.584855));
  CHECK(s.acc_mps2.z() == doctest::Approx(8.973488));
  CHECK(s.gyr_radps.x() == doctest::Approx(-0.000075));
  CHECK(s.gyr_radps.y() == doctest::Approx(0.027538));
  CHECK(s.gyr_radps.z() == doctest::Approx(-0.017477));
  REQUIRE(s.mag_b.has_value());
  CHECK(s.mag_b->x() == doctest::Approx(0.760254));
  CHECK(s.mag_b->z() == doctest::Approx(0.691895));
  // Standing still: about one g.
  CHECK(s.acc_mps2.norm() == doctest::Approx(9.81).epsilon(0.02).scale(0));
}

TEST_CASE("NeuRA: the four sensors share one device time (the thigh and foot files pair sample by sample)") {
  for (const char* device : {"00B40C3C", "00B40C45", "00B40C48", "00B40C55"}) {
    CAPTURE(device);
    const auto r = read(neura(device));
    REQUIRE_MESSAGE(r.result.has_value(), (r.result ? "" : r.result.error()));
    CHECK(r.result->samples == 2503);
    CHECK(r.samples.front().t_ns == 276'260'000'000LL);
    CHECK(r.samples.back().t_ns == 301'280'000'000LL);
  }
}

TEST_CASE("the command's rate replaces the header's Update Rate for PacketCounter timing") {
  const auto r = read(neura("00B40C3C"), 50.0);
  REQUIRE(r.result.has_value());
  CHECK(r.result->rate_hz == doctest::Approx(50.0));
  CHECK(r.result->header_rate_hz == doctest::Approx(100.0));
  CHECK(r.samples[1].t_ns - r.samples[0].t_ns == 20'000'000);
  CHECK(contains(app::mtmanager_note(*r.result), "timed by PacketCounter at --rate 50 Hz"));
}

TEST_CASE("OpenSense export (tabs, no gyro): refused, saying what is missing and what to tick in MT Manager") {
  for (const char* device : {"00B4227C", "00B421EF"}) {
    CAPTURE(device);
    const std::string path = opensense(device);
    const auto r = read(path);
    REQUIRE_FALSE(r.result.has_value());
    const std::string& e = r.result.error();
    CAPTURE(e);
    CHECK(e.rfind(path + ": line 6: ", 0) == 0);
    CHECK(contains(e, "has no Gyr_X, Gyr_Y, Gyr_Z (rate of turn) columns"));
    CHECK(contains(e, "with 'Rate of Turn' ticked"));
    CHECK_FALSE(contains(e, "Acc_X"));  // the accelerometer is there
    CHECK(e.find('\n') == std::string::npos);
    CHECK(r.samples.empty());
  }
}

TEST_CASE("a tab-separated export like OpenSense's, with gyro: zero-padded counters, empty UTC fields") {
  test::ScopedTempDir dir;
  std::string text = kPreamble +
                     "PacketCounter\tSampleTimeFine\tUTC_Nano\tUTC_Year\tAcc_X\tAcc_Y\tAcc_Z\tGyr_X\tGyr_Y\tGyr_Z\t"
                     "Mat[1][1]\n";
  for (int i = 0; i < 5; ++i) text += "0047" + std::to_string(i) + "\t\t\t\t0.5\t-5.2\t-8.2\t0.1\t0.2\t0.3\t0.85\n";
  const auto r = read(dir.write("tabs.txt", text));
  REQUIRE_MESSAGE(r.result.has_value(), (r.result ? "" : r.result.error()));
  CHECK(r.result->separator == '\t');
  CHECK_FALSE(r.result->has_mag);
  REQUIRE(r.samples.size() == 5);
  CHECK(r.samples[0].t_ns == 4'700'000'000LL);
  CHECK(r.samples[4].t_ns == 4'740'000'000LL);
  CHECK(r.samples[0].acc_mps2.y() == doctest::Approx(-5.2));
  CHECK(r.samples[0].gyr_radps.z() == doctest::Approx(0.3));
  CHECK_FALSE(r.samples[0].mag_b.has_value());
}

TEST_CASE("\\r\\n line ends read as \\n ones") {
  test::ScopedTempDir dir;
  std::string lf = kPreamble + kHeader;
  for (int i = 0; i < 4; ++i) lf += row(100 + i);
  std::string crlf;
  for (char c : lf) crlf += c == '\n' ? std::string("\r\n") : std::string(1, c);
  const auto a = read(dir.write("lf.txt", lf));
  const auto b = read(dir.write("crlf.txt", crlf));
  REQUIRE_MESSAGE(b.result.has_value(), (b.result ? "" : b.result.error()));
  REQUIRE(a.result.has_value());
  CHECK(b.result->header_rate_hz == doctest::Approx(100.0));
  REQUIRE(b.samples.size() == 4);
  for (std::size_t i = 0; i < 4; ++i) {
    CHECK(b.samples[i].t_ns == a.samples[i].t_ns);
    CHECK(b.samples[i].gyr_radps.z() == doctest::Approx(0.03));  // the last field, before the \r
  }
}

TEST_CASE("a last line cut short is dropped and flagged; a whole last line without a line end is kept") {
  test::ScopedTempDir dir;
  const std::string base = kPreamble + kHeader + row(1) + row(2) + row(3);
  SUBCASE("cut in the middle of a row") {
    const auto r = read(dir.write("cut.txt", base + "4,,0.1,0.2,9."));
    REQUIRE_MESSAGE(r.result.has_value(), (r.result ? "" : r.result.error()));
    CHECK(r.result->truncated_last_line);
    CHECK(r.result->rows == 3);
    CHECK(r.samples.size() == 3);
    CHECK(contains(app::mtmanager_note(*r.result), "last line was cut short"));
  }
  SUBCASE("cut inside a number of the last field") {
    const auto r = read(dir.write("cut2.txt", base + "4,,0.1,0.2,9.8,0.01,0.02,-"));
    REQUIRE(r.result.has_value());
    CHECK(r.result->truncated_last_line);
    CHECK(r.samples.size() == 3);
  }
  SUBCASE("complete, only the line end missing") {
    std::string last = row(4);
    last.pop_back();
    const auto r = read(dir.write("noeol.txt", base + last));
    REQUIRE(r.result.has_value());
    CHECK_FALSE(r.result->truncated_last_line);
    CHECK(r.samples.size() == 4);
  }
  SUBCASE("the same short row before the end is an error") {
    const std::string path = dir.write("short.txt", base + "4,,0.1,0.2,9.\n" + row(5));
    const auto r = read(path);
    REQUIRE_FALSE(r.result.has_value());
    CHECK(r.result.error() == path + ": line 10: 5 fields, the header has 8");
  }
}

TEST_CASE("empty file, header only, no header: one clear error naming the file") {
  test::ScopedTempDir dir;
  const std::string empty = dir.write("empty.txt", "");
  auto r = read(empty);
  REQUIRE_FALSE(r.result.has_value());
  CHECK(r.result.error() == empty + ": the file is empty");

  const std::string header_only = dir.write("header.txt", kPreamble + kHeader);
  r = read(header_only);
  REQUIRE_FALSE(r.result.has_value());
  CHECK(r.result.error() == header_only + ": no data rows after the header (line 6)");

  const std::string comments_only = dir.write("comments.txt", kPreamble);
  r = read(comments_only);
  REQUIRE_FALSE(r.result.has_value());
  CHECK(r.result.error().rfind(comments_only + ": no header row", 0) == 0);

  const std::string numbers = dir.write("numbers.txt", "1,2,3\n4,5,6\n");
  r = read(numbers);
  REQUIRE_FALSE(r.result.has_value());
  CHECK(contains(r.result.error(), numbers + ": line 1: this is not the header row of an MT Manager export"));
}

TEST_CASE("a row with another number of fields than the header, or a value that is not a number: error with its line") {
  test::ScopedTempDir dir;
  const std::string extra = dir.write("extra.txt", kPreamble + kHeader + row(1) + "2,,0.1,0.2,9.8,0.01,0.02,0.03,7\n");
  auto r = read(extra);
  REQUIRE_FALSE(r.result.has_value());
  CHECK(r.result.error() == extra + ": line 8: 9 fields, the header has 8");

  const std::string word = dir.write("word.txt", kPreamble + kHeader + row(1) + row(2, "", "abc"));
  r = read(word);
  REQUIRE_FALSE(r.result.has_value());
  CHECK(r.result.error() == word + ": line 8: Gyr_X 'abc' is not a number");

  const std::string counter = dir.write("counter.txt", kPreamble + kHeader + row(70000));
  r = read(counter);
  REQUIRE_FALSE(r.result.has_value());
  CHECK(contains(r.result.error(), "line 7: PacketCounter '70000' is not a whole number 0..65535"));
}

TEST_CASE("rows with an empty Acc or Gyr value are skipped and counted; the next row keeps its own time") {
  test::ScopedTempDir dir;
  const auto r = read(dir.write("holes.txt", kPreamble + kHeader + row(1) + row(2, "", "") + row(3)));
  REQUIRE_MESSAGE(r.result.has_value(), (r.result ? "" : r.result.error()));
  CHECK(r.result->rows == 3);
  CHECK(r.result->without_imu == 1);
  CHECK(r.result->lost_packets == 0);  // the row arrived, without gyro
  REQUIRE(r.samples.size() == 2);
  CHECK(r.samples[1].t_ns - r.samples[0].t_ns == 20'000'000);
  CHECK(contains(app::mtmanager_note(*r.result), "1 rows without acc/gyr skipped"));

  const std::string none = dir.write("none.txt", kPreamble + kHeader + row(1, "", "") + row(2, "", ""));
  const auto n = read(none);
  REQUIRE_FALSE(n.result.has_value());
  CHECK(contains(n.result.error(), "none of the 2 rows has all of Acc_X..Z and Gyr_X..Z"));
}

TEST_CASE("PacketCounter: a lost packet is a gap in time, and the 16-bit wrap continues the time") {
  test::ScopedTempDir dir;
  const auto r = read(dir.write("wrap.txt", kPreamble + kHeader + row(65534) + row(65535) + row(0) + row(2)));
  REQUIRE_MESSAGE(r.result.has_value(), (r.result ? "" : r.result.error()));
  CHECK(r.result->lost_packets == 1);
  REQUIRE(r.samples.size() == 4);
  CHECK(r.samples[0].t_ns == 655'340'000'000LL);
  CHECK(r.samples[2].t_ns - r.samples[1].t_ns == 10'000'000);
  CHECK(r.samples[3].t_ns - r.samples[2].t_ns == 20'000'000);  // counter 1 was lost
}

TEST_CASE("SampleTimeFine, when the rows have it, is the time (10 kHz ticks, across its 32-bit wrap)") {
  test::ScopedTempDir dir;
  const std::string text = kPreamble + kHeader + row(1, "4294967000") + row(2, "4294967200") + row(3, "104");
  const auto r = read(dir.write("stf.txt", text), 250.0);  // a --rate is not needed and not used
  REQUIRE_MESSAGE(r.result.has_value(), (r.result ? "" : r.result.error()));
  CHECK(r.result->time == app::MtManagerTime::sample_time_fine);
  CHECK(r.result->rate_hz == 0.0);
  REQUIRE(r.samples.size() == 3);
  CHECK(r.samples[0].t_ns == 429'496'700'000'000LL);
  CHECK(r.samples[1].t_ns - r.samples[0].t_ns == 20'000'000);
  CHECK(r.samples[2].t_ns - r.samples[1].t_ns == 20'000'000);  // 4294967200 → 2^32 + 104
  CHECK(contains(app::mtmanager_note(*r.result), "timed by SampleTimeFine"));

  const std::string gap = dir.write("stf-gap.txt", kPreamble + kHeader + row(1, "100") + row(2, ""));
  const auto g = read(gap);
  REQUIRE_FALSE(g.result.has_value());
  CHECK(g.result.error() == gap + ": line 8: SampleTimeFine is empty, but the first row has one");
}

TEST_CASE("no SampleTimeFine and no Update Rate: an error asking for --rate; with it, the file reads") {
  test::ScopedTempDir dir;
  const std::string path = dir.write("norate.txt", "// Start Time: Unknown\n" + kHeader + row(1) + row(2));
  const auto r = read(path);
  REQUIRE_FALSE(r.result.has_value());
  CHECK(r.result.error().rfind(path + ": ", 0) == 0);
  CHECK(contains(r.result.error(), "give the sample rate (--rate HZ)"));
  const auto ok = read(path, 200.0);
  REQUIRE(ok.result.has_value());
  CHECK(ok.samples[1].t_ns - ok.samples[0].t_ns == 5'000'000);
}

TEST_CASE("the callback stops the reading") {
  int n = 0;
  const auto r = app::read_imu_mtmanager(neura("00B40C48"), 0.0, [&](const nav::ImuSample&) { return ++n < 10; });
  REQUIRE(r.has_value());
  CHECK(n == 10);
  CHECK(r->samples == 10);
}

TEST_CASE("format detection: the real exports are MT Manager, the CSV recordings are not; read_imu_file reads them") {
  CHECK(app::looks_like_mtmanager(neura("00B40C48")));
  CHECK(app::looks_like_mtmanager(opensense("00B4227C")));
  CHECK_FALSE(app::looks_like_mtmanager(test::data_path("foot-ins/xio-gait-tracking/short_walk.csv")));
  CHECK_FALSE(app::looks_like_mtmanager(test::data_path("foot-ins/openshoe/OpenShoeDataSet.txt")));
  CHECK(app::imu_format_of(neura("00B40C48"), "auto") == app::ImuFormat::mtmanager);
  CHECK(app::imu_format_of(neura("00B40C48"), "auto", true) == app::ImuFormat::csv);  // --columns: CSV
  CHECK(app::imu_format_of(test::data_path("foot-ins/openshoe/OpenShoeDataSet.txt"), "auto") == app::ImuFormat::csv);

  test::ScopedTempDir dir;
  CHECK(app::looks_like_mtmanager(dir.write("bare.txt", "\n" + kHeader + row(1))));  // no `//` lines

  std::uint64_t n = 0;
  auto r = app::read_imu_file(neura("00B40C3C"), {}, [&](const nav::ImuSample&) { return ++n > 0; });
  REQUIRE_MESSAGE(r.has_value(), (r ? "" : r.error()));
  CHECK(r->samples == 2503);
  CHECK_FALSE(r->xbus);
  CHECK(r->note == "2503 MT Manager rows timed by PacketCounter at the export's 100 Hz, 0 lost packets");

  // Read as CSV on purpose, the error says what the file is.
  app::ImuFileOptions csv;
  csv.format = "csv";
  r = app::read_imu_file(neura("00B40C3C"), csv, [](const nav::ImuSample&) { return true; });
  REQUIRE_FALSE(r.has_value());
  CHECK(contains(r.error(), "looks like an MT Manager text export: read it with --format mtmanager"));
}
