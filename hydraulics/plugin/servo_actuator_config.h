// roadsim.servoactuator's configuration: an instance's attributes (servo_actuator_schema.h)
// read, range-checked and validated against each other, one concern at a time.

#ifndef ROADSIM_HYDRAULICS_PLUGIN_SERVO_ACTUATOR_CONFIG_H_
#define ROADSIM_HYDRAULICS_PLUGIN_SERVO_ACTUATOR_CONFIG_H_

#include <optional>
#include <string>

#include <mujoco/mujoco.h>

#include "attribute_reader.h"
#include "chamber.h"
#include "friction.h"
#include "inner_controller.h"
#include "line_modes.h"
#include "servovalve.h"
#include "source.h"

namespace roadsim::hydraulics {

enum class ValveModel { kSecondOrder, kStatic };
enum class ResetSpool { kClosed, kLeakageBalance };
enum class LineLayout { kNone, kCloseCoupled, kFull };
enum class FrictionModel { kStiction, kSmooth };
enum class PressureScheme { kRosenbrock, kRichardson };

struct LineConfig {
  LineLayout layout = LineLayout::kNone;
  int modes = 6;             // modes per hose section
  bool dissipative = true;   // frequency-dependent corrections of the modes
  LineSide supply, return_;  // source_pressure: pump and tank pressure
};

struct Config {
  Chambers chambers;
  ValveOrifices orifices;
  ConstantSource source;
  Friction friction;
  FrictionModel friction_model;
  ValveModel valve_model;
  double valve_gain;        // G_v [m/A]
  double valve_omega;       // omega_n,v [rad/s]
  double valve_damping;     // zeta_v [-]
  double valve_travel;      // x_v,max [m], the spool's stops
  double current_max;       // i_max [A]
  double current_offset;    // i_voff [A]
  double stroke;            // full stroke [m], centred on actuator length 0
  double endstop_stiffness; // [N/m]
  double endstop_damping;   // [N s/m]
  double pressure_floor;    // lowest chamber pressure (cavitation) [Pa]
  double initial_load_pressure;  // p_L at reset [Pa]
  int substeps;             // pressure sub-steps per MuJoCo step
  PressureScheme pressure_scheme;
  ResetSpool reset_spool;   // spool position at reset
  LineConfig lines;
  LoopConfig loop;          // the inner position loop, if any
  AttributeValues attributes;  // the attributes as read, by schema::ServoAttr

  // Reads and validates the instance's attributes; on a bad value writes a message
  // naming the attribute, its value and its allowed range to *error and returns nullopt.
  static std::optional<Config> FromModel(const mjModel* m, int instance, std::string* error);
};

// Number of plugin states of an instance (depends on the line layout and modes).
int StateSize(const mjModel* m, int instance);

}  // namespace roadsim::hydraulics

#endif  // ROADSIM_HYDRAULICS_PLUGIN_SERVO_ACTUATOR_CONFIG_H_
