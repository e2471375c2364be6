// roadsim.servoactuator's interface, each entry written once: the config attributes (SI),
// the plugin-state layout and the sensor's values. Adding a row here registers, parses,
// range-checks and exports (to roadsim/hydraulics/_schema.py) the new entry.
//
// Equation numbers are the thesis's; defaults that are assumptions say so.

#ifndef ROADSIM_HYDRAULICS_PLUGIN_SERVO_ACTUATOR_SCHEMA_H_
#define ROADSIM_HYDRAULICS_PLUGIN_SERVO_ACTUATOR_SCHEMA_H_

#include "schema.h"

namespace roadsim::hydraulics::schema {

inline constexpr char kServoActuatorPlugin[] = "roadsim.servoactuator";

// X(name, unit, allowed range, default, doc). A row is read only where the configuration
// uses it (valve_frequency with a second-order spool, lines_* with lines, controller_*
// and nominal_* with an inner loop); "required" means required there.
#define ROADSIM_SERVOACTUATOR_ATTRIBUTES(X)                                                    \
  X(area_bottom, "m^2", Above(0), Required(), "A_b, bottom piston area (Eq 3.36, 3.45)")      \
  X(area_top, "m^2", Above(0), Required(), "A_t, top piston area (Eq 3.37, 3.45)")           \
  X(volume_bottom, "m^3", Above(0), Required(),                                                \
    "V_b at x_p = 0, lines to the valve included (Eq 3.36); more than A_b stroke / 2")          \
  X(volume_top, "m^3", Above(0), Required(),                                                   \
    "V_t at x_p = 0, lines to the valve included (Eq 3.37); more than A_t stroke / 2")         \
  X(bulk_modulus, "Pa", Above(0), Required(), "beta_e, effective bulk modulus (Eq 3.36-3.37)") \
  X(leakage_internal, "m^3/(s Pa)", AtLeast(0), Value(0), "C_L, across the piston (Eq 3.38)")  \
  X(leakage_external_bottom, "m^3/(s Pa)", AtLeast(0), Value(0), "bottom chamber to tank")    \
  X(leakage_external_top, "m^3/(s Pa)", AtLeast(0), Value(0), "top chamber to tank")          \
  X(valve_model, "-", OneOf("second_order static"), FirstWord(),                               \
    "spool dynamics of Eq 3.44, or x_v = G_v i (valve dynamics neglected)")                    \
  X(valve_gain, "m/A", Above(0), Required(), "G_v, spool travel per current (Eq 3.44)")       \
  X(valve_frequency, "Hz", Above(0), Required(), "omega_n,v / 2 pi of the spool (Eq 3.44)")   \
  X(valve_damping, "-", Above(0), Required(), "zeta_v of the spool (Eq 3.44)")                \
  X(valve_travel, "m", Above(0), From("valve_gain * valve_current_max"),                       \
    "x_v,max: the spool stops at +-x_v,max, its velocity zeroed (Table E-1: +-0.170 cm)")      \
  X(valve_kv1, "m^2/(s sqrt(Pa))", Above(0), Required(), "K_v,1, supply to bottom (Eq 3.39)") \
  X(valve_kv2, "m^2/(s sqrt(Pa))", Above(0), Required(), "K_v,2, bottom to return (Eq 3.39)") \
  X(valve_kv3, "m^2/(s sqrt(Pa))", Above(0), Required(), "K_v,3, top to return (Eq 3.40)")    \
  X(valve_kv4, "m^2/(s sqrt(Pa))", Above(0), Required(), "K_v,4, supply to top (Eq 3.40)")    \
  X(valve_lap1, "m", AnyNumber(), Value(0), "u_1, lap of land 1; < 0 overlap (Eq 3.41)")      \
  X(valve_lap2, "m", AnyNumber(), Value(0), "u_2, lap of land 2 (Eq 3.41)")                   \
  X(valve_lap3, "m", AnyNumber(), Value(0), "u_3, lap of land 3 (Eq 3.41)")                   \
  X(valve_lap4, "m", AnyNumber(), Value(0), "u_4, lap of land 4 (Eq 3.41)")                   \
  X(valve_transition_pressure, "Pa", Above(0), Value(1e4),                                     \
    "dp_t, half width of the orifices' laminar region (orifice_flow.h; 10 kPa assumed)")       \
  X(valve_current_max, "A", Above(0), Required(), "i_max, saturation of the valve current")   \
  X(valve_current_offset, "A", AnyNumber(), Value(0), "i_voff, null offset (Eq 4.1)")         \
  X(supply_pressure, "Pa", Above(0), Required(),                                               \
    "p_S at the valve without lines; with lines the controllers' nominal p_S")                 \
  X(return_pressure, "Pa", AtLeast(0), Required(),                                             \
    "p_R at the valve without lines; with lines the controllers' nominal p_R; below p_S")      \
  X(stroke, "m", Above(0), Required(), "full stroke, centred on actuator length 0")           \
  X(endstop_stiffness, "N/m", Above(0), Value(1e8), "end-stop cushion beyond +-stroke/2 (assumed)") \
  X(endstop_damping, "N s/m", AtLeast(0), Value(2e4), "end-stop cushion damping (assumed)")   \
  X(friction_viscous_up, "N s/m", AtLeast(0), Value(0), "F_v for v > 0 (Eq 3.48)")            \
  X(friction_viscous_down, "N s/m", AtLeast(0), Value(0), "F_v for v < 0 (Eq 3.48)")          \
  X(friction_coulomb_up, "N", AtLeast(0), Value(0), "F_c for v > 0 (Eq 3.48)")                \
  X(friction_coulomb_down, "N", AtLeast(0), Value(0), "F_c for v < 0 (Eq 3.48)")              \
  X(friction_static_up, "N", AtLeast(0), From("friction_coulomb_up"), "F_s for v > 0 (Eq 3.48)") \
  X(friction_static_down, "N", AtLeast(0), From("friction_coulomb_down"),                      \
    "F_s for v < 0 (Eq 3.48)")                                                                 \
  X(friction_stribeck_velocity_up, "m/s", AtLeast(0), Value(0), "C_s for v > 0 (Eq 3.48)")    \
  X(friction_stribeck_velocity_down, "m/s", AtLeast(0), Value(0), "C_s for v < 0 (Eq 3.48)")  \
  X(friction_model, "-", OneOf("stiction smooth"), FirstWord(),                                \
    "stiction: Eq 3.48 exact, the joint's frictionloss (F_s+ + F_s-)/2 holds the piston and "  \
    "the plugin applies the rest (friction.h); smooth: Eq 3.48 smoothed (Eq 4.47-4.48)")       \
  X(friction_smoothing, "s/m", AtLeast(0), Value(300),                                         \
    "gamma of sgn(v) ~ (2/pi) atan(gamma v) (Eq 4.47) of the loops' estimate and of the "      \
    "smooth plant; 0: exact; 300 is stable at 0.2 ms")                                         \
  X(pressure_floor, "Pa", AtLeast(0), Value(0), "lowest chamber pressure (cavitation)")       \
  X(initial_load_pressure, "Pa", AnyNumber(), Value(0),                                        \
    "p_L at reset (Eq 4.19-4.20); |p_L| < p_S - p_R")                                          \
  X(substeps, "-", Integers(1, 64), Value(1),                                                 \
    "hydraulic substeps per MuJoCo step: spool, chambers, lines and inner loop advance at "    \
    "timestep / substeps on the piston's motion over the step; the force is their mean "       \
    "(multi-rate: the mechanics at timestep, docs/plugin.md)")                                 \
  X(pressure_scheme, "-", OneOf("auto rosenbrock richardson"), FirstWord(),                    \
    "chamber-pressure step (pressure_step.h), both second order and L-stable: the two-stage "  \
    "Rosenbrock ROS2 (2 orifice evaluations; the Richardson scheme where its result falls "    \
    "below pressure_floor or the piston is in an end-stop cushion), or backward Euler over h " \
    "and twice h/2 by Newton, Richardson-extrapolated (~11); auto: Richardson without lines "  \
    "(the thesis results), Rosenbrock with them (docs/plugin.md, Numerics)")                    \
  X(reset_spool, "-", OneOf("closed leakage_balance"), FirstWord(),                            \
    "spool at reset: zero current, or the opening that feeds the piston's leakage at the "     \
    "initial load pressure (p_b + p_t = p_S + p_R, Eq 4.19-4.20)")                             \
  X(lines_layout, "-", OneOf("none close_coupled full"), FirstWord(),                          \
    "supply and return lines (line_modes.h, Fig 3.9); none: constant p_S, p_R at the valve")   \
  X(lines_modes, "-", Integers(1, kMaxLineModes), Value(6), "modes per hose section (Eq 3.8)") \
  X(lines_correction, "-", OneOf("dissipative none"), FirstWord(),                             \
    "per-mode corrections matched to the dissipative model's poles (Eq 3.21-3.29)")            \
  X(oil_density, "kg/m^3", Above(0), Required(), "rho of the oil in the lines")               \
  X(oil_viscosity, "m^2/s", Above(0), Required(), "nu of the oil in the lines")               \
  X(supply_source_pressure, "Pa", Above(0), From("supply_pressure"), "pump pressure")         \
  X(supply1_length, "m", Above(0), Required(), "supply hose section I, pump to HSM")          \
  X(supply1_diameter, "m", Above(0), Required(), "inner diameter of supply section I")        \
  X(supply1_bulk_modulus, "Pa", Above(0), From("bulk_modulus"), "oil and wall of section I")  \
  X(supply2_length, "m", Above(0), Required(), "supply hose section II, HSM to valve (full)") \
  X(supply2_diameter, "m", Above(0), Required(), "inner diameter of supply section II")       \
  X(supply2_bulk_modulus, "Pa", Above(0), From("bulk_modulus"), "oil and wall of section II") \
  X(supply_accumulator_line_length, "m", Above(0), Required(), "HSM node to accumulator")     \
  X(supply_accumulator_line_diameter, "m", Above(0), Required(), "of that line")              \
  X(supply_accumulator_capacity, "m^3", Above(0), Required(), "V_0, gas volume at precharge") \
  X(supply_accumulator_precharge, "Pa", Above(0), Required(), "p_0, at most the pump pressure") \
  X(supply_accumulator_polytropic, "-", Above(0), Value(1.4),                                  \
    "m of p V^m = const (Eq 3.33); 1.4 adiabatic nitrogen")                                    \
  X(supply_hsm_resistance, "Pa s/m^3", AtLeast(0), Value(0), "R_HSM (Eq 3.1)")                \
  X(return_source_pressure, "Pa", AtLeast(0), From("return_pressure"), "tank pressure")       \
  X(return1_length, "m", Above(0), Required(), "return hose section I, tank to HSM")          \
  X(return1_diameter, "m", Above(0), Required(), "inner diameter of return section I")        \
  X(return1_bulk_modulus, "Pa", Above(0), From("bulk_modulus"), "oil and wall of section I")  \
  X(return2_length, "m", Above(0), Required(), "return hose section II, HSM to valve (full)") \
  X(return2_diameter, "m", Above(0), Required(), "inner diameter of return section II")       \
  X(return2_bulk_modulus, "Pa", Above(0), From("bulk_modulus"), "oil and wall of section II") \
  X(return_accumulator_line_length, "m", Above(0), Required(), "HSM node to accumulator")     \
  X(return_accumulator_line_diameter, "m", Above(0), Required(), "of that line")              \
  X(return_accumulator_capacity, "m^3", Above(0), Required(), "V_0, gas volume at precharge") \
  X(return_accumulator_precharge, "Pa", Above(0), Required(), "p_0, at most the tank pressure") \
  X(return_accumulator_polytropic, "-", Above(0), Value(1.4),                                  \
    "m of p V^m = const (Eq 3.33); 1.4 adiabatic nitrogen")                                    \
  X(return_hsm_resistance, "Pa s/m^3", AtLeast(0), Value(0), "R_HSM (Eq 3.1)")                \
  X(controller, "-", OneOf("none nlc nlc_valve pid_dp"), FirstWord(),                          \
    "inner position loop (inner_controller.h); with one, ctrl is a residual current")          \
  X(controller_rate, "Hz", SampleRate(0.1, 1e6), From("substeps / timestep"),                  \
    "sample rate of the loop; a whole number of hydraulic substeps per sample")                \
  X(controller_gains, "1/s^3 1/s^2 1/s | A/m A/(m s) A s/m A/Pa", Numbers(), Required(),     \
    "nlc, nlc_valve: k1 k2 k3 (Eq 4.33); pid_dp: K_p K_I K_D K_dp (Eq D.19)")                  \
  X(controller_mass, "kg", Above(0), Required(), "m_p of the NLC (Eq 4.37)")                  \
  X(controller_g_floor, "-", Between(0, 1), Value(1e-3),                                       \
    "|g_F| guard, fraction of its mid-stroke zero-load value (Sec. 4.1.4.1; 1e-3 assumed)")    \
  X(controller_spool_bandwidth, "rad/s", Above(0), Required(), "w_s of the spool inversion (nlc_valve)") \
  X(controller_reference, "-", Integers(0, kInf), Required(),                                  \
    "userdata address of the reference block t_ref, x_d, x_d', x_d'', x_d'''")                 \
  X(controller_load_site, "-", SiteName(), Absent("the load spring ends at the ground"),      \
    "site the load spring k_L reaches (a wheel, Eq 5.2)")                                      \
  X(controller_load_stiffness, "N/m", AtLeast(0), Value(0), "k_L of dF_L/dt = k_L (v_p - v_z)") \
  X(nominal_bulk_modulus, "Pa", Above(0), From("bulk_modulus"), "the loop's beta_e")          \
  X(nominal_flow_coefficient, "m^3/(s A sqrt(Pa))", Above(0),                                  \
    From("mean of valve_gain valve_kv1..4 (App. B)"), "the loop's C_v (Eq 4.4)")               \
  X(nominal_leakage_internal, "m^3/(s Pa)", AtLeast(0), From("leakage_internal"), "the loop's C_L") \
  X(nominal_supply_pressure, "Pa", Above(0), From("supply_pressure"), "the loop's p_S")       \
  X(nominal_return_pressure, "Pa", AtLeast(0), From("return_pressure"), "the loop's p_R")     \
  X(nominal_friction_scale, "-", AtLeast(0), Value(1), "scales the loop's friction estimate")

inline constexpr int kMaxLineModes = 20;  // modes per hose section

enum class ServoAttr { ROADSIM_SERVOACTUATOR_ATTRIBUTES(ROADSIM_SCHEMA_ENUM) kCount };
inline constexpr Attribute kServoActuatorAttributes[] = {
    ROADSIM_SERVOACTUATOR_ATTRIBUTES(ROADSIM_SCHEMA_ATTRIBUTE)};
inline const char* const kServoActuatorAttributeNames[] = {
    ROADSIM_SERVOACTUATOR_ATTRIBUTES(ROADSIM_SCHEMA_NAME)};

// Plugin state (mjData.plugin_state + plugin_stateadr[instance]): the actuator's states,
// then with lines the line states and the modal states of the supply side and of the return
// side (SECTION I modes, SECTION II modes if full, accumulator branch), then with an inner
// loop the loop's states.
#define ROADSIM_ACTUATOR_STATES(X)                                         \
  X(p_b, "Pa", "bottom-chamber pressure")                                  \
  X(p_t, "Pa", "top-chamber pressure")                                     \
  X(x_v, "m", "spool position (static valve: G_v (i - i_voff))")          \
  X(v_v, "m/s", "spool velocity (static valve: 0)")                       \
  X(faults, "-", "fault bits since reset (kFaults), a bitmask as a double") \
  X(rest_current, "A", "valve current that holds the reset spool position (reset_spool)")

#define ROADSIM_LINE_STATES(X)                                                  \
  X(supply_port_pressure, "Pa", "p_S at the valve's supply port")               \
  X(return_port_pressure, "Pa", "p_R at the valve's return port")               \
  X(supply_gas_volume, "m^3", "gas volume of the supply accumulator")           \
  X(return_gas_volume, "m^3", "gas volume of the return accumulator")           \
  X(pump_volume, "m^3", "oil delivered by the pump since reset")                \
  X(tank_volume, "m^3", "oil returned to the tank since reset")

#define ROADSIM_LOOP_STATES(X)                                                            \
  X(applied_current, "A", "valve current applied over the last step")                     \
  X(held_current, "A", "held loop current i (offset added, saturated)")                   \
  X(first_sample_time, "s", "t0, time of the first sample")                               \
  X(samples, "-", "samples taken")                                                        \
  X(previous_current, "A", "previous sample's applied current minus the offset (g_F branch)") \
  X(position_integral, "m s", "PID integral of the position error")                       \
  X(previous_spool_demand, "m", "previous sample's spool demand x_v* (nlc_valve)")

// Sensor (<sensor><plugin instance=.../>) values, computed from the state at mj_forward.
#define ROADSIM_SERVOACTUATOR_SENSOR(X)                                              \
  X(p_b, "Pa", "bottom-chamber pressure")                                            \
  X(p_t, "Pa", "top-chamber pressure")                                               \
  X(x_v, "m", "spool position")                                                      \
  X(v_v, "m/s", "spool velocity")                                                    \
  X(supply_port_pressure, "Pa", "p_S at the valve")                                  \
  X(return_port_pressure, "Pa", "p_R at the valve")                                  \
  X(q_b, "m^3/s", "valve flow into the bottom chamber")                              \
  X(q_t, "m^3/s", "valve flow out of the top chamber")                               \
  X(pressure_force, "N", "F_p = A_b p_b - A_t p_t (Eq 3.45)")                        \
  X(friction_force, "N", "F_f the plugin applies (Eq 3.48; stiction: beside frictionloss)") \
  X(valve_current, "A", "i_v, saturated; with an inner loop the one of the last step")

namespace actuator_state {
enum : int { ROADSIM_ACTUATOR_STATES(ROADSIM_SCHEMA_ENUM) kSize };
}
namespace line_state {
enum : int { ROADSIM_LINE_STATES(ROADSIM_SCHEMA_ENUM) kSize };
}
namespace loop_state {
enum : int { ROADSIM_LOOP_STATES(ROADSIM_SCHEMA_ENUM) kSize };
}
namespace servo_sensor {
enum : int { ROADSIM_SERVOACTUATOR_SENSOR(ROADSIM_SCHEMA_ENUM) kSize };
}

inline constexpr Slot kActuatorStates[] = {ROADSIM_ACTUATOR_STATES(ROADSIM_SCHEMA_SLOT)};
inline constexpr Slot kLineStates[] = {ROADSIM_LINE_STATES(ROADSIM_SCHEMA_SLOT)};
inline constexpr Slot kLoopStates[] = {ROADSIM_LOOP_STATES(ROADSIM_SCHEMA_SLOT)};
inline constexpr Slot kServoActuatorSensor[] = {ROADSIM_SERVOACTUATOR_SENSOR(ROADSIM_SCHEMA_SLOT)};

// First line state and first modal line state in the plugin state.
inline constexpr int kLineStateOffset = actuator_state::kSize;
inline constexpr int kLineModesOffset = kLineStateOffset + line_state::kSize;

// Bits of the fault state, sticky until reset.
inline constexpr Fault kFaults[] = {
    {"non_finite_current", 1, "ctrl was NaN or inf: zero current applied"},
    {"integration_failure", 2, "the implicit pressure update failed: state held"},
    {"cavitation", 4, "a chamber reached the pressure floor"},
    {"end_stop", 8, "the piston reached an end-stop cushion"},
    {"non_finite_reference", 16, "the inner loop's reference was NaN or inf: zero current applied"},
    {"diverged", 32, "MuJoCo reset a diverged state (warnings mjWARN_BADQPOS/QVEL/QACC)"},
};
inline constexpr int kFaultNonFiniteCurrent = kFaults[0].bit;
inline constexpr int kFaultIntegration = kFaults[1].bit;
inline constexpr int kFaultCavitation = kFaults[2].bit;
inline constexpr int kFaultEndStop = kFaults[3].bit;
inline constexpr int kFaultNonFiniteReference = kFaults[4].bit;
inline constexpr int kFaultDiverged = kFaults[5].bit;

}  // namespace roadsim::hydraulics::schema

#endif  // ROADSIM_HYDRAULICS_PLUGIN_SERVO_ACTUATOR_SCHEMA_H_
