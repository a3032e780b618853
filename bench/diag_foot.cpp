// Diagnostics of the foot INS on realistic walks (not a benchmark; not run by run.sh).
//   diag_foot gen OUT.bin ROUTE USER PROFILE|FILE.json [SEED]   simulate once, store the foot samples and truth
//   diag_foot run IN.bin [--jumps DEG] [--list]                  run the foot INS, per stride e_psi vs truth
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "realistic_walks.hpp"
#include "stepcal/nav/foot/foot_ins.hpp"

using namespace stepcal;

namespace {

struct Rec {
  std::int64_t t_ns;       // device time
  std::int64_t walk_ns;    // walk time
  double acc[3], gyr[3];
  std::uint8_t acc_clip, gyr_clip;
  double q_true[4];  // w x y z
  double v_true;     // |v| true
  double mag[3];
  std::uint8_t has_mag;
  double w_true;     // |ω| true
};
struct TS {
  std::int64_t end_ns, toe_off_ns, heel_strike_ns;
  double length_m, heading_deg, dz;
  int kind;
};

template <class T>
void wr(std::ofstream& f, const std::vector<T>& v) {
  const std::uint64_t n = v.size();
  f.write(reinterpret_cast<const char*>(&n), sizeof n);
  f.write(reinterpret_cast<const char*>(v.data()), static_cast<std::streamsize>(n * sizeof(T)));
}
template <class T>
void rd(std::ifstream& f, std::vector<T>& v) {
  std::uint64_t n = 0;
  f.read(reinterpret_cast<char*>(&n), sizeof n);
  v.resize(n);
  f.read(reinterpret_cast<char*>(v.data()), static_cast<std::streamsize>(n * sizeof(T)));
}

int gen(int argc, char** argv) {
  const std::string out = argv[2], route = argv[3];
  const int user = std::atoi(argv[4]);
  const std::string profile = argv[5];
  const std::uint64_t seed = argc > 6 ? std::strtoull(argv[6], nullptr, 10) : test::realistic_seed(route, user);
  auto realism = profile.ends_with(".json") ? sim::load_realism(profile) : sim::realism_profile(profile);
  if (!realism) {
    std::fprintf(stderr, "%s\n", realism.error().message.c_str());
    return 2;
  }
  auto rt = sim::builtin_route(route);
  auto rec = app::simulate_recording(*rt, user, seed, *realism, 0.0);
  if (!rec) {
    std::fprintf(stderr, "%s\n", rec.error().c_str());
    return 2;
  }
  std::vector<Rec> recs;
  auto src = app::mtb_source("foot", rec->foot_mtb);
  (void)src.read([&](const nav::ImuSample& s) {
    Rec r{};
    r.t_ns = s.t_ns;
    r.walk_ns = app::walk_time_ns(s.t_ns, rec->foot_clock_offset_ns, rec->foot_clock_drift_ppm);
    for (int i = 0; i < 3; ++i) {
      r.acc[i] = s.acc_mps2[i];
      r.gyr[i] = s.gyr_radps[i];
    }
    r.has_mag = s.mag_b.has_value();
    for (int i = 0; i < 3; ++i) r.mag[i] = s.mag_b ? (*s.mag_b)[i] : 0.0;
    r.acc_clip = s.acc_clipped;
    r.gyr_clip = s.gyr_clipped;
    const auto tr = rec->foot_truth->at(std::clamp<std::int64_t>(r.walk_ns, 0, rec->foot_truth->duration_ns()));
    r.q_true[0] = tr.q_nb.w();
    r.q_true[1] = tr.q_nb.x();
    r.q_true[2] = tr.q_nb.y();
    r.q_true[3] = tr.q_nb.z();
    r.v_true = tr.v_n.norm();
    r.w_true = tr.w_b.norm();
    recs.push_back(r);
    return true;
  });
  std::vector<TS> ts;
  for (const auto& s : rec->strides) {
    ts.push_back(TS{s.end_ns, s.toe_off_ns, s.heel_strike_ns, s.length_m, s.heading_deg, s.height_change_m, static_cast<int>(s.kind)});
  }
  std::ofstream f(out, std::ios::binary);
  wr(f, recs);
  wr(f, ts);
  std::vector<double> meta{rec->true_distance_m};
  wr(f, meta);
  std::printf("%zu samples, %zu strides, %.2f m\n", recs.size(), ts.size(), rec->true_distance_m);
  return 0;
}

double yaw_diff_deg(const Eigen::Quaterniond& a, const Eigen::Quaterniond& b) {
  const Eigen::Quaterniond d = a * b.conjugate();
  return 2.0 * std::atan2(d.z(), d.w()) * 180.0 / M_PI;
}
double wrap(double a) { return std::remainder(a, 360.0); }

int run(int argc, char** argv) {
  std::ifstream f(argv[2], std::ios::binary);
  std::vector<Rec> recs;
  std::vector<TS> ts;
  std::vector<double> meta;
  rd(f, recs);
  rd(f, ts);
  rd(f, meta);
  double jump = 3.0, tr0 = -1, tr1 = -1;
  bool list = false, no_mag = false;
  for (int i = 3; i < argc; ++i) {
    if (std::strcmp(argv[i], "--jumps") == 0 && i + 1 < argc) jump = std::atof(argv[++i]);
    if (std::strcmp(argv[i], "--list") == 0) list = true;
    if (std::strcmp(argv[i], "--no-mag") == 0) no_mag = true;
    if (std::strcmp(argv[i], "--trace") == 0 && i + 2 < argc) {
      tr0 = std::atof(argv[i + 1]);
      tr1 = std::atof(argv[i + 2]);
      i += 2;
    }
  }
  {
    // Field heading in n (true attitude) per true stance (the last 0.1 s before toe off), consecutive differences.
    std::vector<std::int64_t> tw;
    for (const Rec& r : recs) tw.push_back(r.walk_ns);
    std::vector<double> h, mags;
    for (const auto& t : ts) {
      Eigen::Vector3d m = Eigen::Vector3d::Zero();
      int n = 0;
      for (auto it = std::lower_bound(tw.begin(), tw.end(), t.toe_off_ns - 100'000'000); it != tw.end() && *it < t.toe_off_ns; ++it) {
        const Rec& r = recs[static_cast<std::size_t>(it - tw.begin())];
        if (!r.has_mag) continue;
        const Eigen::Quaterniond qt(r.q_true[0], r.q_true[1], r.q_true[2], r.q_true[3]);
        m += qt * Eigen::Vector3d(r.mag[0], r.mag[1], r.mag[2]);
        ++n;
      }
      if (n == 0) continue;
      m /= n;
      h.push_back(std::atan2(m.y(), m.x()) * 180 / M_PI);
      mags.push_back(m.norm());
    }
    double s2 = 0, mx = 0, s2a = 0;
    for (std::size_t i = 1; i < h.size(); ++i) {
      const double d = wrap(h[i] - h[i - 1]);
      s2 += d * d;
      mx = std::max(mx, std::abs(d));
      s2a += h[i] * h[i];
    }
    if (h.size() > 1) std::printf("field heading (true attitude) stance to stance: rms %.2f max %.2f deg over %zu; field heading rms %.2f\n", std::sqrt(s2 / static_cast<double>(h.size() - 1)), mx, h.size(), std::sqrt(s2a / static_cast<double>(h.size())));
  }
  {
    int nb = 0, still_both = 0, still_short = 0, ngap = 0, gap_still = 0;
    for (std::size_t i = 1; i < recs.size(); ++i) {
      const std::int64_t d = recs[i].t_ns - recs[i - 1].t_ns;
      const bool still = recs[i].v_true < 0.02 && recs[i - 1].v_true < 0.02;
      if (d > 100'000'000) {
        ++nb;
        still_both += still;
        still_short += still && d < 200'000'000;
      } else if (d > 25'000'000) {
        ++ngap;
        gap_still += still;
      }
    }
    std::printf("breaks %d: still before and after %d (of which < 0.2 s: %d); gaps %d, still both sides %d\n", nb, still_both, still_short, ngap, gap_still);
  }
  nav::foot::FootInsOptions o;
  o.output.per_sample_state = true;
  auto ins = nav::foot::FootIns::create(o);
  std::vector<nav::foot::FootEvent> ev;
  for (const Rec& r : recs) {
    nav::ImuSample s;
    s.t_ns = r.t_ns;
    s.acc_mps2 = Eigen::Vector3d(r.acc[0], r.acc[1], r.acc[2]);
    s.gyr_radps = Eigen::Vector3d(r.gyr[0], r.gyr[1], r.gyr[2]);
    s.acc_clipped = r.acc_clip;
    s.gyr_clipped = r.gyr_clip;
    if (r.has_mag && !no_mag) s.mag_b = Eigen::Vector3d(r.mag[0], r.mag[1], r.mag[2]);
    if (auto x = ins->push(s); !x) std::fprintf(stderr, "push: %s\n", x.error().message.c_str());
  }
  (void)ins->finish();
  ins->take_events(ev);
  // Index of recs by device time.
  std::vector<std::int64_t> tdev;
  for (const Rec& r : recs) tdev.push_back(r.t_ns);
  auto rec_at = [&](std::int64_t t) -> const Rec& {
    auto it = std::lower_bound(tdev.begin(), tdev.end(), t);
    if (it == tdev.end()) --it;
    return recs[static_cast<std::size_t>(it - tdev.begin())];
  };
  // e_psi per state
  std::vector<std::int64_t> st_t;
  std::vector<double> st_e;
  std::vector<std::uint32_t> st_flags;
  std::vector<char> st_stance;
  double ref = NAN;
  std::vector<nav::foot::Stride> strides;
  int gaps = 0, brks = 0;
  for (const auto& e : ev) {
    if (const auto* s = std::get_if<nav::foot::FootState>(&e)) {
      const Rec& r = rec_at(s->t_ns);
      const Eigen::Quaterniond qt(r.q_true[0], r.q_true[1], r.q_true[2], r.q_true[3]);
      const double d = yaw_diff_deg(s->q_nb, qt);
      if (std::isnan(ref) && r.walk_ns >= 2'000'000'000) ref = d;
      st_t.push_back(s->t_ns);
      st_e.push_back(std::isnan(ref) ? 0.0 : wrap(d - ref));
      st_flags.push_back(s->flags);
      st_stance.push_back(s->stance);
      const double wt = static_cast<double>(r.walk_ns) * 1e-9;
      if (wt >= tr0 && wt <= tr1) {
        const Eigen::Matrix3d re = s->q_nb.toRotationMatrix(), rt = qt.toRotationMatrix();
        std::printf("    %9.3f dev %9.3f %c fl %2u e %+7.2f |w| %6.1f true|w| %6.1f true|v| %5.2f est|v| %5.2f yaw_x est %+7.1f true %+7.1f pitch est %+6.1f true %+6.1f\n", wt,
                    static_cast<double>(s->t_ns) * 1e-9, s->stance ? 'S' : '.', s->flags, st_e.back(),
                    Eigen::Vector3d(r.gyr[0], r.gyr[1], r.gyr[2]).norm() * 180 / M_PI, r.w_true * 180 / M_PI, r.v_true, s->v_n.norm(),
                    std::atan2(re(1, 0), re(0, 0)) * 180 / M_PI, std::atan2(rt(1, 0), rt(0, 0)) * 180 / M_PI,
                    std::asin(-re(2, 0)) * 180 / M_PI, std::asin(-rt(2, 0)) * 180 / M_PI);
      }
    } else if (const auto* sd = std::get_if<nav::foot::Stride>(&e)) {
      strides.push_back(*sd);
    } else if (const auto* d = std::get_if<nav::foot::DataEvent>(&e)) {
      (d->kind == nav::foot::DataEvent::Kind::gap ? gaps : brks)++;
    }
  }
  const auto& sum = ins->summary();
  std::printf("strides %d (invalid %d) of %zu true; distance %.2f of %.2f m (%+.2f %%); gaps %d breaks %d; clipped acc %llu gyr %llu; relevels %d mag %d\n",
              sum.strides, sum.invalid_strides, ts.size(), sum.distance_m, meta[0], 100.0 * (sum.distance_m / meta[0] - 1.0), gaps, brks,
              static_cast<unsigned long long>(sum.acc_clipped), static_cast<unsigned long long>(sum.gyr_clipped), sum.relevels, sum.magnetic_headings);
  auto e_at = [&](std::int64_t t) {
    auto it = std::upper_bound(st_t.begin(), st_t.end(), t);
    if (it == st_t.begin()) return 0.0;
    return st_e[static_cast<std::size_t>(it - st_t.begin()) - 1];
  };
  // Per detected stride: e_psi change from its start to its end; what happened in it.
  double prev = 0.0, maxabs = 0.0;
  int njump = 0;
  double jump_total = 0.0, drift_total = 0.0;
  for (const auto& s : strides) {
    const double e1 = e_at(s.end_ns + 300'000'000);
    const double de = wrap(e1 - prev);
    maxabs = std::max(maxabs, std::abs(e1));
    // samples of the swing
    double wmax = 0.0, amax = 0.0;
    int clip_a = 0, clip_g = 0, ngap = 0, lost = 0;
    std::int64_t last = -1;
    double tmin_swing_w = 1e9;
    for (auto it = std::lower_bound(tdev.begin(), tdev.end(), s.start_ns); it != tdev.end() && *it <= s.end_ns + 300'000'000; ++it) {
      const Rec& r = recs[static_cast<std::size_t>(it - tdev.begin())];
      wmax = std::max(wmax, Eigen::Vector3d(r.gyr[0], r.gyr[1], r.gyr[2]).norm());
      amax = std::max(amax, Eigen::Vector3d(r.acc[0], r.acc[1], r.acc[2]).norm());
      clip_a += r.acc_clip;
      clip_g += r.gyr_clip;
      if (last >= 0 && r.t_ns - last > 15'000'000) {
        ++ngap;
        lost += static_cast<int>(std::lround(static_cast<double>(r.t_ns - last) / 1e7)) - 1;
      }
      last = r.t_ns;
      (void)tmin_swing_w;
    }
    const bool j = std::abs(de) > jump;
    if (j) {
      ++njump;
      jump_total += de;
    } else {
      drift_total += de;
    }
    if (j || list) {
      std::printf("  stride %4d %8.2f–%8.2f s (walk %8.2f) len %.3f dz %+.2f: e_psi %+7.2f (Δ %+7.2f); max|ω| %4.0f °/s max|f| %5.1f g; clip a %d g %d; gaps %d (%d lost) flags %u%s\n",
                  s.index, static_cast<double>(s.start_ns) * 1e-9, static_cast<double>(s.end_ns) * 1e-9, static_cast<double>(rec_at(s.end_ns).walk_ns) * 1e-9, s.length_m, s.height_change_m, e1, de,
                  wmax * 180 / M_PI, amax / 9.81, clip_a, clip_g, ngap, lost, s.flags, s.valid ? "" : " INVALID");
    }
    prev = e1;
  }
  {
    // Distance per category against the matched true strides (nearest end within 0.3 s).
    double d_det[3] = {0, 0, 0}, d_true[3] = {0, 0, 0};
    int n[3] = {0, 0, 0}, unmatched = 0;
    std::vector<std::int64_t> tend;
    for (const auto& t : ts) tend.push_back(t.end_ns);
    for (const auto& s : strides) {
      const std::int64_t w = rec_at(s.end_ns).walk_ns;
      auto it = std::lower_bound(tend.begin(), tend.end(), w);
      std::size_t best = ts.size();
      std::int64_t bd = 300'000'000;
      for (auto jt = it == tend.begin() ? it : it - 1; jt != tend.end() && jt <= it; ++jt) {
        if (std::llabs(*jt - w) < bd) {
          bd = std::llabs(*jt - w);
          best = static_cast<std::size_t>(jt - tend.begin());
        }
      }
      const int c = !s.valid ? 2 : (s.flags & 4u) ? 1 : 0;
      const double len = s.valid ? s.length_m : (std::isnan(s.bridged_length_m) ? 0.0 : s.bridged_length_m);
      if (best == ts.size()) {
        ++unmatched;
        d_det[c] += len;
        continue;
      }
      d_det[c] += len;
      d_true[c] += ts[best].length_m;
      ++n[c];
    }
    const char* names[3] = {"valid", "valid+gap", "invalid(bridged)"};
    for (int c = 0; c < 3; ++c) {
      std::printf("  %-17s %4d strides: %8.2f m vs true %8.2f m (%+.2f m)\n", names[c], n[c], d_det[c], d_true[c], d_det[c] - d_true[c]);
    }
    std::printf("  unmatched %d\n", unmatched);
  }
  std::printf("e_psi end %+.2f max %.2f; %d strides with |Δ| > %.1f° sum %+.2f°, the rest sum %+.2f°\n", prev, maxabs, njump, jump,
              jump_total, drift_total);
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc >= 6 && std::strcmp(argv[1], "gen") == 0) return gen(argc, argv);
  if (argc >= 3 && std::strcmp(argv[1], "run") == 0) return run(argc, argv);
  std::fprintf(stderr, "usage: diag_foot gen OUT.bin ROUTE USER PROFILE [SEED] | run IN.bin [--jumps DEG] [--list]\n");
  return 2;
}
