// The paper reproduction and the foot INS on real data, written to docs/results.md:
//   build/dev/bench/bench_paper [SOURCE_DIR]     (default: the current folder)
// Simulates the paper's four users (one calibration walk, two building walks each),
// evaluates every calibration mode as the paper's Table 3 does, runs the foot INS on
// tests/data/foot-ins, and rewrites docs/results.md and docs/figures/paper_cdf_e_d.svg.
// Deterministic: the same build gives the same files. Progress goes to stderr.
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <string>

#include <fmt/core.h>

#include "output/atomic_file.hpp"
#include "paper/paper_experiment.hpp"
#include "paper/real_foot_data.hpp"
#include "paper/results_page.hpp"

int main(int argc, char** argv) {
  using namespace stepcal;
  if (argc > 2 || (argc == 2 && std::string(argv[1]).starts_with("-"))) {
    fmt::print(stderr, "usage: bench_paper [SOURCE_DIR]   (rewrites SOURCE_DIR/docs/results.md; default .)\n");
    return 2;
  }
  const std::string root = argc == 2 ? argv[1] : ".";
  if (!std::filesystem::exists(root + "/tests/data/foot-ins")) {
    fmt::print(stderr, "bench_paper: {}/tests/data/foot-ins not found; run it from the source tree or give its path\n",
               root);
    return 3;
  }
  const auto t0 = std::chrono::steady_clock::now();
  auto run = bench::run_paper_experiment([](const std::string& line) { fmt::print(stderr, "{}\n", line); });
  if (!run) {
    fmt::print(stderr, "bench_paper: {}\n", run.error());
    return 1;
  }
  auto foot = bench::run_foot_datasets(root + "/tests/data");
  if (!foot) {
    fmt::print(stderr, "bench_paper: {}\n", foot.error());
    return 1;
  }
  std::error_code ec;
  std::filesystem::create_directories(root + "/docs/figures", ec);
  for (const auto& [path, text] : {std::pair{root + "/docs/results.md", bench::results_markdown(*run, *foot)},
                                   std::pair{root + "/docs/" + bench::kCdfFigure, bench::cdf_svg(*run)},
                                   std::pair{root + "/docs/" + bench::kCdfZoomFigure, bench::cdf_svg(*run, 1.5)}}) {
    if (auto w = app::write_file_atomically(path, text); !w) {
      fmt::print(stderr, "bench_paper: {}\n", w.error());
      return 1;
    }
    fmt::print(stderr, "wrote {}\n", path);
  }
  const double wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  fmt::print(stderr, "{:.0f} min of walking simulated and analysed in {:.1f} s\n", run->simulated_s / 60.0, wall_s);
  return 0;
}
