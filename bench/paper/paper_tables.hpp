#pragma once
// The paper's published figures that docs/results.md sets beside ours (Bousdar Ahmed,
// Munoz Diaz, García Domínguez, Sensors 2020; ../shared/paper/): Table 2 (optimal
// parameters of its four users) and Table 3 (4 users, 3 h 20 min, 295 points).
#include "stepcal/nav/calibration/modes.hpp"

namespace stepcal::bench::paper {

struct Table2Row {
  double slope_m_per_deg, offset_m;
};
inline constexpr Table2Row kTable2[4] = {{0.0288, 0.1}, {0.0523, -0.7}, {0.0450, -0.5}, {0.0437, -0.6}};

struct Table3Row {
  nav::calibration::Mode mode;
  double e_d_mean_m, e_d_std_m, e_d_q3_m;
  double e_psi_mean_deg, e_psi_std_deg;
  double e_h_mean, e_h_std;  // m/m
};
inline constexpr Table3Row kTable3[5] = {
    {nav::calibration::Mode::universal, 12.6, 8.3, 14.9, 57.5, 49.6, 0.6, 1.4},
    {nav::calibration::Mode::manual, 3.4, 7.7, 2.3, 61.1, 48.6, 0.6, 1.4},
    {nav::calibration::Mode::offset, 5.0, 8.4, 4.7, 57.0, 49.4, 0.6, 1.4},
    {nav::calibration::Mode::full, 4.0, 7.3, 2.8, 57.7, 50.7, 0.6, 1.4},
    {nav::calibration::Mode::hybrid, 4.7, 8.2, 3.1, 57.7, 50.7, 0.6, 1.4},
};

}  // namespace stepcal::bench::paper
