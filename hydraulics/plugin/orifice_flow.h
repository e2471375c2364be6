// Turbulent orifice flow with a laminar transition region (thesis Eq 3.39-3.43).
//
// A sharp-edged orifice passes q = K * opening * sgn(dp) * sqrt(|dp|). The square
// root has an infinite slope at dp = 0, which makes the chamber-pressure equations
// non-Lipschitz. Below |dp| < dp_t the root is replaced by the odd cubic
//   r(dp) = dp / (4 sqrt(dp_t)) * (5 - (dp / dp_t)^2),
// the unique odd cubic that matches sqrt(dp) and its slope at dp = dp_t (C1 join).
// Its slope at zero, 5 / (4 sqrt(dp_t)), is the laminar conductance of the nearly
// closed orifice.

#ifndef ROADSIM_HYDRAULICS_PLUGIN_ORIFICE_FLOW_H_
#define ROADSIM_HYDRAULICS_PLUGIN_ORIFICE_FLOW_H_

#include <cmath>

namespace roadsim::hydraulics {

// Regularised signed square root of a pressure drop dp [Pa]; writes d/d(dp) to *slope.
inline double SignedRoot(double dp, double dp_t, double* slope) {
  const double a = std::fabs(dp);
  if (a >= dp_t) {
    const double r = std::sqrt(a);
    *slope = 0.5 / r;
    return dp >= 0 ? r : -r;
  }
  const double s = 1.0 / std::sqrt(dp_t);
  const double x2 = (dp / dp_t) * (dp / dp_t);
  *slope = 1.25 * s * (1.0 - 0.6 * x2);  // d/d(dp) of dp*s*(5 - x2)/4
  return 0.25 * dp * s * (5.0 - x2);
}

// sg(x) of Eq 3.41: the open width of a land, zero when the land covers the port.
inline double Sg(double x) { return x > 0 ? x : 0.0; }

}  // namespace roadsim::hydraulics

#endif  // ROADSIM_HYDRAULICS_PLUGIN_ORIFICE_FLOW_H_
