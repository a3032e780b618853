#include "analysis/sim_truth_strides.hpp"

#include <cmath>
#include <cstddef>
#include <vector>

#include "analysis/sim_walk_time.hpp"

namespace stepcal::app {

namespace ev = nav::eval;

namespace {

// Beyond this heading change from the previous stride a true stride counts as a turn (the
// matcher reports turns apart).
constexpr double kTurnDeg = 30.0;
// A foot INS stride that climbs or drops more than this is a stair stride (a riser is
// 0.15–0.19 m; level strides stay within a few centimetres).
constexpr double kFootStairM = 0.1;

ev::StrideClass class_of(sim::StrideKind k) {
  if (k == sim::StrideKind::stairs_up) return ev::StrideClass::stairs_up;
  if (k == sim::StrideKind::stairs_down) return ev::StrideClass::stairs_down;
  return ev::StrideClass::level;
}

ev::StrideClass class_of(nav::pocket::Activity a) {
  if (a == nav::pocket::Activity::stairs_up) return ev::StrideClass::stairs_up;
  if (a == nav::pocket::Activity::stairs_down) return ev::StrideClass::stairs_down;
  return ev::StrideClass::level;
}

ev::StrideClass foot_class_of(double height_change_m) {
  if (height_change_m > kFootStairM) return ev::StrideClass::stairs_up;
  if (height_change_m < -kFootStairM) return ev::StrideClass::stairs_down;
  return ev::StrideClass::level;
}

// The true strides, timed at the thigh's flexion peak (what a gait cycle reports) or at
// the start of the stance they arrive in (what a foot INS stride reports).
std::vector<ev::ReferenceStride> references(const std::vector<sim::TrueStride>& strides, bool at_stance) {
  std::vector<ev::ReferenceStride> out;
  for (std::size_t i = 0; i < strides.size(); ++i) {
    const sim::TrueStride& s = strides[i];
    ev::ReferenceStride r;
    r.t_ns = at_stance ? s.end_ns : s.thigh_max_ns;
    r.cls = class_of(s.kind);
    if (s.kind == sim::StrideKind::start) {
      r.role = ev::StrideRole::start;
    } else if (s.kind == sim::StrideKind::stop) {
      r.role = ev::StrideRole::stop;
    } else if (i > 0 && std::abs(std::remainder(s.heading_deg - strides[i - 1].heading_deg, 360.0)) > kTurnDeg) {
      r.role = ev::StrideRole::turn;
    }
    out.push_back(r);
  }
  return out;
}

}  // namespace

SimStrideMatches match_true_strides(const SimRecording& rec, const PocketRun& run) {
  std::vector<ev::DetectedStride> cycles;
  for (const auto& c : run.walk.cycles) {
    cycles.push_back({walk_time_ns(c.t_max_ns, rec.pocket_clock_offset_ns, rec.pocket_clock_drift_ppm),
                      class_of(c.activity)});
  }
  std::vector<ev::DetectedStride> steps;
  for (const auto& s : run.walk.strides) {
    steps.push_back({walk_time_ns(s.end_ns, rec.foot_clock_offset_ns, rec.foot_clock_drift_ppm),
                     foot_class_of(s.height_change_m)});
  }
  SimStrideMatches out;
  out.pocket = ev::match_strides(references(rec.strides, false), cycles);
  out.foot = ev::match_strides(references(rec.strides, true), steps);
  return out;
}

}  // namespace stepcal::app
