// The SVG charts: tick choice, that every series and label is in the document, equal
// scaling for maps, escaping, and the evaluation figures of a small hand-made run.
#include <doctest/doctest.h>

#include <limits>
#include <regex>
#include <string>

#include "plot/evaluation_plots.hpp"
#include "plot/svg_chart.hpp"
#include "stepcal/nav/eval/metrics.hpp"

using namespace stepcal;
using namespace stepcal::app::plot;

namespace {

std::size_t count(const std::string& s, const std::string& what) {
  std::size_t n = 0;
  for (std::size_t at = s.find(what); at != std::string::npos; at = s.find(what, at + 1)) ++n;
  return n;
}

}  // namespace

TEST_CASE("nice ticks: 1-2-5 steps covering the range") {
  const auto unit = nice_ticks(0.0, 1.0);
  REQUIRE(unit.size() == 6);
  for (std::size_t i = 0; i < unit.size(); ++i) CHECK(unit[i] == doctest::Approx(0.2 * static_cast<double>(i)));
  const auto t = nice_ticks(-3.2, 47.0);
  REQUIRE(t.size() >= 4);
  CHECK(t.front() == doctest::Approx(0.0));
  CHECK(t[1] - t[0] == doctest::Approx(10.0));
  CHECK(t.back() == doctest::Approx(40.0));
  CHECK(nice_ticks(1.0, 1.0).empty());
}

