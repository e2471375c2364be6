#include "servo_actuator.h"

#include <cmath>
#include <cstring>
#include <string>
#include <utility>
#include <vector>

#include <mujoco/mujoco.h>

#include "bound_instance.h"
#include "line_step.h"
#include "pressure_step.h"
#include "servo_actuator_schema.h"
#include "servovalve.h"
#include "state_view.h"

namespace roadsim::hydraulics {

using schema::kServoActuatorPlugin;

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

namespace {

// The actuator's component of a dof vector (qvel, qacc): its moment row times the vector.
double AlongActuator(const mjData* d, int out, const mjtNum* dofs) {
  double sum = 0;
  const int adr = d->moment_rowadr[out];
  for (int j = 0; j < d->moment_rownnz[out]; ++j) {
    sum += d->actuator_moment[adr + j] * dofs[d->moment_colind[adr + j]];
  }
  return sum;
}

}  // namespace

double ServoActuator::Current(const mjModel* m, const mjData* d, mjtNum* s, double tau,
                              LoopMeasurement y, int* flags) const {
  double i = d->ctrl[m->actuator_ctrladr[actuator_]];
  if (!std::isfinite(i)) {
    *flags |= schema::kFaultNonFiniteCurrent;
    i = 0;
  }
  if (config_.loop.kind != LoopKind::kNone) {
    // the load site's velocity is the step start's (its forward pass)
    y.load_rate = loop_.LoadRate(m, d, y.v);
    const double t = d->time - m->opt.timestep + tau;  // Advance runs after the time update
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
  // MuJoCo holds the force over the whole step, so its pressure force is the mean of the
  // substeps' at their midpoints (midpoint rule): the impulse over the step is then the
  // substeps' impulse, the momentum the hydraulics deliver (the last substep's force would
  // lead it by half a step). The midpoint pressures are predicted from the current state by
  // linearly implicit steps from midpoint to midpoint (port pressures held), the piston
  // moving on at v, the spool driven by the current AdvanceStates will hold at the step's
  // start (an inner loop's later samples in the step need its motion, not known yet). With
  // one substep this is the pressure at the step's midpoint, which makes the
  // hydraulic-mechanical coupling second order. The states themselves are not changed.
  const double dt = m->opt.timestep;
  const int n = config_.substeps;
  const double h = dt / n;
  const double x_ss = config_.valve_gain * PlannedCurrent(m, d, s);
  const SpoolSteps& spool = DiscretisationFor(dt).spool;
  const ImplicitPressureStep step = PressureStep();
  const Chambers& ch = config_.chambers;
  double x_v = st.x_v(), v_v = st.v_v();
  PortState z{st.p_b(), st.p_t(), 0, 0, 0, 0};
  PortPressures(s, &z.p_s, &z.p_r);
  double sum = 0;  // of A_b p_b - A_t p_t at the substeps' midpoints [N] (Eq 3.45)
  for (int k = 0; k < n; ++k) {
    // from the last midpoint (the step's start for the first) to substep k's
    const double tau = (k + 0.5) * h, span = k == 0 ? 0.5 * h : h;
    double xv_mid = x_ss;
    if (config_.valve_model == ValveModel::kSecondOrder) {
      const SpoolStep& p = k == 0 ? spool.half : spool.full;  // Eq 3.44, exact for the held current
      xv_mid = p.phi[0] * x_v + p.phi[1] * v_v + p.gamma[0] * x_ss;
      v_v = p.phi[2] * x_v + p.phi[3] * v_v + p.gamma[1] * x_ss;
    }
    x_v = SpoolStop(xv_mid, &v_v);
    step.LinearlyImplicit(span, x + tau * v, v, x_v, PortModel::Held(), &z);
    sum += ch.area_bottom * z.p_b - ch.area_top * z.p_t;
  }
  d->actuator_force[out] = sum / n - PluginFriction(v) + EndStopForce(x, v);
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

  // piston velocity before (v0) and after (v1) MuJoCo's velocity update; over the step
  // the velocity is taken as linear in time and the position as its integral
  const double v1 = AlongActuator(d, out, d->qvel);
  const double dt = m->opt.timestep;
  const double x0 = d->actuator_length[out], v0 = d->actuator_velocity[out];
  const double accel = (v1 - v0) / dt;
  // the acceleration an inner loop measures: this step's qacc along the actuator
  const double a = config_.loop.kind != LoopKind::kNone ? AlongActuator(d, out, d->qacc) : 0;
  AdvanceStates(m, d, s, x0, v0, accel, a, &flags);
  if (std::fabs(x0 + v0 * dt + 0.5 * accel * dt * dt) > 0.5 * config_.stroke) {
    flags |= schema::kFaultEndStop;
  }
  st.faults() = flags;
}

ServoActuator::SpoolSteps ServoActuator::DiscretiseSpoolSteps(double dt) const {
  const double h = dt / config_.substeps;
  return {DiscretiseSpool(config_.valve_omega, config_.valve_damping, h),
          DiscretiseSpool(config_.valve_omega, config_.valve_damping, 0.5 * h)};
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
  plugin.nattribute = static_cast<int>(schema::ServoAttr::kCount);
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
