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

// Flows into the bottom chamber (q_b) and out of the top chamber (q_t) [m^3/s] with
// their partial derivatives with respect to the chamber pressures.
struct PortFlows {
  double q_b, q_t;
  double dqb_dpb, dqt_dpt;
};

// Eq 3.39-3.40 for spool position x_v [m] and pressures [Pa].
PortFlows ComputePortFlows(const ValveOrifices& v, double x_v, double p_b, double p_t,
                           double p_s, double p_r);

// Exact zero-order-hold discretisation of the second-order spool model of Eq 3.44,
//   x_v'' = w^2 (G_v i - x_v) - 2 zeta w x_v',
// over one interval h: [x_v, v_v](t+h) = phi [x_v, v_v](t) + gamma * (G_v i).
struct SpoolStep {
  double phi[4];    // row-major 2x2
  double gamma[2];
};

SpoolStep DiscretiseSpool(double omega, double zeta, double h);

}  // namespace roadsim::hydraulics

#endif  // ROADSIM_HYDRAULICS_PLUGIN_SERVOVALVE_H_
