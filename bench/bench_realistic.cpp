// Stride detection and heading on realistic walks: per user and route, what the pocket
// INS and the foot INS found against the walk's true strides, and their heading error
// e_ψ against the sensors' true attitude (tests/realistic/realistic_walks.hpp and
// realistic_heading.hpp, the same seeds as the tests).
//   bench_realistic [profile=typical] [routes=corridor,calibration,building] [--detail] [--hybrid]
// --detail lists every missed stride, every stride given the wrong class, e_ψ at every
// ground-truth point and its change across every standing period, and the thigh's rise.
// --hybrid runs hybrid with the user's slope (the straight-strides truth fit of the user's
// typical calibration walk, what a good stored calibration holds) and prints the walk's
// distance against the truth.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <variant>
#include <vector>

#include "realistic_heading.hpp"
#include "realistic_walks.hpp"
#include "stepcal/sim/truth_fit.hpp"

using namespace stepcal;

namespace {

void detail(const test::RealisticRun& r) {
  for (std::size_t i = 0; i < r.rec.strides.size(); ++i) {
    const auto& s = r.rec.strides[i];
    const int j = r.pocket_match.pair_of_truth[i];
    const double t = 1e-9 * static_cast<double>(s.thigh_max_ns);
    if (j < 0) {
      std::printf("  missed %zu (%s) at %.2f s, %.2f m/s, true Δθ %.1f°\n", i, std::string(sim::stride_kind_name(s.kind)).c_str(),
                  t, s.speed_mps, s.thigh_amplitude_deg);
      continue;
    }
    const auto& c = r.run.walk.cycles[static_cast<std::size_t>(j)];
    const bool stairs = c.activity == nav::pocket::Activity::stairs_up || c.activity == nav::pocket::Activity::stairs_down;
    const bool true_stairs = s.kind == sim::StrideKind::stairs_up || s.kind == sim::StrideKind::stairs_down;
    if (stairs != true_stairs) {
      std::printf("  %zu (%s) at %.2f s taken for %s: true min/max %.1f/%.1f°, cycle %.1f/%.1f°, rise %+.3f m\n", i,
                  std::string(sim::stride_kind_name(s.kind)).c_str(), t, std::string(nav::pocket::activity_name(c.activity)).c_str(),
                  s.thigh_min_deg, s.thigh_max_deg, c.pitch_min_deg, c.pitch_max_deg, c.rise_m);
    }
  }
  // The measured rise per true stride class (flight ends apart: they climb one riser).
  struct Stats {
    int n = 0, nan = 0;
    double sum = 0, sq = 0, lo = 1e9, hi = -1e9;
    std::vector<double> all;
    void add(double v) {
      if (std::isnan(v)) { ++nan; return; }
      ++n; sum += v; sq += v * v; lo = std::min(lo, v); hi = std::max(hi, v);
      all.push_back(v);
    }
    [[nodiscard]] double q(double f) const {
      if (all.empty()) return 0.0;
      std::vector<double> v = all;
      std::sort(v.begin(), v.end());
      return v[static_cast<std::size_t>(f * static_cast<double>(v.size() - 1))];
    }
  };
  Stats level, up, down, up_end, down_end;
  const auto stair = [](sim::StrideKind k) { return k == sim::StrideKind::stairs_up || k == sim::StrideKind::stairs_down; };
  for (std::size_t i = 0; i < r.rec.strides.size(); ++i) {
    const auto& s = r.rec.strides[i];
    const int j = r.pocket_match.pair_of_truth[i];
    if (j < 0) continue;
    const double v = r.run.walk.cycles[static_cast<std::size_t>(j)].rise_m;
    const bool end = (i == 0 || !stair(r.rec.strides[i - 1].kind)) || (i + 1 >= r.rec.strides.size() || !stair(r.rec.strides[i + 1].kind));
    if (s.kind == sim::StrideKind::stairs_up) (end ? up_end : up).add(v);
    else if (s.kind == sim::StrideKind::stairs_down) (end ? down_end : down).add(v);
    else level.add(v);
  }
  const auto line = [](const char* name, const Stats& x) {
    const double m = x.n ? x.sum / x.n : 0.0;
    std::printf("  rise %-9s n %4d (nan %3d): mean %+.3f sd %.3f min %+.3f max %+.3f m; p5 %+.3f p25 %+.3f p50 %+.3f p75 %+.3f p95 %+.3f\n", name, x.n, x.nan, m,
                x.n ? std::sqrt(std::max(0.0, x.sq / x.n - m * m)) : 0.0, x.lo, x.hi, x.q(0.05), x.q(0.25), x.q(0.5), x.q(0.75), x.q(0.95));
  };
  // Every flight's ends, as the pocket INS saw them: two strides before and after.
  for (std::size_t i = 1; i + 1 < r.rec.strides.size(); ++i) {
    const bool here = stair(r.rec.strides[i].kind);
    const bool before = stair(r.rec.strides[i - 1].kind);
    if (here == before) continue;
    std::printf("  flight %s at %.1f s:", here ? "start" : "end", 1e-9 * static_cast<double>(r.rec.strides[i].thigh_max_ns));
    for (std::size_t k = i >= 2 ? i - 2 : 0; k <= i + 2 && k < r.rec.strides.size(); ++k) {
      const int j = r.pocket_match.pair_of_truth[k];
      const auto kind = r.rec.strides[k].kind;
      const char* t = kind == sim::StrideKind::stairs_up ? "U" : kind == sim::StrideKind::stairs_down ? "D" : "L";
      if (j < 0) {
        std::printf("  %s/-", t);
        continue;
      }
      const auto& c = r.run.walk.cycles[static_cast<std::size_t>(j)];
      const char* a = c.activity == nav::pocket::Activity::stairs_up ? "U" : c.activity == nav::pocket::Activity::stairs_down ? "D" : "L";
      std::printf("  %s/%s %+.2f (%+.2f)", t, a, c.rise_m, c.swing_rise_m);
    }
    std::printf("\n");
  }
  line("level", level);
  line("up", up);
  line("up end", up_end);
  line("down", down);
  line("down end", down_end);
}

// Where hybrid's distance error comes from: per stride role, the true length against the
// length the hybrid track gave the matched cycle (its model at that time on the measured
// Δθ) and against the same model on the true Δθ.
void hybrid_detail(const test::RealisticRun& r) {
  const auto& run = *r.run.modes.front().run;
  // The hybrid track's per-cycle stride: its distance steps between points.
  const auto& pts = run.track.points();
  std::vector<double> stride(r.run.walk.cycles.size(), 0.0);
  for (std::size_t j = 0; j < stride.size() && j < pts.size(); ++j) {
    const Eigen::Vector3d prev = j == 0 ? Eigen::Vector3d::Zero() : pts[j - 1].p_n;
    stride[j] = (pts[j].p_n - prev).head<2>().norm();
  }
  const auto fit = sim::fit_strides(sim::straight_strides(r.rec.strides), "straight");
  std::printf("  walk's own straight fit a %.4f b %+.3f (n %d)\n", fit.slope_m_per_deg, fit.offset_m, fit.n);
  struct Sum { int n = 0; double truth = 0, track = 0, amp_err = 0; };
  std::array<Sum, 7> by{};
  const char* names[] = {"level", "start", "stop", "up", "down", "turn", "next-to-stop"};
  std::vector<bool> matched(stride.size(), false);
  for (std::size_t i = 0; i < r.rec.strides.size(); ++i) {
    const auto& s = r.rec.strides[i];
    const int j = r.pocket_match.pair_of_truth[i];
    if (j < 0) continue;
    matched[static_cast<std::size_t>(j)] = true;
    std::size_t k = static_cast<std::size_t>(s.kind);
    if (s.kind == sim::StrideKind::level) {
      const bool turn = i > 0 && std::abs(std::remainder(s.heading_deg - r.rec.strides[i - 1].heading_deg, 360.0)) > 15.0;
      const bool near = (i > 0 && r.rec.strides[i - 1].kind != sim::StrideKind::level) ||
                        (i + 1 < r.rec.strides.size() && r.rec.strides[i + 1].kind != sim::StrideKind::level);
      if (turn) k = 5;
      else if (near) k = 6;
    }
    if (s.kind == sim::StrideKind::start || s.kind == sim::StrideKind::stop) {
      const auto& c = r.run.walk.cycles[static_cast<std::size_t>(j)];
      std::printf("  %s stride %zu: true %.3f m Δθ %.1f° (min %+.1f max %+.1f), cycle Δθ %.1f° (min %+.1f max %+.1f) first %d, track %.3f m\n",
                  std::string(sim::stride_kind_name(s.kind)).c_str(), i, s.length_m, s.thigh_amplitude_deg, s.thigh_min_deg,
                  s.thigh_max_deg, c.amplitude_deg, c.pitch_min_deg, c.pitch_max_deg, c.first_of_bout ? 1 : 0,
                  stride[static_cast<std::size_t>(j)]);
    }
    auto& b = by[k];
    ++b.n;
    b.truth += s.length_m;
    b.track += stride[static_cast<std::size_t>(j)];
    b.amp_err += r.run.walk.cycles[static_cast<std::size_t>(j)].amplitude_deg - s.thigh_amplitude_deg;
  }
  double extra = 0.0;
  for (std::size_t j = 0; j < stride.size(); ++j) if (!matched[j]) extra += stride[j];
  for (std::size_t k = 0; k < by.size(); ++k) {
    const auto& b = by[k];
    if (b.n == 0) continue;
    std::printf("  hybrid %-12s n %3d: true %7.2f m, track %7.2f m (%+6.2f m, %+.3f m/stride), Δθ error %+.2f°\n", names[k], b.n,
                b.truth, b.track, b.track - b.truth, (b.track - b.truth) / b.n, b.amp_err / b.n);
  }
  std::printf("  hybrid unmatched cycles: %.2f m; lead-off factor %.3f (%d measured)\n", extra, run.start.steps, run.lead_offs_measured);
  // Every sample: its residual against the learned model, and whether it was used.
  if (std::getenv("STEPCAL_HYBRID_SAMPLES")) {
    const double a = run.result.model.slope_m_per_deg;
    for (const auto& smp : run.samples) {
      std::printf("  sample %6.1f s: Δθ %5.1f° s_f %.3f m  r %+.3f m  %s\n", 1e-9 * static_cast<double>(smp.t_ns), smp.amplitude_deg,
                  smp.length_m, smp.length_m - a * smp.amplitude_deg, std::string(nav::calibration::exclusion_name(smp.excluded)).c_str());
    }
  }
  for (const auto& e : run.events) {
    if (const auto* c = std::get_if<nav::calibration::ModelChange>(&e)) {
      std::printf("  model change at %.1f s: a %.4f b %+.3f\n", 1e-9 * static_cast<double>(c->t_ns), c->model.slope_m_per_deg,
                  c->model.offset_m);
    }
  }
}

void heading_line(const char* profile, int user, const std::string& route, const char* ins, const test::InsHeading& h) {
  std::printf("%s user %d %-11s %s e_psi: points mean|.| %.2f max %.2f deg, end %+.2f, walk max %.2f; "
              "across stops max %.2f rms %.2f deg (%zu); position from heading: points max %.2f m, end %.2f m; "
              "stride heading (%d straight): end %+.2f max %.2f deg\n",
              profile, user, route.c_str(), ins, h.mean_abs_points_deg(), h.max_abs_points_deg(), h.end_deg, h.max_abs_deg,
              h.stop_change_max_abs_deg, h.stop_change_rms_deg, h.stops.size(), h.max_pos_points_m(), h.pos_end_m, h.straight,
              h.stride_end_deg, h.stride_max_abs_deg);
}

void heading_detail(const test::RealisticRun& r, const test::HeadingReport& h) {
  for (std::size_t i = 0; i < r.rec.points.size(); ++i) {
    std::printf("  point %-6s at %7.1f s: e_psi pocket %+6.2f foot %+6.2f deg; position from heading pocket %.2f foot %.2f m\n",
                r.rec.points[i].id.c_str(), 1e-9 * static_cast<double>(r.rec.points[i].stop_start_ns.value_or(0)), h.pocket.at_points_deg[i],
                h.foot.at_points_deg[i], h.pocket.pos_points_m[i], h.foot.pos_points_m[i]);
  }
  for (std::size_t i = 0; i < h.pocket.stops.size(); ++i) {
    const auto& p = h.pocket.stops[i];
    std::printf("  standing %7.1f–%7.1f s (%.1f s): e_psi change pocket %+6.2f foot %+6.2f deg\n", 1e-9 * static_cast<double>(p.start_ns),
                1e-9 * static_cast<double>(p.end_ns), 1e-9 * static_cast<double>(p.end_ns - p.start_ns), p.change_deg,
                h.foot.stops[i].change_deg);
  }
}

}  // namespace

