#include "servo_actuator.h"

#include <cmath>
#include <cstring>
#include <string>
#include <utility>
#include <vector>

#include <mujoco/mujoco.h>

#include "attribute_reader.h"
#include "bound_instance.h"
#include "line_step.h"
#include "pressure_step.h"
#include "servo_actuator_schema.h"
#include "servovalve.h"
#include "state_view.h"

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

// The chamber-pressure step (pressure_step.h): its substeps per MuJoCo step and its scheme.
void ReadPressureStep(Reader* r, Config* c) {
  c->substeps = static_cast<int>(r->Number(A::substeps));
  // auto: Richardson keeps the results without lines (the thesis NLC's limit-cycle
  // statistics move up to 7.5 % under ROS2); with lines, where Richardson's three Newton
  // solves couple the line modes, ROS2 (README, Numerics)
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
  return LoopConfig::FromModel(m, plant, r);
}

// Substeps that Newton could not converge on at h or h/2 (seen where a piston enters an
// end-stop cushion and the pressure jumps across the orifices' smoothed zero-drop region)
// are retried as kRetrySteps backward-Euler steps of h / kRetrySteps, the spool taken
// linearly from x_v to its end value: first order but L-stable, and Newton starts much
// closer to the root. Only when those fail too is the step an integration failure.
constexpr int kRetrySteps = 8;