TEST_CASE("a chart: axes, labels, one path per line series, markers, legend, escaped text") {
  Chart c;
  c.title = "errors <per mode> & more";
  c.x.label = "e_d [m]";
  c.y.label = "fraction";
  Series a;
  a.label = "hybrid";
  a.x = {0, 1, 2};
  a.y = {0, 0.5, 1};
  Series b = a;
  b.label = "full";
  b.kind = SeriesKind::step;
  Series p;
  p.label = "points";
  p.kind = SeriesKind::markers;
  p.x = {0.5, 1.5};
  p.y = {0.2, 0.8};
  p.point_labels = {"P1", "P2"};
  c.series = {a, b, p};
  const std::string svg = render_svg(c);
  CHECK(svg.rfind("<?xml", 0) == 0);
  CHECK(svg.find("</svg>") != std::string::npos);
  CHECK(svg.find("errors &lt;per mode&gt; &amp; more") != std::string::npos);
  CHECK(svg.find(">e_d [m]<") != std::string::npos);
  CHECK(svg.find(">fraction<") != std::string::npos);
  CHECK(count(svg, "<path ") == 2);
  CHECK(count(svg, "<circle ") == 2 + 1);  // the points and the legend's sample
  CHECK(svg.find(">P2<") != std::string::npos);
  CHECK(svg.find(">hybrid<") != std::string::npos);
  // The step series has a horizontal segment before each rise: 2 extra vertices.
  const std::regex path(R"re(<path d="([^"]*)")re");
  std::vector<std::string> ds;
  for (auto it = std::sregex_iterator(svg.begin(), svg.end(), path); it != std::sregex_iterator(); ++it) {
    ds.push_back((*it)[1]);
  }
  REQUIRE(ds.size() == 2);
  CHECK(count(ds[0], "L") == 2);
  CHECK(count(ds[1], "L") == 4);
}

TEST_CASE("equal scale: a metre is as long in x as in y") {
  Chart c;
  c.width_px = 800;
  c.height_px = 400;
  c.equal_scale = true;
  Series s;
  s.x = {0, 10};
  s.y = {0, 10};
  c.series = {s};
  const std::string svg = render_svg(c);
  const std::regex path(R"re(<path d="M([0-9.]+),([0-9.]+) L([0-9.]+),([0-9.]+)")re");
  std::smatch m;
  REQUIRE(std::regex_search(svg, m, path));
  const double dx = std::stod(m[3]) - std::stod(m[1]);
  const double dy = std::stod(m[2]) - std::stod(m[4]);
  CHECK(dx > 0);
  CHECK(dx == doctest::Approx(dy).epsilon(0.01).scale(0));
}

TEST_CASE("non-finite values leave gaps, never NaN in the document") {
  Chart c;
  Series s;
  s.x = {0, 1, std::nan(""), 3, 4};
  s.y = {0, 1, 2, 3, std::numeric_limits<double>::infinity()};
  c.series = {s};
  const std::string svg = render_svg(c);
  CHECK(svg.find("nan") == std::string::npos);
  CHECK(svg.find("inf") == std::string::npos);
  CHECK(count(svg, " M") + (svg.find("d=\"M") != std::string::npos ? 1 : 0) == 2);
}

TEST_CASE("evaluation figures of a small run: all five, with the data they need") {
  namespace cal = nav::calibration;
  app::PocketRun run;
  run.pocket_summary.first_ns = 0;
  run.pocket_summary.last_ns = 100'000'000'000;
  run.points = {{"A", Eigen::Vector3d(0, 0, 0), {}, {}}, {"B", Eigen::Vector3d(10, 0, 0), {}, {}},
                {"C", Eigen::Vector3d(10, 10, 0), {}, {}}};
  run.match = nav::eval::MatchResult{};
  run.match->matches = {{0, 0, 1'000'000'000}, {1, 1, 40'000'000'000}, {2, 2, 80'000'000'000}};
  for (cal::Mode mode : {cal::Mode::offset, cal::Mode::full}) {
    app::ModeReport rep;
    rep.mode = mode;
    cal::ModeRun r;
    r.mode = mode;
    r.initial_model = nav::pocket::StepModel::universal();
    r.result.model = {0.03, 0.1};
    // A track in its own frame, turned by 90° from the truth.
    r.track.push(0, Eigen::Vector3d(0, 0, 0));
    r.track.push(30'000'000'000, Eigen::Vector3d(0, 9.8, 0));
    r.track.push(70'000'000'000, Eigen::Vector3d(-10.1, 9.8, 0));
    for (int k = 0; k < 20; ++k) {
      cal::CalibrationSample s;
      s.t_ns = k * 1'000'000'000LL;
      s.amplitude_deg = 30.0 + k;
      s.length_m = 0.03 * s.amplitude_deg + 0.1;
      s.excluded = k == 3 ? cal::Exclusion::turn : cal::Exclusion::none;
      r.samples.push_back(s);
    }
    cal::ModelChange ch;
    ch.t_ns = 20'000'000'000;
    ch.model = {0.05, -0.2};
    r.events.push_back(ch);
    cal::OffsetConverged done;
    done.t_ns = 50'000'000'000;
    done.offset_m = -0.2;
    r.events.push_back(done);
    std::vector<Eigen::Vector3d> truth, est;
    for (const auto& m : run.match->matches) {
      truth.push_back(run.points[m.point].p_n);
      est.push_back(r.track.at(m.t_ns));
    }
    rep.metrics = nav::eval::evaluate(truth, est);
    rep.run = std::move(r);
    run.modes.push_back(std::move(rep));
  }
  const auto figs = evaluation_figures(run, "walk 1");
  REQUIRE(figs.size() == 5);
  CHECK(figs[0].file == "trajectory.svg");
  CHECK(figs[1].file == "height.svg");
  CHECK(figs[2].file == "step_length_fit.svg");
  CHECK(figs[3].file == "offset_convergence.svg");
  CHECK(figs[4].file == "cdf_e_d.svg");
  // The trajectory is turned onto the truth: the offset track ends near C (10, 10).
  const Series& track = figs[0].chart.series[0];
  CHECK(track.x.back() == doctest::Approx(10.0).epsilon(0.05).scale(0));
  CHECK(track.y.back() == doctest::Approx(10.1).epsilon(0.05).scale(0));
  // Height: two tracks and the points at their stops.
  CHECK(figs[1].chart.series.size() == 3);
  CHECK(figs[1].chart.series[2].x.size() == 3);
  // Scatter: 19 used, 1 excluded; two model lines.
  CHECK(figs[2].chart.series.size() == 4);
  // Offset over time: only the offset mode, plus the convergence marker and the full reference.
  CHECK(figs[3].chart.series.size() == 3);
  CHECK(figs[3].chart.series[0].kind == SeriesKind::step);
  // One CDF per mode with metrics.
  CHECK(figs[4].chart.series.size() == 2);
  for (const auto& f : figs) CHECK(render_svg(f.chart).find("</svg>") != std::string::npos);
}
