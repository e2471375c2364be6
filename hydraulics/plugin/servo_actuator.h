// roadsim.servoactuator: an electrohydraulic servo-actuator as a MuJoCo actuator plugin.
//
// One instance drives one actuator (a slide joint, or any single-output transmission).
// ctrl is the servovalve current i_v [A]. Every substep the plugin writes the piston
// force F = A_b p_b - A_t p_t (Eq 3.45) - F_f(v) (Eq 3.48) + F_stop(x, v) to
// actuator_force, and after MuJoCo's time integration (advance) it integrates the
// spool and chamber-pressure states over the step with the new piston velocity.
//
// Plugin state layout (mjData.plugin_state + plugin_stateadr[instance]):
//   [0] p_b   bottom-chamber pressure [Pa]
//   [1] p_t   top-chamber pressure [Pa]
//   [2] x_v   spool position [m] (static valve: G_v * (i - i_off))
//   [3] v_v   spool velocity [m/s] (static valve: 0)
//   [4] fault flags since reset, a bitmask stored as a double (kFault* below)
// With lines = close_coupled or full (line_modes.h) these follow:
//   [5] p_S, [6] p_R   pressures at the valve's supply and return ports [Pa]
//   [7] V_gas,S, [8] V_gas,R   accumulator gas volumes [m^3]
//   [9] V_pump   oil delivered by the pump since reset [m^3]
//   [10] V_tank  oil returned to the tank since reset [m^3]
//   [11 ...]     modal states of the supply side, then of the return side
//                (SECTION I modes, SECTION II modes if full, accumulator branch)
// With controller = nlc, nlc_valve or pid_dp the inner loop's kControllerStateSize states
// close the layout (inner_controller.h) and ctrl is a residual current added to the loop's.
//
// Sensor (<sensor><plugin instance=.../>), 11 values:
//   p_b, p_t [Pa], x_v [m], v_v [m/s], p_S, p_R at the valve [Pa],
//   q_b (into bottom), q_t (out of top) [m^3/s], F_p = A_b p_b - A_t p_t [N], F_f [N],
//   i_v [A], the valve current (saturated; with an inner loop, the one of the last step).
//
// Config attributes are SI; see Config::FromModel for names, defaults and ranges.

#ifndef ROADSIM_HYDRAULICS_PLUGIN_SERVO_ACTUATOR_H_
#define ROADSIM_HYDRAULICS_PLUGIN_SERVO_ACTUATOR_H_

#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <mujoco/mujoco.h>

#include "chamber.h"
#include "friction.h"
#include "inner_controller.h"
#include "line_modes.h"
#include "servovalve.h"
#include "source.h"

namespace roadsim::hydraulics {

inline constexpr int kStateSize = 5;       // without lines
inline constexpr int kLineStateOffset = 11;  // first modal line state
inline constexpr int kMaxLineModes = 20;     // modes per hose section
inline constexpr int kMaxSideStates = 2 * 2 * kMaxLineModes + 2;  // per supply/return side
inline constexpr int kSensorSize = 11;

// Fault bits in plugin_state[4].
inline constexpr int kFaultNonFiniteCurrent = 1;  // ctrl was NaN/inf: zero current applied
inline constexpr int kFaultIntegration = 2;       // pressure update failed: state held
inline constexpr int kFaultCavitation = 4;        // a chamber reached the pressure floor
inline constexpr int kFaultEndStop = 8;           // the piston reached an end-stop cushion

enum class ValveModel { kSecondOrder, kStatic };
enum class LineLayout { kNone, kCloseCoupled, kFull };

struct LineConfig {
  LineLayout layout = LineLayout::kNone;
  int modes = 6;             // modes per hose section
  bool dissipative = true;   // frequency-dependent corrections of the modes
  LineSide supply, ret;      // source_pressure: pump and tank pressure
};

struct Config {
  Chambers chambers;
  ValveOrifices orifices;
  ConstantSource source;
  Friction friction;
  ValveModel valve_model;
  double valve_gain;        // G_v [m/A]
  double valve_omega;       // omega_n,v [rad/s]
  double valve_damping;     // zeta_v [-]
  double current_max;       // i_max [A]
  double current_offset;    // i_voff [A]
  double stroke;            // full stroke [m], centred on actuator length 0
  double endstop_stiffness; // [N/m]
  double endstop_damping;   // [N s/m]
  double pressure_floor;    // lowest chamber pressure (cavitation) [Pa]
  double initial_load_pressure;  // p_L at reset [Pa]
  int substeps;             // pressure sub-steps per MuJoCo step
  LineConfig lines;
  LoopConfig loop;          // the inner position loop, if any

