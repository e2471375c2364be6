#include "servo_actuator_config.h"

#include <cmath>
#include <optional>
#include <string>
#include <vector>

#include <mujoco/mujoco.h>

#include "attribute_reader.h"
#include "servo_actuator_schema.h"

namespace roadsim::hydraulics {
namespace {

using schema::kServoActuatorPlugin;
using A = schema::ServoAttr;
using Reader = AttributeReader<A>;

Reader MakeReader(const mjModel* m, int instance) {
  return Reader(m, instance, kServoActuatorPlugin, schema::kServoActuatorAttributes);
}

// Per-side attributes of the supply and return lines.
struct SideAttributes {
  A length_1, diameter_1, bulk_modulus_1, length_2, diameter_2, bulk_modulus_2;
  A branch_length, branch_diameter, capacity, precharge, polytropic, hsm_resistance;
  A source_pressure;
};
constexpr SideAttributes kSupplyAttributes = {
    A::supply1_length, A::supply1_diameter, A::supply1_bulk_modulus,
    A::supply2_length, A::supply2_diameter, A::supply2_bulk_modulus,
    A::supply_accumulator_line_length, A::supply_accumulator_line_diameter,
    A::supply_accumulator_capacity, A::supply_accumulator_precharge,
    A::supply_accumulator_polytropic, A::supply_hsm_resistance, A::supply_source_pressure};
constexpr SideAttributes kReturnAttributes = {
    A::return1_length, A::return1_diameter, A::return1_bulk_modulus,
    A::return2_length, A::return2_diameter, A::return2_bulk_modulus,
    A::return_accumulator_line_length, A::return_accumulator_line_diameter,
    A::return_accumulator_capacity, A::return_accumulator_precharge,
    A::return_accumulator_polytropic, A::return_hsm_resistance, A::return_source_pressure};
constexpr A kOrificeCoefficients[4] = {A::valve_kv1, A::valve_kv2, A::valve_kv3, A::valve_kv4};
constexpr A kLaps[4] = {A::valve_lap1, A::valve_lap2, A::valve_lap3, A::valve_lap4};

// The order of the words of lines_layout, valve_model and lines_correction.
constexpr LineLayout kLayouts[] = {LineLayout::kNone, LineLayout::kCloseCoupled, LineLayout::kFull};
constexpr ValveModel kValveModels[] = {ValveModel::kSecondOrder, ValveModel::kStatic};

// The chambers (Eq 3.36-3.38), the constant pressures at the valve without lines, the
// pressure floor, and the state at reset: the load pressure (Eq 4.19-4.20) and the spool.
void ReadChambers(Reader* r, Config* c) {
  Chambers& ch = c->chambers;
  ch.area_bottom = r->Number(A::area_bottom);
  ch.area_top = r->Number(A::area_top);
  ch.volume_bottom = r->Number(A::volume_bottom);
  ch.volume_top = r->Number(A::volume_top);
  ch.bulk_modulus = r->Number(A::bulk_modulus);
  ch.leakage_internal = r->Number(A::leakage_internal);
  ch.leakage_external_bottom = r->Number(A::leakage_external_bottom);
  ch.leakage_external_top = r->Number(A::leakage_external_top);
  c->source.supply_pressure = r->Number(A::supply_pressure);
  c->source.return_pressure = r->Number(A::return_pressure);
  r->Check(c->source.supply_pressure > c->source.return_pressure,
           "attribute 'supply_pressure' must exceed 'return_pressure' (p_S > p_R)");
  c->pressure_floor = r->Number(A::pressure_floor);
  r->Check(c->pressure_floor < c->source.return_pressure || c->source.return_pressure == 0,
           "attribute 'pressure_floor' must lie below 'return_pressure'");
  const double span = c->source.supply_pressure - c->source.return_pressure;
  c->initial_load_pressure = r->Number(A::initial_load_pressure);
  r->Check(std::fabs(c->initial_load_pressure) < span,
           "attribute 'initial_load_pressure' must lie in (-(p_S - p_R), p_S - p_R)");
  c->reset_spool = r->Keyword(A::reset_spool) == 0 ? ResetSpool::kClosed : ResetSpool::kLeakageBalance;
}

// The piston: its stroke, which the chambers' dead volumes must hold, the end-stop cushions
// beyond it, and its friction (Eq 3.48).
void ReadPiston(Reader* r, Config* c) {
  Chambers& ch = c->chambers;
  c->stroke = r->Number(A::stroke);
  ch.half_stroke = 0.5 * c->stroke;
  r->Check(ch.volume_bottom - ch.area_bottom * ch.half_stroke > 0,
           "attribute 'volume_bottom' must exceed area_bottom * stroke / 2 (positive dead volume "
           "at the lower stop)");
  r->Check(ch.volume_top - ch.area_top * ch.half_stroke > 0,
           "attribute 'volume_top' must exceed area_top * stroke / 2 (positive dead volume at "
           "the upper stop)");
  c->endstop_stiffness = r->Number(A::endstop_stiffness);
  c->endstop_damping = r->Number(A::endstop_damping);
  Friction& f = c->friction;
  f.up.viscous = r->Number(A::friction_viscous_up);
  f.down.viscous = r->Number(A::friction_viscous_down);
  f.up.coulomb = r->Number(A::friction_coulomb_up);
  f.down.coulomb = r->Number(A::friction_coulomb_down);
  f.up.static_ = r->Number(A::friction_static_up, f.up.coulomb);
  f.down.static_ = r->Number(A::friction_static_down, f.down.coulomb);
  f.up.stribeck_velocity = r->Number(A::friction_stribeck_velocity_up);
  f.down.stribeck_velocity = r->Number(A::friction_stribeck_velocity_down);
  f.smoothing = r->Number(A::friction_smoothing);
  c->friction_model = r->Keyword(A::friction_model) == 0 ? FrictionModel::kStiction
                                                         : FrictionModel::kSmooth;
}

// The servovalve: its spool (Eq 3.44) stopped at its travel, its current, and its four
// orifices (Eq 3.39-3.41).
void ReadValve(Reader* r, Config* c) {
  c->valve_model = kValveModels[r->Keyword(A::valve_model)];
  c->valve_gain = r->Number(A::valve_gain);
  c->valve_omega = 0;
  c->valve_damping = 0;
  if (c->valve_model == ValveModel::kSecondOrder) {
    c->valve_omega = 2 * M_PI * r->Number(A::valve_frequency);
    c->valve_damping = r->Number(A::valve_damping);
  }
  c->current_max = r->Number(A::valve_current_max);
  c->valve_travel = r->Number(A::valve_travel, c->valve_gain * c->current_max);
  for (int k = 0; k < 4; ++k) {
    c->orifices.kv[k] = r->Number(kOrificeCoefficients[k]);
    c->orifices.lap[k] = r->Number(kLaps[k]);
  }
  c->orifices.transition_pressure = r->Number(A::valve_transition_pressure);
  c->current_offset = r->Number(A::valve_current_offset);
}

LineSide ReadSide(Reader* r, const SideAttributes& a, bool full, double rho, double nu,
                  double bulk_modulus, double source) {
  auto section = [&](A length, A diameter, A bulk) {
    LineSection l;
    l.length = r->Number(length);
    l.diameter = r->Number(diameter);
    l.bulk_modulus = r->Number(bulk, bulk_modulus);
    l.density = rho;
    l.viscosity = nu;
    return l;
  };
  LineSide side;
  side.section_1 = section(a.length_1, a.diameter_1, a.bulk_modulus_1);
  if (full) side.section_2 = section(a.length_2, a.diameter_2, a.bulk_modulus_2);
  side.branch = {r->Number(a.branch_length), r->Number(a.branch_diameter), rho, nu, bulk_modulus};
  side.accumulator.capacity = r->Number(a.capacity);
  side.accumulator.precharge = r->Number(a.precharge);
  side.accumulator.polytropic = r->Number(a.polytropic);
  side.hsm_resistance = r->Number(a.hsm_resistance);
  side.source_pressure = source;
  r->Check(side.accumulator.precharge <= source, std::string("attribute '") + r->Name(a.precharge) +
                                                     "' must not exceed the line pressure it is charged to");
  return side;
}

// The supply and return lines (Fig 3.9), if any, and the pressure the chambers' external
// leakage drains to: the tank's with lines, else the return pressure.
void ReadLines(Reader* r, Config* c) {
  LineConfig& lc = c->lines;
  lc.layout = kLayouts[r->Keyword(A::lines_layout)];
  if (lc.layout != LineLayout::kNone) {
    lc.modes = static_cast<int>(r->Number(A::lines_modes));
    lc.dissipative = r->Keyword(A::lines_correction) == 0;
    const double rho = r->Number(A::oil_density), nu = r->Number(A::oil_viscosity);
    const double pump = r->Number(A::supply_source_pressure, c->source.supply_pressure);
    const double tank = r->Number(A::return_source_pressure, c->source.return_pressure);
    r->Check(pump > tank, "attribute 'supply_source_pressure' must exceed 'return_source_pressure'");
    const bool full = lc.layout == LineLayout::kFull;
    const double bulk_modulus = c->chambers.bulk_modulus;
    lc.supply = ReadSide(r, kSupplyAttributes, full, rho, nu, bulk_modulus, pump);
    lc.return_ = ReadSide(r, kReturnAttributes, full, rho, nu, bulk_modulus, tank);
  }
  c->chambers.drain_pressure = lc.layout != LineLayout::kNone ? lc.return_.source_pressure
                                                              : c->source.return_pressure;
}

// The hydraulic substeps per MuJoCo step, on whose grid the inner loop samples, and the
// chamber-pressure scheme (pressure_step.h).
void ReadPressureStep(Reader* r, Config* c) {
  c->substeps = static_cast<int>(r->Number(A::substeps));
  r->RateSubsteps(c->substeps);
  // auto: without lines Richardson, which keeps the thesis results (ROS2 moves the NLC's
  // limit-cycle statistics); with lines, where Richardson's three Newton solves couple the
  // line modes, ROS2 (docs/plugin.md, Numerics)
  const int scheme = r->Keyword(A::pressure_scheme);
  c->pressure_scheme = (scheme == 1 || (scheme == 0 && c->lines.layout != LineLayout::kNone))
                           ? PressureScheme::kRosenbrock
                           : PressureScheme::kRichardson;
}

// The inner position loop, if any (inner_controller.h), designed on the plant read so far:
// the nominal model's values default to the plant's (C_v: App. B).
LoopConfig ReadInnerLoop(const mjModel* m, const Config& c, Reader* r) {
  NominalModel plant;
  const Chambers& ch = c.chambers;
  plant.area_bottom = ch.area_bottom;
  plant.area_top = ch.area_top;
  plant.volume_bottom = ch.volume_bottom;
  plant.volume_top = ch.volume_top;
  plant.bulk_modulus = ch.bulk_modulus;
  plant.leakage_internal = ch.leakage_internal;
  plant.cv = 0;
  for (int k = 0; k < 4; ++k) plant.cv += 0.25 * c.valve_gain * c.orifices.kv[k];  // App. B
  plant.supply_pressure = c.source.supply_pressure;
  plant.return_pressure = c.source.return_pressure;
  plant.friction = c.friction;
  plant.friction_scale = 1;
  plant.valve_gain = c.valve_gain;
  plant.valve_omega = c.valve_omega;
  plant.valve_damping = c.valve_damping;
  return LoopConfig::FromModel(m, plant, c.substeps, r);
}

}  // namespace

int StateSize(const mjModel* m, int instance) {
  // errors here are reported by Config::FromModel when the instance is created
  Reader r = MakeReader(m, instance);
  const LineLayout layout = kLayouts[r.Keyword(A::lines_layout)];
  const int loop = r.Keyword(A::controller) != 0 ? schema::loop_state::kSize : 0;
  if (layout == LineLayout::kNone) return schema::actuator_state::kSize + loop;
  const double modes = r.Number(A::lines_modes);
  const int per_side = 2 * (r.error().empty() ? static_cast<int>(modes) : 1) *
                           (layout == LineLayout::kFull ? 2 : 1) + 2;
  return schema::kLineModesOffset + 2 * per_side + loop;
}

std::optional<Config> Config::FromModel(const mjModel* m, int instance, std::string* error) {
  Reader r = MakeReader(m, instance);
  Config c;
  ReadChambers(&r, &c);
  ReadPiston(&r, &c);
  ReadValve(&r, &c);
  ReadLines(&r, &c);
  ReadPressureStep(&r, &c);
  c.loop = ReadInnerLoop(m, c, &r);
  if (!r.error().empty()) {
    *error = r.error();
    return std::nullopt;
  }
  c.attributes = r.TakeValues();
  return c;
}

}  // namespace roadsim::hydraulics

// The attribute values an instance's config was read as (see AttributeValues): writes those
// of attribute `attribute` (an index into the schema's table) to out[0..capacity) and
// returns how many there are; -1 if the config is refused or the index is out of range, 0 if
// the attribute was not read. For the schema's round-trip test (ctypes).
extern "C" __attribute__((visibility("default"))) int roadsim_servoactuator_attribute_values(
    const mjModel* m, int instance, int attribute, double* out, int capacity) {
  using roadsim::hydraulics::Config;
  using roadsim::hydraulics::schema::ServoAttr;
  if (attribute < 0 || attribute >= static_cast<int>(ServoAttr::kCount)) return -1;
  std::string error;
  const std::optional<Config> config = Config::FromModel(m, instance, &error);
  if (!config.has_value()) return -1;
  const std::vector<double>& values = config->attributes[attribute];
  for (int k = 0; k < capacity && k < static_cast<int>(values.size()); ++k) out[k] = values[k];
  return static_cast<int>(values.size());
}
