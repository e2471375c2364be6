// Four-way servovalve: spool dynamics (Eq 3.44) and the four port flows (Eq 3.39-3.40).

#ifndef ROADSIM_HYDRAULICS_PLUGIN_SERVOVALVE_H_
#define ROADSIM_HYDRAULICS_PLUGIN_SERVOVALVE_H_

namespace roadsim::hydraulics {

// Orifice coefficients K_v,i [m^2/(s sqrt(Pa))] and laps u_i [m] (negative: overlap).
struct ValveOrifices {
  double kv[4];
  double lap[4];
  double transition_pressure;  // dp_t of the laminar region [Pa]
};

// The four land flows of Eq 3.39-3.40 at spool position x_v [m] and the given pressures
// [Pa]: orifice k passes w[k] * r[k] with opening-weighted coefficient w[k] = K_v,k sg(.)
// and regularised root r[k] of its pressure drop, whose slope is dr[k]. Orifice 1 feeds
// the bottom chamber from supply, 2 drains it to return, 3 drains the top chamber, 4
// feeds it from supply.
struct OrificeFlows {
  double w[4], r[4], dr[4];
  double q_b() const { return w[0] * r[0] - w[1] * r[1]; }  // into the bottom chamber
  double q_t() const { return w[2] * r[2] - w[3] * r[3]; }  // out of the top chamber
  double q_s() const { return w[0] * r[0] + w[3] * r[3]; }  // drawn from the supply port
  double q_r() const { return w[1] * r[1] + w[2] * r[2]; }  // delivered to the return port
};

// The opening-weighted coefficients w[k] = K_v,k sg(.) of the four lands at x_v [m].
void OrificeWeights(const ValveOrifices& v, double x_v, double w[4]);

OrificeFlows ComputeOrificeFlows(const ValveOrifices& v, double x_v, double p_b, double p_t,
                                 double p_s, double p_r);

// The same flows for the lands' weights w already taken from OrificeWeights at x_v.
OrificeFlows ComputeOrificeFlows(const ValveOrifices& v, const double w[4], double p_b, double p_t,
                                 double p_s, double p_r);

// Exact zero-order-hold discretisation of the second-order spool model of Eq 3.44,
//   x_v'' = w^2 (G_v i - x_v) - 2 zeta w x_v',
// over one interval h: [x_v, v_v](t+h) = phi [x_v, v_v](t) + gamma * (G_v i).
struct SpoolStep {
  double phi[4] = {0, 0, 0, 0};  // row-major 2x2
  double gamma[2] = {0, 0};
};

SpoolStep DiscretiseSpool(double omega, double zeta, double h);

}  // namespace roadsim::hydraulics

#endif  // ROADSIM_HYDRAULICS_PLUGIN_SERVOVALVE_H_
