// Piston friction, thesis Eq 3.48, with the optional smoothing of Eq 4.47-4.48.
//
//   F_f = F_v v + sgn(v) (F_c + (F_s - F_c) exp(-|v / C_s|)),
// with separate coefficients for upward (v > 0) and downward motion. With a
// smoothing gain gamma > 0 [s/m], sgn(v) ~ (2/pi) atan(gamma v) and
// |v| ~ (2 v/pi) atan(gamma v); gamma = 0 keeps the exact, discontinuous law.

#ifndef ROADSIM_HYDRAULICS_PLUGIN_FRICTION_H_
#define ROADSIM_HYDRAULICS_PLUGIN_FRICTION_H_

#include <cmath>

namespace roadsim::hydraulics {

struct FrictionSide {
  double viscous;           // F_v [N s/m]
  double coulomb;           // F_c [N]
  double static_;           // F_s [N]
  double stribeck_velocity; // C_s [m/s]
};

struct Friction {
  FrictionSide up, down;
  double smoothing;  // gamma [s/m]; 0: exact sign

  // Friction force [N] opposing a piston velocity v [m/s].
  double Force(double v) const {
    const FrictionSide& c = v >= 0 ? up : down;
    double sgn, absv;
    if (smoothing > 0) {
      const double at = (2.0 / M_PI) * std::atan(smoothing * v);
      sgn = at;
      absv = v * at;
    } else {
      sgn = v > 0 ? 1.0 : (v < 0 ? -1.0 : 0.0);
      absv = std::fabs(v);
    }
    const double stribeck = c.stribeck_velocity > 0
                                ? (c.static_ - c.coulomb) * std::exp(-absv / c.stribeck_velocity)
                                : 0.0;
    return c.viscous * v + sgn * (c.coulomb + stribeck);
  }
};

}  // namespace roadsim::hydraulics

#endif  // ROADSIM_HYDRAULICS_PLUGIN_FRICTION_H_