int main(int argc, char** argv) {
  std::string profile = "typical";
  std::string routes = "corridor,calibration,building";
  bool show = false;
  bool hybrid = false;
  int positional = 0;
  for (int i = 1; i < argc; ++i) {
    if (std::strcmp(argv[i], "--detail") == 0) {
      show = true;
    } else if (std::strcmp(argv[i], "--hybrid") == 0) {
      hybrid = true;
    } else if (positional++ == 0) {
      profile = argv[i];
    } else {
      routes = argv[i];
    }
  }
  std::size_t at = 0;
  std::vector<std::string> list;
  while (at <= routes.size()) {
    const std::size_t comma = routes.find(',', at);
    list.push_back(routes.substr(at, comma == std::string::npos ? std::string::npos : comma - at));
    at = comma == std::string::npos ? routes.size() + 1 : comma + 1;
  }
  // --hybrid: each user's slope, from the user's typical calibration walk (once per user).
  std::array<double, 5> user_slope{};
  if (hybrid) {
    for (int user = 1; user <= 4; ++user) user_slope[static_cast<std::size_t>(user)] = test::user_slope_m_per_deg(user);
  }
  for (const std::string& route : list) {
    for (int user = 1; user <= 4; ++user) {
      app::AnalysisOptions o;
      if (hybrid) {
        o.modes = {nav::calibration::Mode::hybrid};
        o.slope_m_per_deg = user_slope[static_cast<std::size_t>(user)];
      }
      const auto r = test::run_realistic(route, user, profile, test::realistic_seed(route, user), o);
      const double d = r.run.foot_distance_m.value_or(0.0);
      if (hybrid && !r.run.modes.empty() && r.run.modes.front().run) {
        const double dh = r.run.modes.front().run->track.distance_m();
        std::printf("%s user %d %-11s hybrid (a = %.4f m/deg): %.2f of %.2f m (%+.2f %%)\n", profile.c_str(), user,
                    route.c_str(), *o.slope_m_per_deg, dh, r.rec.true_distance_m, 100.0 * (dh / r.rec.true_distance_m - 1.0));
        if (show) hybrid_detail(r);
      }
      std::printf("%s user %d %-11s pocket: %s\n", profile.c_str(), user, route.c_str(), r.pocket_match.summary().c_str());
      std::printf("%s user %d %-11s foot:   %s; %.2f of %.2f m (%+.2f %%)\n", profile.c_str(), user, route.c_str(),
                  r.foot_match.summary().c_str(), d, r.rec.true_distance_m, 100.0 * (d / r.rec.true_distance_m - 1.0));
      {
        // Δθ as the pocket INS measures it against the thigh's true one (level strides).
        double sum = 0.0, sum2 = 0.0;
        int n = 0;
        for (std::size_t i = 0; i < r.rec.strides.size(); ++i) {
          const int j = r.pocket_match.pair_of_truth[i];
          if (j < 0 || r.rec.strides[i].kind != sim::StrideKind::level) continue;
          const double e = r.run.walk.cycles[static_cast<std::size_t>(j)].amplitude_deg - r.rec.strides[i].thigh_amplitude_deg;
          sum += e;
          sum2 += e * e;
          ++n;
        }
        if (n > 0) {
          std::printf("%s user %d %-11s Δθ − true Δθ on level strides: mean %+.2f°, rms %.2f° (%d)\n", profile.c_str(), user,
                      route.c_str(), sum / n, std::sqrt(sum2 / n), n);
        }
      }
      const test::HeadingReport h = test::heading_report(r);
      std::printf("%s user %d %-11s pocket still periods %d: gyro bias updated %d, refused %d\n", profile.c_str(), user,
                  route.c_str(), r.run.pocket_summary.still_periods, r.run.pocket_summary.bias_updates,
                  r.run.pocket_summary.bias_rejected);
      heading_line(profile.c_str(), user, route, "pocket", h.pocket);
      heading_line(profile.c_str(), user, route, "foot  ", h.foot);
      if (show) {
        detail(r);
        heading_detail(r, h);
      }
    }
  }
  return 0;
}
