// roadsim.servoactuator: an electrohydraulic servo-actuator as a MuJoCo actuator plugin.
//
// One instance drives one actuator (a slide joint, or any single-output transmission).
// ctrl is the servovalve current i_v [A]. Every step the plugin writes the piston force
// F = A_b p_b - A_t p_t (Eq 3.45) - F_f(v) (Eq 3.48) + F_stop(x, v) to actuator_force, the
// pressure force the mean over the step's hydraulic substeps as predicted, and after
// MuJoCo's time integration (advance) it integrates the spool, chamber-pressure, line and
// inner-loop states over the step's substeps with the piston's motion over the step.
//
// The config attributes, the plugin-state layout (actuator, line and inner-loop states)
// and the sensor's values are the tables of servo_actuator_schema.h; the build exports them
// to roadsim/hydraulics/_schema.py; servo_actuator_config.h reads an instance's attributes,
// servo_actuator_substeps.cc integrates its states over a step. The pieces mirror the NumPy
// twin in roadsim/hydraulics: chamber.h (chamber.py), servovalve.h (servovalve.py,
// orifice_flow.py), friction.h (friction.py), pressure_step.h (the implicit step of
// reference.py), line_modes.h and line_step.h (line_modes.py, supply_lines.py),
// inner_controller.h (controllers/).

#ifndef ROADSIM_HYDRAULICS_PLUGIN_SERVO_ACTUATOR_H_
#define ROADSIM_HYDRAULICS_PLUGIN_SERVO_ACTUATOR_H_

#include <limits>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <mujoco/mujoco.h>

#include "inner_controller.h"
#include "line_step.h"
#include "pressure_step.h"
#include "servo_actuator_config.h"
#include "servovalve.h"
#include "state_view.h"

namespace roadsim::hydraulics {

class ServoActuator {
 public:
  static std::unique_ptr<ServoActuator> Create(const mjModel* m, int instance);
  static void RegisterPlugin();

  void Reset(mjtNum* state) const;
  void ComputeForce(const mjModel* m, mjData* d, int instance) const;
  void ComputeSensors(const mjModel* m, mjData* d, int instance) const;
  void Advance(const mjModel* m, mjData* d, int instance) const;

 private:
  ServoActuator(Config config, int actuator, std::vector<int> sensor_adr, int loop_state);

  // Saturated valve current minus the offset, i_v - i_voff [A], over the substep that starts
  // tau [s] into the step; a non-finite ctrl is 0. With an inner loop, its sample where one
  // is due (which updates its states in s) from the measurement y there (its load rate
  // filled in here), plus ctrl.
  double Current(const mjModel* m, const mjData* d, mjtNum* s, double tau, LoopMeasurement y,
                 int* flags) const;
  // The current Current() will return for the step that starts now, as far as it is known
  // before MuJoCo's velocity update: ctrl, with an inner loop added to the loop's held
  // current (a sample due in this step is not known yet; it needs this step's acceleration).
  double PlannedCurrent(const mjModel* m, const mjData* d, const mjtNum* s) const;
  // x_v clamped to the spool's travel +-x_v,max; an outward spool velocity *v_v (if given)
  // is zeroed at the stop.
  double SpoolStop(double x_v, double* v_v) const;
  // The valve current [A] the sensor reports: the inner loop's of the last step, or ctrl.
  double AppliedCurrent(const mjModel* m, const mjData* d, const mjtNum* s) const;
  double EndStopForce(double x, double v) const;
  // The friction force [N] the plugin applies at piston velocity v: with stiction the
  // residual beside the joint's frictionloss (friction.h), else the smoothed law.
  double PluginFriction(double v) const;
  // The valve current [A] whose spool opening feeds the internal leakage at load pressure
  // p_L [Pa] with p_b + p_t = p_S + p_R (Eq 4.19-4.20): the supply and return orifices then
  // pass the same flow, C_v,eff (i - i_voff) sqrt((p_S - p_R - p_L) / 2) = C_L p_L.
  double LeakageBalanceCurrent(double p_l) const;
  // The chambers and valve stepped implicitly, with this instance's Newton tolerance.
  ImplicitPressureStep PressureStep() const;

  // Valve-port pressures: the line states when lines are modelled, else the constants.
  void PortPressures(const mjtNum* s, double* ps, double* pr) const;
  // Integrates spool, chambers (and lines) over one MuJoCo step in substeps for the piston
  // motion x(tau) = x0 + v0 tau + accel tau^2 / 2, the valve current of each substep from
  // Current with the loop's measured acceleration a (servo_actuator_substeps.cc).
  void AdvanceStates(const mjModel* m, const mjData* d, mjtNum* s, double x0, double v0,
                     double accel, double a, int* flags) const;
  struct SpoolSteps {
    SpoolStep full, half;  // over a substep h and over h/2
  };
  SpoolSteps DiscretiseSpoolSteps(double dt) const;
  // The spool's and the lines' discretisations for a MuJoCo timestep dt [s], the lines'
  // from the systems and modal bases in made_ (the state's; Create sets them, then makes
  // made_ itself by this).
  struct Discretisation {
    double timestep = std::numeric_limits<double>::quiet_NaN();  // none yet: equal to no dt
    SpoolSteps spool;
    LinePlant supply, return_;  // used when config_.lines.layout != kNone
  };
  void Discretise(double dt, Discretisation* out) const;
  // The one for dt: made_ for the timestep the data was made with; for another (m->opt.timestep
  // changed since) retimed_, remade only when dt changes again. The cache is safe in these
  // const methods because each mjData has its own instance (bound_instance.h; mj_copyData,
  // and so copy.copy / copy.deepcopy in Python, keep the destination's own), stepped by one
  // thread at a time. (An MjData pickled by Python's pickle would share the source's
  // plugin_data pointer: pickling an MjData with this plugin is not supported; the envs
  // carry the mjSTATE_INTEGRATION state instead, envs/rig_core.py.)
  const Discretisation& DiscretisationFor(double dt) const;

  Config config_;
  InnerLoop loop_;
  int loop_state_;               // first state of the inner loop
  int actuator_;                 // actuator id
  std::vector<int> sensor_adr_;  // sensordata addresses of this instance's sensors
  Discretisation made_;
  mutable Discretisation retimed_;
};

}  // namespace roadsim::hydraulics

#endif  // ROADSIM_HYDRAULICS_PLUGIN_SERVO_ACTUATOR_H_
