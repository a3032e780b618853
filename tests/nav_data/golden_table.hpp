#pragma once
// A golden file of navigation output: a CSV table (comment lines '#', one header row)
// under tests/golden/, compared field by field with the output of the code as it is now.
// Numbers agree when |now − golden| ≤ kAbsTol + kRelTol·|golden| (columns named
// *heading*: the difference wrapped to ±180°); other fields must be equal. On a mismatch
// the first differing rows are printed with the columns that differ and how to
// regenerate the files. With STEPCAL_UPDATE_GOLDEN=1 the file is rewritten instead.
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <doctest/doctest.h>

#include "test_paths.hpp"

namespace stepcal::test {

// 1e-6 relative: a real change of the filters shows; g++ and clang builds agree far
// closer than this (checked when the files were made). The absolute floor (1e-6 of the
// column's unit: µm, µs, µdeg) is for values near zero.
inline constexpr double kRelTol = 1e-6;
inline constexpr double kAbsTol = 1e-6;
inline constexpr int kMaxPrintedRows = 8;

struct GoldenTable {
  std::string file;                         // under tests/golden/
  std::vector<std::string> comments;        // written as '# ...' lines
  std::vector<std::string> columns;
  std::vector<std::vector<std::string>> rows;

  void add(std::vector<std::string> row) { rows.push_back(std::move(row)); }
};

// A number as the golden files write it: enough digits for the tolerance.
inline std::string num(double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.10g", v);
  return buf;
}

inline std::string golden_path(const std::string& file) { return source_dir() + "/tests/golden/" + file; }

inline std::string join(const std::vector<std::string>& f) {
  std::string s;
  for (std::size_t i = 0; i < f.size(); ++i) s += (i ? "," : "") + f[i];
  return s;
}

inline std::vector<std::string> split(const std::string& line) {
  std::vector<std::string> out;
  std::stringstream in(line);
  std::string f;
  while (std::getline(in, f, ',')) out.push_back(f);
  if (!line.empty() && line.back() == ',') out.emplace_back();
  return out;
}

inline bool as_number(const std::string& s, double& v) {
  if (s.empty()) return false;
  char* end = nullptr;
  v = std::strtod(s.c_str(), &end);
  return end == s.c_str() + s.size();
}

inline bool field_matches(const std::string& column, const std::string& golden, const std::string& now) {
  double g = 0, n = 0;
  if (!as_number(golden, g) || !as_number(now, n)) return golden == now;
  if (std::isnan(g) || std::isnan(n)) return std::isnan(g) && std::isnan(n);
  double d = n - g;
  if (column.find("heading") != std::string::npos) d = std::remainder(d, 360.0);
  return std::abs(d) <= kAbsTol + kRelTol * std::abs(g);
}

inline void write_golden(const GoldenTable& t) {
  std::ofstream f(golden_path(t.file), std::ios::trunc);
  REQUIRE_MESSAGE(f, "cannot write " << golden_path(t.file));
  for (const auto& c : t.comments) f << "# " << c << "\n";
  f << "# regenerate: STEPCAL_UPDATE_GOLDEN=1 ctest --test-dir BUILD -R golden (tests/golden/README.md)\n";
  f << join(t.columns) << "\n";
  for (const auto& r : t.rows) f << join(r) << "\n";
}

// Checks `now` against its golden file (or rewrites the file when asked to).
inline void check_golden(const GoldenTable& now) {
  if (std::getenv("STEPCAL_UPDATE_GOLDEN") != nullptr) {
    write_golden(now);
    MESSAGE("wrote " << golden_path(now.file));
    return;
  }
  std::ifstream f(golden_path(now.file));
  REQUIRE_MESSAGE(f, "no golden file " << golden_path(now.file)
                                       << "; create it with STEPCAL_UPDATE_GOLDEN=1 (tests/golden/README.md)");
  std::vector<std::string> columns;
  std::vector<std::vector<std::string>> golden;
  std::string line;
  while (std::getline(f, line)) {
    if (line.empty() || line[0] == '#') continue;
    if (columns.empty()) {
      columns = split(line);
    } else {
      golden.push_back(split(line));
    }
  }
  REQUIRE_MESSAGE(columns == now.columns, now.file << ": the columns changed: golden " << join(columns) << ", now "
                                                   << join(now.columns));
  int differ = 0;
  const std::size_t n = std::max(golden.size(), now.rows.size());
  for (std::size_t i = 0; i < n; ++i) {
    const bool have_g = i < golden.size(), have_n = i < now.rows.size();
    std::string which;
    if (have_g && have_n) {
      for (std::size_t c = 0; c < columns.size(); ++c) {
        const std::string g = c < golden[i].size() ? golden[i][c] : "", v = c < now.rows[i].size() ? now.rows[i][c] : "";
        if (!field_matches(columns[c], g, v)) which += (which.empty() ? "" : " ") + columns[c];
      }
      if (which.empty()) continue;
    }
    if (differ == 0) {
      std::printf("%s differs from the code's output now (data row: - golden, + now):\n  %s\n",
                  golden_path(now.file).c_str(), join(columns).c_str());
    }
    if (++differ <= kMaxPrintedRows) {
      std::printf("row %zu%s%s\n- %s\n+ %s\n", i + 1, which.empty() ? "" : ", differs in: ", which.c_str(),
                  have_g ? join(golden[i]).c_str() : "(none)", have_n ? join(now.rows[i]).c_str() : "(none)");
    }
  }
  if (differ > kMaxPrintedRows) std::printf("... and %d more rows\n", differ - kMaxPrintedRows);
  if (differ > 0) {
    std::printf("If the change is intended, regenerate the golden files and review their diff in the commit:\n"
                "  STEPCAL_UPDATE_GOLDEN=1 ctest --test-dir BUILD -R golden\n");
  }
  CHECK_MESSAGE(differ == 0, now.file << ": " << differ << " of " << n
                                      << " rows differ from the golden output (printed above; tolerance "
                                      << kRelTol << " relative + " << kAbsTol << " absolute)");
}

}  // namespace stepcal::test
