// Registers roadsim's plugins with MuJoCo when the library is loaded.

#include <mujoco/mujoco.h>

#include "servo_actuator.h"
#include "suspension.h"

mjPLUGIN_LIB_INIT(roadsim_hydraulics) {
  roadsim::hydraulics::ServoActuator::RegisterPlugin();
  roadsim::hydraulics::Suspension::RegisterPlugin();
}