template <typename Position, typename Velocity>
bool RetrySubstep(const ImplicitPressureStep& step, double x_v, double xv_end, double tau, double h,
                  const Position& position, const Velocity& velocity, PortState* z) {
  PortState retry = *z;
  const double hj = h / kRetrySteps;
  for (int j = 1; j <= kRetrySteps; ++j) {
    const double t = tau + j * hj, share = static_cast<double>(j) / kRetrySteps;
    if (!step(hj, position(t), velocity(t), x_v + share * (xv_end - x_v), PortModel::Held(), &retry)) {
      return false;
    }
  }
  *z = retry;
  return true;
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

std::unique_ptr<ServoActuator> ServoActuator::Create(const mjModel* m, int instance) {
  std::string error;
  std::optional<Config> config = Config::FromModel(m, instance, &error);
  if (!config.has_value()) {
    mju_warning("%s", error.c_str());
    return nullptr;
  }
  int actuator = -1;
  for (int i = 0; i < m->nactuator; ++i) {
    if (m->actuator_plugin[i] == instance) {
      if (actuator != -1) {
        mju_warning("%s: instance %d drives more than one actuator", kServoActuatorPlugin, instance);
        return nullptr;
      }
      actuator = i;
    }
  }
  if (actuator == -1) {
    mju_warning("%s: no actuator uses instance %d", kServoActuatorPlugin, instance);
    return nullptr;
  }
  if (m->actuator_outnum[actuator] != 1 || m->actuator_ctrlnum[actuator] != 1) {
    mju_warning("%s: actuator %d needs a single-output transmission and one control",
                kServoActuatorPlugin, actuator);
    return nullptr;
  }
  if (m->actuator_trntype[actuator] == mjTRN_JOINT) {
    const int body = m->jnt_bodyid[m->actuator_trnid[2 * actuator]];
    if (!(m->body_subtreemass[body] > 0)) {
      mju_warning("%s: the moving mass driven by actuator %d must be > 0 kg", kServoActuatorPlugin,
                  actuator);
      return nullptr;
    }
  }
  if (config->friction_model == FrictionModel::kStiction) {
    // the joint's frictionloss is the dry part F_0 of the exact law (friction.h)
    const double f0 = config->friction.JointStatic();
    const bool joint = m->actuator_trntype[actuator] == mjTRN_JOINT;
    const double loss = joint ? m->dof_frictionloss[m->jnt_dofadr[m->actuator_trnid[2 * actuator]]] : 0;
    if (std::fabs(loss - f0) > 1e-9 * f0) {
      mju_warning("%s: friction_model 'stiction' needs the joint's frictionloss = "
                  "(friction_static_up + friction_static_down) / 2 = %g N (it is %g N); "
                  "attach_servo_actuator sets it, or use friction_model 'smooth'",
                  kServoActuatorPlugin, f0, loss);
      return nullptr;
    }
  }
  std::vector<int> sensor_adr;
  for (int s = 0; s < m->nsensor; ++s) {
    if (m->sensor_type[s] == mjSENS_PLUGIN && m->sensor_plugin[s] == instance) {
      sensor_adr.push_back(m->sensor_adr[s]);
    }
  }
  const int loop_state = m->plugin_statenum[instance] -
                         (config->loop.kind != LoopKind::kNone ? schema::loop_state::kSize : 0);
  std::unique_ptr<ServoActuator> plant(
      new ServoActuator(std::move(*config), actuator, std::move(sensor_adr), loop_state));
  const LineConfig& lc = plant->config_.lines;
  if (lc.layout != LineLayout::kNone) {
    const bool cc = lc.layout == LineLayout::kCloseCoupled;
    SideSystem supply, ret;
    std::string err;
    if (!BuildSide(lc.supply, cc, lc.modes, lc.dissipative, &supply, &err) ||
        !BuildSide(lc.return_, cc, lc.modes, lc.dissipative, &ret, &err)) {
      mju_warning("%s: %s", kServoActuatorPlugin, err.c_str());
      return nullptr;
    }
    if (plant->loop_state_ != schema::kLineModesOffset + supply.n + ret.n) {
      mju_warning("%s: plugin state size %d does not match the line model (%d)", kServoActuatorPlugin,
                  plant->loop_state_, schema::kLineModesOffset + supply.n + ret.n);
      return nullptr;
    }
    LinePlant &s = plant->made_.supply, &r = plant->made_.return_;
    if (!ModalForm(supply.a, supply.n, &s.basis, &err) || !ModalForm(ret.a, ret.n, &r.basis, &err)) {
      mju_warning("%s: %s", kServoActuatorPlugin, err.c_str());
      return nullptr;
    }
    s.sys = std::move(supply);
    r.sys = std::move(ret);
  }
  plant->Discretise(m->opt.timestep, &plant->made_);  // the lines from the systems just set
  return plant;
}

ServoActuator::ServoActuator(Config config, int actuator, std::vector<int> sensor_adr,
                             int loop_state)
    : config_(std::move(config)),
      loop_(config_.loop),
      loop_state_(loop_state),
      actuator_(actuator),
      sensor_adr_(std::move(sensor_adr)) {}

void ServoActuator::Reset(mjtNum* state) const {
  const LineConfig& lc = config_.lines;
  const bool lines = lc.layout != LineLayout::kNone;
  const double ps = lines ? lc.supply.source_pressure : config_.source.supply_pressure;
  const double pr = lines ? lc.return_.source_pressure : config_.source.return_pressure;
  ActuatorStateView<mjtNum> a = ActuatorStates(state);
  a.p_b() = 0.5 * (ps + pr + config_.initial_load_pressure);  // Eq 4.19
  a.p_t() = 0.5 * (ps + pr - config_.initial_load_pressure);  // Eq 4.20
  a.rest_current() = config_.reset_spool == ResetSpool::kLeakageBalance
                         ? LeakageBalanceCurrent(a.p_b() - a.p_t())
                         : 0.0;  // the valve closed: zero current
  a.x_v() = config_.valve_gain * (a.rest_current() - config_.current_offset);  // spool at rest
  a.v_v() = 0;
  a.faults() = 0;
  if (config_.loop.kind != LoopKind::kNone) loop_.Reset(state + loop_state_);
  if (!lines) return;
  const LineSide* sides[2] = {&lc.supply, &lc.return_};
  const LinePlant* plants[2] = {&made_.supply, &made_.return_};
  ResetLines(sides, plants, LineStates(state));
}

double ServoActuator::Current(const mjModel* m, const mjData* d, mjtNum* s, int* flags) const {
  double i = d->ctrl[m->actuator_ctrladr[actuator_]];
  if (!std::isfinite(i)) {
    *flags |= schema::kFaultNonFiniteCurrent;
    i = 0;
  }
  if (config_.loop.kind != LoopKind::kNone) {
    // the measurements at the step's start: positions and velocities of its forward pass,
    // this step's acceleration, the states before Advance updates them
    const int out = m->actuator_outadr[actuator_];
    double a = 0;
    const int adr = d->moment_rowadr[out];
    for (int j = 0; j < d->moment_rownnz[out]; ++j) {
      a += d->actuator_moment[adr + j] * d->qacc[d->moment_colind[adr + j]];
    }
    const double v = d->actuator_velocity[out];
    const ActuatorStateView<mjtNum> st = ActuatorStates(s);
    const LoopMeasurement y{d->actuator_length[out], v, a, st.p_b(), st.p_t(), st.x_v(), st.v_v(),
                            loop_.LoadRate(m, d, v)};
    const double t = d->time - m->opt.timestep;  // Advance runs after the time update
    double r[4];
    if (!loop_.Reference(d, t, r)) {
      // a NaN reference would become a bound in the clamps below, inf one directly: the
      // valve closes instead, and the loop's states are left as they were
      *flags |= schema::kFaultNonFiniteReference;
      LoopStateView<mjtNum>{s + loop_state_}.applied_current() = 0;
      return -config_.current_offset;
    }
    i = loop_.Step(t, y, r, i, config_.current_max, config_.current_offset, s + loop_state_);
  }
  i = std::fmin(config_.current_max, std::fmax(-config_.current_max, i));
  return i - config_.current_offset;
}

double ServoActuator::PlannedCurrent(const mjModel* m, const mjData* d, const mjtNum* s) const {
  double i = d->ctrl[m->actuator_ctrladr[actuator_]];
  if (!std::isfinite(i)) i = 0;
  if (config_.loop.kind != LoopKind::kNone) {
    i += LoopStateView<const mjtNum>{s + loop_state_}.held_current();
  }
  i = std::fmin(config_.current_max, std::fmax(-config_.current_max, i));
  return i - config_.current_offset;
}

double ServoActuator::SpoolStop(double x_v, double* v_v) const {
  const double limit = config_.valve_travel;
  if (std::fabs(x_v) < limit) return x_v;
  if (v_v != nullptr && *v_v * x_v > 0) *v_v = 0;
  return std::copysign(limit, x_v);
}

double ServoActuator::AppliedCurrent(const mjModel* m, const mjData* d, const mjtNum* s) const {
  if (config_.loop.kind != LoopKind::kNone) {
    return LoopStateView<const mjtNum>{s + loop_state_}.applied_current();
  }
  const double i = d->ctrl[m->actuator_ctrladr[actuator_]];
  return std::isfinite(i) ? std::fmin(config_.current_max, std::fmax(-config_.current_max, i)) : 0.0;
}

double ServoActuator::LeakageBalanceCurrent(double p_l) const {
  const double cv1 = config_.valve_gain * config_.orifices.kv[0];  // C_v = G_v K_v (Eq 4.4)
  const double cv3 = config_.valve_gain * config_.orifices.kv[2];
  const double c_eff = std::sqrt(2.0) * cv1 * cv3 / std::hypot(cv1, cv3);  // orifices 1, 3 in series
  const double span = config_.source.supply_pressure - config_.source.return_pressure;
  return config_.chambers.leakage_internal * p_l / (c_eff * std::sqrt((span - p_l) / 2)) +
         config_.current_offset;
}

double ServoActuator::EndStopForce(double x, double v) const {
  const double half = 0.5 * config_.stroke;
  if (x > half) {
    return std::fmin(0.0, -config_.endstop_stiffness * (x - half) - config_.endstop_damping * v);
  }
  if (x < -half) {
    return std::fmax(0.0, config_.endstop_stiffness * (-half - x) - config_.endstop_damping * v);
  }
  return 0;
}

double ServoActuator::PluginFriction(double v) const {
  return config_.friction_model == FrictionModel::kStiction ? config_.friction.Residual(v)
                                                            : config_.friction.Force(v);
}

ImplicitPressureStep ServoActuator::PressureStep() const {
  return {config_.chambers, config_.orifices, config_.source.supply_pressure,
          config_.lines.supply.source_pressure};
}

void ServoActuator::PortPressures(const mjtNum* s, double* ps, double* pr) const {
  if (config_.lines.layout != LineLayout::kNone) {
    const LineStateView<const mjtNum> lines = LineStates(s);
    *ps = lines.supply_port_pressure();
    *pr = lines.return_port_pressure();
  } else {
    config_.source.Pressures(ps, pr);
  }
}

void ServoActuator::ComputeForce(const mjModel* m, mjData* d, int instance) const {
  const mjtNum* s = d->plugin_state + m->plugin_stateadr[instance];
  const ActuatorStateView<const mjtNum> st = ActuatorStates(s);
  const int out = m->actuator_outadr[actuator_];
  const double x = d->actuator_length[out], v = d->actuator_velocity[out];
  // The force acts over the whole step, so it uses the chamber pressures predicted at
  // the step's midpoint (an implicit half step from the current state, port pressures
  // held), with the spool at the step's midpoint driven by the current AdvanceStates will
  // hold (the same valve state as the pressure update). This makes the
  // hydraulic-mechanical coupling second order; the states themselves are not changed.
  const double half = 0.5 * m->opt.timestep;
  const double x_ss = config_.valve_gain * PlannedCurrent(m, d, s);
  double xv_mid = SpoolStop(x_ss, nullptr);
  if (config_.valve_model == ValveModel::kSecondOrder) {
    const SpoolStep& h = DiscretisationFor(m->opt.timestep).spool.force;
    xv_mid = SpoolStop(h.phi[0] * st.x_v() + h.phi[1] * st.v_v() + h.gamma[0] * x_ss, nullptr);
  }
  PortState z{st.p_b(), st.p_t(), 0, 0, 0, 0};
  PortPressures(s, &z.p_s, &z.p_r);
  PressureStep().LinearlyImplicit(half, x + half * v, v, xv_mid, PortModel::Held(), &z);
  const Chambers& ch = config_.chambers;
  d->actuator_force[out] = ch.area_bottom * z.p_b - ch.area_top * z.p_t -
                           PluginFriction(v) + EndStopForce(x, v);
}

void ServoActuator::ComputeSensors(const mjModel* m, mjData* d, int instance) const {
  if (sensor_adr_.empty()) return;
  const mjtNum* s = d->plugin_state + m->plugin_stateadr[instance];
  const ActuatorStateView<const mjtNum> st = ActuatorStates(s);
  const int out = m->actuator_outadr[actuator_];
  double ps, pr;
  PortPressures(s, &ps, &pr);
  const OrificeFlows q = ComputeOrificeFlows(config_.orifices, st.x_v(), st.p_b(), st.p_t(), ps, pr);
  const Chambers& ch = config_.chambers;
  namespace k = schema::servo_sensor;
  double values[k::kSize];
  values[k::p_b] = st.p_b();
  values[k::p_t] = st.p_t();
  values[k::x_v] = st.x_v();
  values[k::v_v] = st.v_v();
  values[k::supply_port_pressure] = ps;
  values[k::return_port_pressure] = pr;
  values[k::q_b] = q.q_b();
  values[k::q_t] = q.q_t();
  values[k::pressure_force] = ch.area_bottom * st.p_b() - ch.area_top * st.p_t();  // Eq 3.45
  values[k::friction_force] = PluginFriction(d->actuator_velocity[out]);
  values[k::valve_current] = AppliedCurrent(m, d, s);
  for (int adr : sensor_adr_) {
    std::memcpy(d->sensordata + adr, values, sizeof(values));
  }
}

void ServoActuator::Advance(const mjModel* m, mjData* d, int instance) const {
  mjtNum* s = d->plugin_state + m->plugin_stateadr[instance];
  const ActuatorStateView<mjtNum> st = ActuatorStates(s);
  int flags = static_cast<int>(st.faults());
  const int out = m->actuator_outadr[actuator_];
  // mj_check{Pos,Vel,Acc} reset a diverged state (this instance's states with it) before
  // this step's integration; their warning counters survive that reset, until mj_resetData
  if (d->warning[mjWARN_BADQPOS].number > 0 || d->warning[mjWARN_BADQVEL].number > 0 ||
      d->warning[mjWARN_BADQACC].number > 0) {
    flags |= schema::kFaultDiverged;
  }

  // valve current, held over the step; its steady spool position
  const double x_ss = config_.valve_gain * Current(m, d, s, &flags);

  // piston velocity before (v0) and after (v1) MuJoCo's velocity update; over the step
  // the velocity is taken as linear in time and the position as its integral
  double v1 = 0;
  const int adr = d->moment_rowadr[out];
  for (int j = 0; j < d->moment_rownnz[out]; ++j) {
    v1 += d->actuator_moment[adr + j] * d->qvel[d->moment_colind[adr + j]];
  }
  const double dt = m->opt.timestep;
  const double x0 = d->actuator_length[out], v0 = d->actuator_velocity[out];
  const double accel = (v1 - v0) / dt;
  AdvanceStates(m, s, x_ss, x0, v0, accel, &flags);
  if (std::fabs(x0 + v0 * dt + 0.5 * accel * dt * dt) > 0.5 * config_.stroke) {
    flags |= schema::kFaultEndStop;
  }
  st.faults() = flags;
}

void ServoActuator::AdvanceStates(const mjModel* m, mjtNum* s, double x_ss, double x0,
                                  double v0, double accel, int* flags) const {
  auto velocity = [&](double tau) { return v0 + accel * tau; };
  auto position = [&](double tau) { return x0 + v0 * tau + 0.5 * accel * tau * tau; };
  const double dt = m->opt.timestep;
  const int n = config_.substeps;
  const double h = dt / n;
  const bool dynamic = config_.valve_model == ValveModel::kSecondOrder;
  const Discretisation& discrete = DiscretisationFor(dt);
  const SpoolSteps& spool = discrete.spool;
  const bool lines = config_.lines.layout != LineLayout::kNone;
  const LinePlant* plants[2] = {&discrete.supply, &discrete.return_};
  const LineSide* sides[2] = {&config_.lines.supply, &config_.lines.return_};
  const ImplicitPressureStep step = PressureStep();
  const RosenbrockPressureStep rosenbrock{config_.chambers, config_.orifices, config_.pressure_floor};
  const PortModel held = PortModel::Held();

  const ActuatorStateView<mjtNum> st = ActuatorStates(s);
  double x_v = st.x_v(), v_v = st.v_v();
  PortState z{st.p_b(), st.p_t(), 0, 0, 0, 0};
  PortPressures(s, &z.p_s, &z.p_r);
  for (int k = 0; k < n; ++k) {
    const double tau = k * h;
    // spool at the substep's midpoint and end (exact for the held current), then stopped
    // at its travel
    double xv_mid = x_ss, xv_end = x_ss, vv_end = 0;
    if (dynamic) {
      xv_mid = spool.half.phi[0] * x_v + spool.half.phi[1] * v_v + spool.half.gamma[0] * x_ss;
      xv_end = spool.full.phi[0] * x_v + spool.full.phi[1] * v_v + spool.full.gamma[0] * x_ss;
      vv_end = spool.full.phi[2] * x_v + spool.full.phi[3] * v_v + spool.full.gamma[1] * x_ss;
    }
    xv_mid = SpoolStop(xv_mid, nullptr);
    xv_end = SpoolStop(xv_end, &vv_end);
    const double tm = tau + 0.5 * h, te = tau + h;
    bool ok = false;
    if (config_.pressure_scheme == PressureScheme::kRosenbrock) {
      // the spool enters the stages as the straight line with its path's change over the
      // substep and its mean (Simpson's rule, exact for a cubic): where the orifice openings
      // are linear in the spool (outside the lap region), the stages' trapezoid of them then
      // has Simpson's accuracy, not the trapezoid's (a static valve's spool follows the
      // current held from the substep's start)
      const double xv_start = dynamic ? x_v : xv_end;
      const double shift = (2.0 / 3.0) * (xv_mid - 0.5 * (xv_start + xv_end));
      const StagePoint start{position(tau), velocity(tau), xv_start + shift},
          end{position(te), velocity(te), xv_end + shift};
      // ROS2's R(z) is negative for z < -2.4 (down to -0.21): it can undershoot where the
      // solution stays above the pressure floor, and it rings where a piston in an end-stop
      // cushion compresses a chamber's dead volume (tests/test_road_evaluation.py's post
      // spent 0.090 s in the cushion, against 0.080 s by the Richardson scheme, 0.079 s by
      // it at 4 substeps, and cavitated 1.8 ms where it does not).
      // Such substeps (a result below the floor, which the step refuses, or the piston
      // beyond the stroke) are done by the Richardson scheme below, whose backward Euler
      // steps keep the floor's side.
      const double half_stroke = config_.chambers.half_stroke;
      if (std::fabs(start.x) <= half_stroke && std::fabs(end.x) <= half_stroke) {
        ok = lines ? RosenbrockWithLines(rosenbrock, sides, plants, LineStates(s), h, start, end, &z)
                   : rosenbrock(h, start, end, held, &z);
      }
    }
    if (!ok) {
      // backward Euler over h and over two h/2, Richardson-extrapolated: second order and
      // L-stable, so the stiff orifice dynamics near zero pressure drop stay damped
      PortState full = z, half = z;
      if (!lines) {
        ok = step(h, position(te), velocity(te), xv_end, held, &full) &&
             step(0.5 * h, position(tm), velocity(tm), xv_mid, held, &half) &&
             step(0.5 * h, position(te), velocity(te), xv_end, held, &half);
      } else {
        ok = StepWithLines(step, sides, plants, LineStates(s), h, position(tm), velocity(tm),
                           position(te), velocity(te), xv_mid, xv_end, &full, &half);
      }
      if (ok) {
        z.p_b = 2 * half.p_b - full.p_b;
        z.p_t = 2 * half.p_t - full.p_t;
        z.p_s = 2 * half.p_s - full.p_s;
        z.p_r = 2 * half.p_r - full.p_r;
      } else if (lines || !RetrySubstep(step, x_v, xv_end, tau, h, position, velocity, &z)) {
        *flags |= schema::kFaultIntegration;  // pressures held at their last good values
      }
    }
    if (z.p_b < config_.pressure_floor || z.p_t < config_.pressure_floor) {
      *flags |= schema::kFaultCavitation;
      z.p_b = std::fmax(z.p_b, config_.pressure_floor);
      z.p_t = std::fmax(z.p_t, config_.pressure_floor);
    }
    x_v = xv_end;
    v_v = vv_end;
  }
  st.p_b() = z.p_b;
  st.p_t() = z.p_t;
  st.x_v() = x_v;
  st.v_v() = v_v;
  if (lines) {
    const LineStateView<mjtNum> l = LineStates(s);
    l.supply_port_pressure() = z.p_s;
    l.return_port_pressure() = z.p_r;
  }
}

ServoActuator::SpoolSteps ServoActuator::DiscretiseSpoolSteps(double dt) const {
  const double h = dt / config_.substeps;
  return {DiscretiseSpool(config_.valve_omega, config_.valve_damping, h),
          DiscretiseSpool(config_.valve_omega, config_.valve_damping, 0.5 * h),
          DiscretiseSpool(config_.valve_omega, config_.valve_damping, 0.5 * dt)};
}

void ServoActuator::Discretise(double dt, Discretisation* out) const {
  out->timestep = dt;
  if (config_.valve_model == ValveModel::kSecondOrder) out->spool = DiscretiseSpoolSteps(dt);
  if (config_.lines.layout != LineLayout::kNone) {
    const double h = dt / config_.substeps;
    out->supply = DiscretiseLines(made_.supply.sys, made_.supply.basis, h);
    out->return_ = DiscretiseLines(made_.return_.sys, made_.return_.basis, h);
  }
}

const ServoActuator::Discretisation& ServoActuator::DiscretisationFor(double dt) const {
  if (dt == made_.timestep) return made_;
  if (dt != retimed_.timestep) Discretise(dt, &retimed_);
  return retimed_;
}

void ServoActuator::RegisterPlugin() {
  mjpPlugin plugin;
  mjp_defaultPlugin(&plugin);
  plugin.name = kServoActuatorPlugin;
  plugin.capabilityflags |= mjPLUGIN_ACTUATOR | mjPLUGIN_SENSOR;
  plugin.needstage = kSensorStage;
  plugin.nattribute = static_cast<int>(A::kCount);
  plugin.attributes = schema::kServoActuatorAttributeNames;
  plugin.nstate = +[](const mjModel* m, int instance) { return StateSize(m, instance); };
  plugin.nsensordata = +[](const mjModel* m, int instance, int sensor_id) -> int {
    return schema::servo_sensor::kSize;
  };
  using Bound = BoundInstance<ServoActuator>;  // follows per-simulation models
  plugin.init = +[](const mjModel* m, mjData* d, int instance) { return Bound::Init(m, d, instance); };
  plugin.destroy = +[](mjData* d, int instance) { Bound::Destroy(d, instance); };
  plugin.reset = +[](const mjModel* m, mjtNum* plugin_state, void* plugin_data, int instance) {
    Bound::Of(m, reinterpret_cast<uintptr_t>(plugin_data), instance)->Reset(plugin_state);
  };
  plugin.compute = +[](const mjModel* m, mjData* d, int instance, int capability_bit) {
    const ServoActuator* actuator = Bound::Of(m, d->plugin_data[instance], instance);
    if (capability_bit & mjPLUGIN_ACTUATOR) actuator->ComputeForce(m, d, instance);
    if (capability_bit & mjPLUGIN_SENSOR) actuator->ComputeSensors(m, d, instance);
  };
  plugin.advance = +[](const mjModel* m, mjData* d, int instance) {
    Bound::Of(m, d->plugin_data[instance], instance)->Advance(m, d, instance);
  };
  mjp_registerPlugin(&plugin);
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