  // Reads and validates the instance's attributes; on a bad value writes a message
  // naming the attribute and its allowed range to *error and returns nullopt.
  static std::optional<Config> FromModel(const mjModel* m, int instance, std::string* error);
};

// Number of plugin states of an instance (depends on the line layout and modes).
int StateSize(const mjModel* m, int instance);

class ServoActuator {
 public:
  static std::unique_ptr<ServoActuator> Create(const mjModel* m, int instance);
  static void RegisterPlugin();

  void Reset(mjtNum* state) const;
  void ComputeForce(const mjModel* m, mjData* d, int instance) const;
  void ComputeSensors(const mjModel* m, mjData* d, int instance) const;
  void Advance(const mjModel* m, mjData* d, int instance) const;

 private:
  ServoActuator(Config config, int actuator, std::vector<int> sensor_adr, double timestep,
                int loop_state);

  // Saturated valve current minus the offset, i_v - i_voff [A], over the step that starts
  // now; a non-finite ctrl is 0. With an inner loop, its sample (which updates its states
  // in s) plus ctrl.
  double Current(const mjModel* m, const mjData* d, mjtNum* s, int* flags) const;
  // The valve current [A] the sensor reports: the inner loop's of the last step, or ctrl.
  double AppliedCurrent(const mjModel* m, const mjData* d, const mjtNum* s) const;
  double EndStopForce(double x, double v) const;
  // Unknowns of one implicit step: chamber pressures and the valve-port pressures, with
  // the valve's supply draw q_s and return delivery q_r at the solution.
  struct PortState {
    double p_b, p_t, p_s, p_r, q_s, q_r;
  };
  // Backward-Euler step of length h of the chamber pressures (Eq 3.36-3.40) for piston
  // position x, velocity v and spool position x_v at the step's end, by Newton's method.
  // Without lines p_s, p_r stay fixed; with lines the ports obey p_s = a_s + b_s q_s and
  // p_r = a_r - b_r q_r (the lines' response to the held valve flows, see Advance) and are
  // solved together with the chambers. Returns false (*z unchanged) if Newton fails.
  bool ImplicitPressureStep(double h, double x, double v, double x_v, bool lines, double a_s,
                            double b_s, double a_r, double b_r, PortState* z) const;

  // One side's line system, discretised for the substep h (phi over h/2 twice gives h).
  struct LinePlant {
    SideSystem sys;
    std::vector<double> phi_half, gam_half, gam_full, phigam_half;  // n*n, n*3, n*3, n*3
    double cg_full[3], cg_half[3], cpg_half[3];  // valve-pressure row times gam (+ d)
  };
  static LinePlant DiscretiseLines(const SideSystem& sys, double h);
  // Valve-port pressures: the line states when lines are modelled, else the constants.
  void PortPressures(const mjtNum* s, double* ps, double* pr) const;
  // Integrates spool, chambers (and lines) over one MuJoCo step for the piston motion
  // x(tau) = x0 + v0 tau + accel tau^2 / 2.
  void AdvanceStates(const mjModel* m, mjtNum* s, double x_ss, double x0, double v0,
                     double accel, int* flags) const;
  // The three implicit solves of one substep (h, and h/2 twice) with the lines; updates the
  // line, gas and volume states in s to the extrapolated values.
  bool StepWithLines(const LinePlant* const sides[2], mjtNum* s, double h, double x_mid,
                     double v_mid, double x_end, double v_end, double xv_mid, double xv_end,
                     PortState* full, PortState* half) const;

  struct SpoolSteps {
    SpoolStep full, half;  // over a substep h and over h/2
  };
  SpoolSteps DiscretiseSpoolSteps(double h) const;

  Config config_;
  InnerLoop loop_;
  int loop_state_;               // first state of the inner loop
  int actuator_;                 // actuator id
  std::vector<int> sensor_adr_;  // sensordata addresses of this instance's sensors
  double timestep_;              // timestep the spool discretisation was built for
  SpoolSteps spool_;
  LinePlant supply_, return_;  // used when config_.lines.layout != kNone
};

}  // namespace roadsim::hydraulics

#endif  // ROADSIM_HYDRAULICS_PLUGIN_SERVO_ACTUATOR_H_
