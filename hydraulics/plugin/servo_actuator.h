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
// The line-dynamics stage appends its states after these.
//
// Sensor (<sensor><plugin instance=.../>), 10 values:
//   p_b, p_t [Pa], x_v [m], v_v [m/s], p_S, p_R at the valve [Pa],
//   q_b (into bottom), q_t (out of top) [m^3/s], F_p = A_b p_b - A_t p_t [N], F_f [N].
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
#include "servovalve.h"
#include "source.h"

namespace roadsim::hydraulics {

inline constexpr int kStateSize = 5;
inline constexpr int kSensorSize = 10;

// Fault bits in plugin_state[4].
inline constexpr int kFaultNonFiniteCurrent = 1;  // ctrl was NaN/inf: zero current applied
inline constexpr int kFaultIntegration = 2;       // pressure update failed: state held
inline constexpr int kFaultCavitation = 4;        // a chamber reached the pressure floor
inline constexpr int kFaultEndStop = 8;           // the piston reached an end-stop cushion

enum class ValveModel { kSecondOrder, kStatic };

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

  // Reads and validates the instance's attributes; on a bad value writes a message
  // naming the attribute and its allowed range to *error and returns nullopt.
  static std::optional<Config> FromModel(const mjModel* m, int instance, std::string* error);
};

class ServoActuator {
 public:
  static std::unique_ptr<ServoActuator> Create(const mjModel* m, int instance);
  static void RegisterPlugin();

  void Reset(mjtNum* state) const;
  void ComputeForce(const mjModel* m, mjData* d, int instance) const;
  void ComputeSensors(const mjModel* m, mjData* d, int instance) const;
  void Advance(const mjModel* m, mjData* d, int instance) const;

 private:
  ServoActuator(Config config, int actuator, std::vector<int> sensor_adr, double timestep);

  // Saturated valve current minus the offset, i_v - i_voff [A]; a non-finite ctrl is 0.
  double Current(const mjModel* m, const mjData* d, int* flags) const;
  double EndStopForce(double x, double v) const;
  // Backward-Euler step of length h of the chamber pressures (Eq 3.36-3.40) for piston
  // position x, velocity v and spool position x_v at the step's end, by Newton on the 2x2
  // residual. Returns false (pressures unchanged) if Newton does not converge.
  bool ImplicitPressureStep(double h, double x, double v, double x_v, double ps, double pr,
                            double* p_b, double* p_t) const;

  struct SpoolSteps {
    SpoolStep full, half;  // over a substep h and over h/2
  };
  SpoolSteps DiscretiseSpoolSteps(double h) const;

  Config config_;
  int actuator_;                 // actuator id
  std::vector<int> sensor_adr_;  // sensordata addresses of this instance's sensors
  double timestep_;              // timestep the spool discretisation was built for
  SpoolSteps spool_;
};

}  // namespace roadsim::hydraulics

#endif  // ROADSIM_HYDRAULICS_PLUGIN_SERVO_ACTUATOR_H_
