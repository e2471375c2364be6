// Cylinder chambers: position-dependent volumes and pressure rates (Eq 3.36-3.38).

#ifndef ROADSIM_HYDRAULICS_PLUGIN_CHAMBER_H_
#define ROADSIM_HYDRAULICS_PLUGIN_CHAMBER_H_

#include <cmath>

namespace roadsim::hydraulics {

struct Chambers {
  double area_b, area_t;          // A_b, A_t [m^2]
  double volume_b, volume_t;      // V_b, V_t at x_p = 0, lines included [m^3]
  double bulk_modulus;            // beta_e [Pa]
  double leak_internal;           // C_L [m^3/(s Pa)], Eq 3.38
  double leak_external_b;         // external leakage to tank [m^3/(s Pa)]
  double leak_external_t;
  double half_stroke;             // volumes are evaluated with x_p clamped to +-half_stroke

  // Chamber volumes [m^3] at piston position x [m].
  void Volumes(double x, double* v_b, double* v_t) const {
    const double xc = std::fmin(half_stroke, std::fmax(-half_stroke, x));
    *v_b = volume_b + area_b * xc;
    *v_t = volume_t - area_t * xc;
  }
};

// Rates dp_b/dt, dp_t/dt [Pa/s] of Eq 3.36-3.37 and their Jacobian with respect to
// (p_b, p_t), given the port flows q_b, q_t with their pressure slopes.
struct PressureRates {
  double dpb, dpt;
  double j[4];  // row-major d(dpb, dpt)/d(pb, pt)
};

inline PressureRates ComputePressureRates(const Chambers& c, double x, double v, double p_b,
                                          double p_t, double q_b, double dqb_dpb, double q_t,
                                          double dqt_dpt) {
  double v_b, v_t;
  c.Volumes(x, &v_b, &v_t);
  const double kb = c.bulk_modulus / v_b;
  const double kt = c.bulk_modulus / v_t;
  const double q_i = c.leak_internal * (p_t - p_b);
  PressureRates r;
  r.dpb = kb * (q_b - c.area_b * v + q_i - c.leak_external_b * p_b);
  r.dpt = kt * (-q_t + c.area_t * v - q_i - c.leak_external_t * p_t);
  r.j[0] = kb * (dqb_dpb - c.leak_internal - c.leak_external_b);
  r.j[1] = kb * c.leak_internal;
  r.j[2] = kt * c.leak_internal;
  r.j[3] = kt * (-dqt_dpt - c.leak_internal - c.leak_external_t);
  return r;
}

}  // namespace roadsim::hydraulics

#endif  // ROADSIM_HYDRAULICS_PLUGIN_CHAMBER_H_
