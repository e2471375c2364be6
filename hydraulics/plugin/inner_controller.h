// The inner position loop of a servo-actuator, run natively inside roadsim.servoactuator.
//
// With the attribute controller = nlc | nlc_valve | pid_dp the actuator's ctrl is no longer
// the valve current but a residual current [A] added to the loop's output, and the plugin
// computes the valve current every hydraulic substep from the states at its start:
//
//   nlc        Near IO linearizing position control, Eq 4.37 (controllers/nlc.py
//              NLCPosition): i = m_p / g_F (x_d''' - k3 e'' - k2 e' - k1 e
//              - (f_F - dF_f/dt - dF_L/dt) / m_p), f_F, g_F of Eq 4.7-4.8 in the chamber
//              form, the g_F branch by the sign of the previous sample's current, |g_F|
//              kept above g_floor times its mid-stroke, zero-load value.
//   nlc_valve  the NLC through the second-order spool (ValveAwareNLC): the static-valve
//              demand x_v* = G_v i_nlc is followed by inverting Eq 3.44 with the measured
//              spool position and velocity.
//   pid_dp     PID + delta-p, Eq D.19 (PIDDeltaP): i = K_p e + K_I int e + K_D e' - K_dp p_L.
//
// The loop samples at controller_rate (a whole number of substeps per sample) on the grid
// t0 + k / rate (t0: the first step) and holds its current between samples; the applied current is the held one plus ctrl,
// saturated at +-i_max. The Python controllers in controllers/ are the reference of these
// laws (tests/test_inner_controller.py compares the two sample by sample).
//
// Inputs, from mjData.userdata at controller_reference (5 numbers per actuator):
//   [0] t_ref [s], [1..4] x_d, x_d', x_d'', x_d''' at t_ref [m, m/s, m/s^2, m/s^3];
//   between updates the reference is the cubic x_d(t_ref + tau) = sum x_d^(k) tau^k / k!.
// Measurements: piston position and velocity on the piston's path over the MuJoCo step and
// its acceleration (this step's qacc), chamber pressures and spool states at the substep's
// start, and the load-force rate dF_L/dt = k_L (v_p - v_z,site) of a spring of stiffness
// controller_load_stiffness to controller_load_site (a tire, Eq 5.2, the site's velocity
// the step start's; without a site, to the ground: k_L v_p).
//
// Plugin state of the loop: after the actuator's own states, laid out by
// ROADSIM_LOOP_STATES in servo_actuator_schema.h.

#ifndef ROADSIM_HYDRAULICS_PLUGIN_INNER_CONTROLLER_H_
#define ROADSIM_HYDRAULICS_PLUGIN_INNER_CONTROLLER_H_

#include <optional>
#include <string>

#include <mujoco/mujoco.h>

#include "attribute_reader.h"
#include "friction.h"
#include "servo_actuator_schema.h"

namespace roadsim::hydraulics {

inline constexpr int kReferenceSize = 5;

enum class LoopKind { kNone, kNLC, kNLCValve, kPIDDeltaP };

// The controller's nominal actuator model (the plant's attributes unless overridden by
// the nominal_* attributes, for mismatch studies).
struct NominalModel {
  double area_bottom, area_top, volume_bottom, volume_top;  // [m^2], [m^3] at mid-stroke
  double bulk_modulus;                        // beta_e [Pa]
  double leakage_internal;                       // C_L [m^3/(s Pa)]
  double cv;                                  // C_v [m^3/(s A sqrt(Pa))], Eq 4.4
  double supply_pressure, return_pressure;    // [Pa]
  Friction friction;                          // the estimate's friction law
  double friction_scale;                      // multiplies the estimate
  double valve_gain, valve_omega, valve_damping;  // G_v [m/A], [rad/s], [-]
};

// What the loop reads at a sample, SI.
struct LoopMeasurement {
  double x, v, a;     // piston position, velocity, acceleration
  double p_b, p_t;    // chamber pressures
  double x_v, v_v;    // spool position and velocity
  double load_rate;   // dF_L/dt [N/s]
};

struct LoopConfig {
  LoopKind kind = LoopKind::kNone;
  double rate = 0;             // sample rate [Hz]
  double gains[4] = {0};       // nlc: k1, k2, k3 [1/s^3, 1/s^2, 1/s]; pid_dp: K_p, K_I, K_D, K_dp
  double mass = 0;             // m_p [kg] (nlc)
  double g_floor = 1e-3;       // |g_F| guard, fraction of the mid-stroke value (nlc)
  double spool_bandwidth = 0;  // w_s [rad/s] (nlc_valve)
  int reference = -1;          // userdata address of the reference block
  int load_site = -1;          // site id, or -1: the spring ends at the ground
  double load_stiffness = 0;   // k_L [N/m]
  NominalModel nominal;

  // Reads the controller_* and nominal_* attributes; the plant's values fill the nominal
  // model, and the rate defaults to the hydraulic rate substeps / timestep. On a bad value
  // r records the message.
  static LoopConfig FromModel(const mjModel* m, const NominalModel& plant, int substeps,
                              AttributeReader<schema::ServoAttr>* r);
};

class InnerLoop {
 public:
  explicit InnerLoop(const LoopConfig& config);

  void Reset(mjtNum* state) const;
  // The reference (x_d, x_d', x_d'', x_d''') at time t from userdata; false if any is
  // NaN or inf (then r is not to be used).
  bool Reference(const mjData* d, double t, double r[4]) const;
  // dF_L/dt from the load site's vertical velocity (state of the last mj_forward stages).
  double LoadRate(const mjModel* m, const mjData* d, double v) const;
  // Valve current [A] applied over the step starting at time t, with residual [A]
  // (already finite); updates the loop's states.
  double Step(double t, const LoopMeasurement& y, const double r[4], double residual,
              double current_max, double current_offset, mjtNum* state) const;

  const LoopConfig& config() const { return config_; }

 private:
  double Law(const LoopMeasurement& y, const double r[4], mjtNum* state) const;
  double NLC(const LoopMeasurement& y, const double r[4], double sign) const;
  // f_F [N/s] and g_F [N/(s A)] of Eq 4.7-4.8 for current sign `sign`.
  void ForceRates(const LoopMeasurement& y, double sign, double* f, double* g) const;
  double FrictionSlope(double v) const;

  LoopConfig config_;
  double period_;
  double g_min_;
};

}  // namespace roadsim::hydraulics

#endif  // ROADSIM_HYDRAULICS_PLUGIN_INNER_CONTROLLER_H_
