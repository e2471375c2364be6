#include "servo_actuator.h"

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <utility>
#include <vector>

#include <mujoco/mujoco.h>

#include "servovalve.h"

namespace roadsim::hydraulics {
namespace {

constexpr char kPluginName[] = "roadsim.servoactuator";

// Every attribute the plugin accepts; the compiler refuses any other key.
const char* const kAttributes[] = {
    "area_bottom", "area_top", "volume_bottom", "volume_top", "bulk_modulus",
    "leakage_internal", "leakage_external_bottom", "leakage_external_top",
    "valve_model", "valve_gain", "valve_frequency", "valve_damping",
    "kv1", "kv2", "kv3", "kv4", "lap1", "lap2", "lap3", "lap4", "transition_pressure",
    "current_max", "current_offset", "supply_pressure", "return_pressure",
    "stroke", "endstop_stiffness", "endstop_damping",
    "friction_viscous_up", "friction_viscous_down", "friction_coulomb_up",
    "friction_coulomb_down", "friction_static_up", "friction_static_down",
    "friction_stribeck_velocity_up", "friction_stribeck_velocity_down",
    "friction_smoothing", "pressure_floor", "initial_load_pressure", "substeps",
};

// Reads numeric attributes and records the first violation as a readable message.
class AttributeReader {
 public:
  AttributeReader(const mjModel* m, int instance) : m_(m), instance_(instance) {}

  // value > lo (strict) or value >= lo; a missing attribute takes fallback if given.
  double Read(const char* name, const char* unit, double lo, bool strict,
              std::optional<double> fallback = std::nullopt) {
    const char* text = mj_getPluginConfig(m_, instance_, name);
    if (text == nullptr || text[0] == '\0') {
      if (fallback.has_value()) return *fallback;
      Fail(name, "is required", lo, strict, unit);
      return 0;
    }
    char* end = nullptr;
    const double value = std::strtod(text, &end);
    while (end && (*end == ' ' || *end == '\t')) ++end;
    if (end == text || (end && *end != '\0') || !std::isfinite(value)) {
      Fail(name, (std::string("= '") + text + "' is not a finite number").c_str(), lo, strict,
           unit);
      return 0;
    }
    if (strict ? !(value > lo) : !(value >= lo)) {
      Fail(name, (std::string("= ") + text + " is out of range").c_str(), lo, strict, unit);
    }
    return value;
  }

  // Any finite value.
  double ReadAny(const char* name, const char* unit, double fallback) {
    return Read(name, unit, -HUGE_VAL, false, fallback);
  }

  void Check(bool condition, const std::string& message) {
    if (!condition && error_.empty()) error_ = Prefix() + message;
  }

  const std::string& error() const { return error_; }

 private:
  std::string Prefix() const {
    const char* name = mj_id2name(m_, mjOBJ_PLUGIN, instance_);
    return std::string(kPluginName) + " instance '" + (name ? name : std::to_string(instance_)) +
           "': ";
  }

  void Fail(const char* name, const char* what, double lo, bool strict, const char* unit) {
    if (!error_.empty()) return;
    char range[96];
    if (std::isinf(lo)) {
      std::snprintf(range, sizeof(range), "any finite value [%s]", unit);
    } else {
      std::snprintf(range, sizeof(range), "%s %g [%s]", strict ? ">" : ">=", lo, unit);
    }
    error_ = Prefix() + "attribute '" + name + "' " + what + "; allowed: " + range;
  }

  const mjModel* m_;
  int instance_;
  std::string error_;
};

}  // namespace

std::optional<Config> Config::FromModel(const mjModel* m, int instance, std::string* error) {
  AttributeReader r(m, instance);
  Config c;
  Chambers& ch = c.chambers;
  ch.area_b = r.Read("area_bottom", "m^2", 0, true);
  ch.area_t = r.Read("area_top", "m^2", 0, true);
  ch.volume_b = r.Read("volume_bottom", "m^3", 0, true);
  ch.volume_t = r.Read("volume_top", "m^3", 0, true);
  ch.bulk_modulus = r.Read("bulk_modulus", "Pa", 0, true);
  ch.leak_internal = r.Read("leakage_internal", "m^3/(s Pa)", 0, false, 0.0);
  ch.leak_external_b = r.Read("leakage_external_bottom", "m^3/(s Pa)", 0, false, 0.0);
  ch.leak_external_t = r.Read("leakage_external_top", "m^3/(s Pa)", 0, false, 0.0);

  const char* model = mj_getPluginConfig(m, instance, "valve_model");
  const std::string valve_model = (model && model[0]) ? model : "second_order";
  r.Check(valve_model == "second_order" || valve_model == "static",
          "attribute 'valve_model' = '" + valve_model +
              "' is not one of the allowed values 'second_order', 'static'");
  c.valve_model = valve_model == "static" ? ValveModel::kStatic : ValveModel::kSecondOrder;
  c.valve_gain = r.Read("valve_gain", "m/A", 0, true);
  if (c.valve_model == ValveModel::kSecondOrder) {
    c.valve_omega = 2 * M_PI * r.Read("valve_frequency", "Hz", 0, true);
    c.valve_damping = r.Read("valve_damping", "-", 0, true);
  } else {
    c.valve_omega = 0;
    c.valve_damping = 0;
  }

  const char* kv_names[4] = {"kv1", "kv2", "kv3", "kv4"};
  const char* lap_names[4] = {"lap1", "lap2", "lap3", "lap4"};
  for (int k = 0; k < 4; ++k) {
    c.orifices.kv[k] = r.Read(kv_names[k], "m^2/(s sqrt(Pa))", 0, true);
    c.orifices.lap[k] = r.ReadAny(lap_names[k], "m", 0.0);
  }
  c.orifices.transition_pressure = r.Read("transition_pressure", "Pa", 0, true, 1e4);

  c.current_max = r.Read("current_max", "A", 0, true);
  c.current_offset = r.ReadAny("current_offset", "A", 0.0);
  c.source.supply_pressure = r.Read("supply_pressure", "Pa", 0, true);
  c.source.return_pressure = r.Read("return_pressure", "Pa", 0, false);
  r.Check(c.source.supply_pressure > c.source.return_pressure,
          "attribute 'supply_pressure' must exceed 'return_pressure' (p_S > p_R)");

  c.stroke = r.Read("stroke", "m", 0, true);
  ch.half_stroke = 0.5 * c.stroke;
  r.Check(ch.volume_b - ch.area_b * ch.half_stroke > 0,
          "attribute 'volume_bottom' must exceed area_bottom * stroke / 2 (positive dead volume "
          "at the lower stop)");
  r.Check(ch.volume_t - ch.area_t * ch.half_stroke > 0,
          "attribute 'volume_top' must exceed area_top * stroke / 2 (positive dead volume at "
          "the upper stop)");
  c.endstop_stiffness = r.Read("endstop_stiffness", "N/m", 0, true, 1e8);
  c.endstop_damping = r.Read("endstop_damping", "N s/m", 0, false, 2e4);

  Friction& f = c.friction;
  f.up.viscous = r.Read("friction_viscous_up", "N s/m", 0, false, 0.0);
  f.down.viscous = r.Read("friction_viscous_down", "N s/m", 0, false, 0.0);
  f.up.coulomb = r.Read("friction_coulomb_up", "N", 0, false, 0.0);
  f.down.coulomb = r.Read("friction_coulomb_down", "N", 0, false, 0.0);
  f.up.static_ = r.Read("friction_static_up", "N", 0, false, f.up.coulomb);
  f.down.static_ = r.Read("friction_static_down", "N", 0, false, f.down.coulomb);
  f.up.stribeck_velocity = r.Read("friction_stribeck_velocity_up", "m/s", 0, false, 0.0);
  f.down.stribeck_velocity = r.Read("friction_stribeck_velocity_down", "m/s", 0, false, 0.0);
  f.smoothing = r.Read("friction_smoothing", "s/m", 0, false, 300.0);

  c.pressure_floor = r.Read("pressure_floor", "Pa", 0, false, 0.0);
  r.Check(c.pressure_floor < c.source.return_pressure || c.source.return_pressure == 0,
          "attribute 'pressure_floor' must lie below 'return_pressure'");
  const double span = c.source.supply_pressure - c.source.return_pressure;
  c.initial_load_pressure = r.ReadAny("initial_load_pressure", "Pa", 0.0);
  r.Check(std::fabs(c.initial_load_pressure) < span,
          "attribute 'initial_load_pressure' must lie in (-(p_S - p_R), p_S - p_R)");
  const double substeps = r.Read("substeps", "-", 1, false, 2);
  r.Check(substeps == std::floor(substeps) && substeps <= 64,
          "attribute 'substeps' must be an integer in [1, 64]");
  c.substeps = static_cast<int>(substeps);

  if (!r.error().empty()) {
    *error = r.error();
    return std::nullopt;
  }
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
        mju_warning("%s: instance %d drives more than one actuator", kPluginName, instance);
        return nullptr;
      }
      actuator = i;
    }
  }
  if (actuator == -1) {
    mju_warning("%s: no actuator uses instance %d", kPluginName, instance);
    return nullptr;
  }
  if (m->actuator_outnum[actuator] != 1 || m->actuator_ctrlnum[actuator] != 1) {
    mju_warning("%s: actuator %d needs a single-output transmission and one control",
                kPluginName, actuator);
    return nullptr;
  }
  if (m->actuator_trntype[actuator] == mjTRN_JOINT) {
    const int body = m->jnt_bodyid[m->actuator_trnid[2 * actuator]];
    if (!(m->body_subtreemass[body] > 0)) {
      mju_warning("%s: the moving mass driven by actuator %d must be > 0 kg", kPluginName,
                  actuator);
      return nullptr;
    }
  }
  std::vector<int> sensor_adr;
  for (int s = 0; s < m->nsensor; ++s) {
    if (m->sensor_type[s] == mjSENS_PLUGIN && m->sensor_plugin[s] == instance) {
      sensor_adr.push_back(m->sensor_adr[s]);
    }
  }
  return std::unique_ptr<ServoActuator>(
      new ServoActuator(std::move(*config), actuator, std::move(sensor_adr), m->opt.timestep));
}

ServoActuator::ServoActuator(Config config, int actuator, std::vector<int> sensor_adr,
                             double timestep)
    : config_(std::move(config)),
      actuator_(actuator),
      sensor_adr_(std::move(sensor_adr)),
      timestep_(timestep) {
  if (config_.valve_model == ValveModel::kSecondOrder) {
    spool_ = DiscretiseSpoolSteps(timestep_ / config_.substeps);
  }
}

void ServoActuator::Reset(mjtNum* state) const {
  const double ps = config_.source.supply_pressure, pr = config_.source.return_pressure;
  state[0] = 0.5 * (ps + pr + config_.initial_load_pressure);  // Eq 4.19
  state[1] = 0.5 * (ps + pr - config_.initial_load_pressure);  // Eq 4.20
  state[2] = -config_.valve_gain * config_.current_offset;     // spool at rest, zero current
  state[3] = 0;
  state[4] = 0;
}

double ServoActuator::Current(const mjModel* m, const mjData* d, int* flags) const {
  double i = d->ctrl[m->actuator_ctrladr[actuator_]];
  if (!std::isfinite(i)) {
    *flags |= kFaultNonFiniteCurrent;
    i = 0;
  }
  i = std::fmin(config_.current_max, std::fmax(-config_.current_max, i));
  return i - config_.current_offset;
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

bool ServoActuator::ImplicitPressureStep(double h, double x, double v, double x_v, double ps,
                                         double pr, double* p_b, double* p_t) const {
  const double pb0 = *p_b, pt0 = *p_t, tol = 1e-12 * ps;
  double pb = pb0, pt = pt0;
  for (int it = 0; it < 30; ++it) {
    const PortFlows q = ComputePortFlows(config_.orifices, x_v, pb, pt, ps, pr);
    const PressureRates r =
        ComputePressureRates(config_.chambers, x, v, pb, pt, q.q_b, q.dqb_dpb, q.q_t, q.dqt_dpt);
    const double rb = pb - pb0 - h * r.dpb, rt = pt - pt0 - h * r.dpt;
    const double a = 1 - h * r.j[0], b = -h * r.j[1], c = -h * r.j[2], e = 1 - h * r.j[3];
    const double det = a * e - b * c;
    const double db = (e * rb - b * rt) / det, dt = (a * rt - c * rb) / det;
    pb -= db;
    pt -= dt;
    if (!(std::isfinite(pb) && std::isfinite(pt))) return false;
    if (std::fabs(db) + std::fabs(dt) <= tol) {
      *p_b = pb;
      *p_t = pt;
      return true;
    }
  }
  return false;
}

void ServoActuator::ComputeForce(const mjModel* m, mjData* d, int instance) const {
  const mjtNum* s = d->plugin_state + m->plugin_stateadr[instance];
  const int out = m->actuator_outadr[actuator_];
  const double x = d->actuator_length[out], v = d->actuator_velocity[out];
  // The force acts over the whole step, so it uses the chamber pressures predicted at
  // the step's midpoint (an implicit half step from the current state). This makes the
  // hydraulic-mechanical coupling second order; the states themselves are not changed.
  double ps, pr;
  config_.source.Pressures(&ps, &pr);
  const double half = 0.5 * m->opt.timestep;
  double p_b = s[0], p_t = s[1];
  ImplicitPressureStep(half, x + half * v, v, s[2], ps, pr, &p_b, &p_t);
  const Chambers& ch = config_.chambers;
  d->actuator_force[out] =
      ch.area_b * p_b - ch.area_t * p_t - config_.friction.Force(v) + EndStopForce(x, v);
}

void ServoActuator::ComputeSensors(const mjModel* m, mjData* d, int instance) const {
  if (sensor_adr_.empty()) return;
  const mjtNum* s = d->plugin_state + m->plugin_stateadr[instance];
  const int out = m->actuator_outadr[actuator_];
  double ps, pr;
  config_.source.Pressures(&ps, &pr);
  const PortFlows q = ComputePortFlows(config_.orifices, s[2], s[0], s[1], ps, pr);
  const Chambers& ch = config_.chambers;
  const double values[kSensorSize] = {
      s[0], s[1], s[2], s[3], ps, pr, q.q_b, q.q_t,
      ch.area_b * s[0] - ch.area_t * s[1], config_.friction.Force(d->actuator_velocity[out])};
  for (int adr : sensor_adr_) {
    std::memcpy(d->sensordata + adr, values, sizeof(values));
  }
}

void ServoActuator::Advance(const mjModel* m, mjData* d, int instance) const {
  mjtNum* s = d->plugin_state + m->plugin_stateadr[instance];
  int flags = static_cast<int>(s[4]);
  const int out = m->actuator_outadr[actuator_];

  // valve current, held over the step; its steady spool position
  const double x_ss = config_.valve_gain * Current(m, d, &flags);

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
  auto velocity = [&](double tau) { return v0 + accel * tau; };
  auto position = [&](double tau) { return x0 + v0 * tau + 0.5 * accel * tau * tau; };

  const int n = config_.substeps;
  const double h = dt / n;
  const bool dynamic = config_.valve_model == ValveModel::kSecondOrder;
  const SpoolSteps spool = (dynamic && dt != timestep_) ? DiscretiseSpoolSteps(h) : spool_;

  double ps, pr;
  config_.source.Pressures(&ps, &pr);
  double x_v = s[2], v_v = s[3], p_b = s[0], p_t = s[1];
  for (int k = 0; k < n; ++k) {
    const double tau = k * h;
    // spool at the substep's midpoint and end (exact for the held current)
    double xv_mid = x_ss, xv_end = x_ss, vv_end = 0;
    if (dynamic) {
      xv_mid = spool.half.phi[0] * x_v + spool.half.phi[1] * v_v + spool.half.gamma[0] * x_ss;
      xv_end = spool.full.phi[0] * x_v + spool.full.phi[1] * v_v + spool.full.gamma[0] * x_ss;
      vv_end = spool.full.phi[2] * x_v + spool.full.phi[3] * v_v + spool.full.gamma[1] * x_ss;
    }
    // backward Euler over h and over two h/2, Richardson-extrapolated: second order and
    // L-stable, so the stiff orifice dynamics near zero pressure drop stay damped
    double pb_full = p_b, pt_full = p_t, pb_half = p_b, pt_half = p_t;
    const double tm = tau + 0.5 * h, te = tau + h;
    const bool ok =
        ImplicitPressureStep(h, position(te), velocity(te), xv_end, ps, pr, &pb_full, &pt_full) &&
        ImplicitPressureStep(0.5 * h, position(tm), velocity(tm), xv_mid, ps, pr, &pb_half,
                             &pt_half) &&
        ImplicitPressureStep(0.5 * h, position(te), velocity(te), xv_end, ps, pr, &pb_half,
                             &pt_half);
    if (ok) {
      p_b = 2 * pb_half - pb_full;
      p_t = 2 * pt_half - pt_full;
    } else {
      flags |= kFaultIntegration;  // pressures held at their last good values
    }
    if (p_b < config_.pressure_floor || p_t < config_.pressure_floor) {
      flags |= kFaultCavitation;
      p_b = std::fmax(p_b, config_.pressure_floor);
      p_t = std::fmax(p_t, config_.pressure_floor);
    }
    x_v = xv_end;
    v_v = vv_end;
  }
  if (std::fabs(position(dt)) > 0.5 * config_.stroke) flags |= kFaultEndStop;

  s[0] = p_b;
  s[1] = p_t;
  s[2] = x_v;
  s[3] = v_v;
  s[4] = flags;
}

ServoActuator::SpoolSteps ServoActuator::DiscretiseSpoolSteps(double h) const {
  return {DiscretiseSpool(config_.valve_omega, config_.valve_damping, h),
          DiscretiseSpool(config_.valve_omega, config_.valve_damping, 0.5 * h)};
}

void ServoActuator::RegisterPlugin() {
  mjpPlugin plugin;
  mjp_defaultPlugin(&plugin);
  plugin.name = kPluginName;
  plugin.capabilityflags |= mjPLUGIN_ACTUATOR | mjPLUGIN_SENSOR;
  plugin.needstage = mjSTAGE_VEL;
  plugin.nattribute = sizeof(kAttributes) / sizeof(kAttributes[0]);
  plugin.attributes = kAttributes;
  plugin.nstate = +[](const mjModel* m, int instance) { return kStateSize; };
  plugin.nsensordata = +[](const mjModel* m, int instance, int sensor_id) {
    return kSensorSize;
  };
  plugin.init = +[](const mjModel* m, mjData* d, int instance) {
    std::unique_ptr<ServoActuator> actuator = ServoActuator::Create(m, instance);
    if (actuator == nullptr) return -1;
    d->plugin_data[instance] = reinterpret_cast<uintptr_t>(actuator.release());
    return 0;
  };
  plugin.destroy = +[](mjData* d, int instance) {
    delete reinterpret_cast<ServoActuator*>(d->plugin_data[instance]);
    d->plugin_data[instance] = 0;
  };
  plugin.reset = +[](const mjModel* m, mjtNum* plugin_state, void* plugin_data, int instance) {
    reinterpret_cast<const ServoActuator*>(plugin_data)->Reset(plugin_state);
  };
  plugin.compute = +[](const mjModel* m, mjData* d, int instance, int capability_bit) {
    const auto* actuator = reinterpret_cast<const ServoActuator*>(d->plugin_data[instance]);
    if (capability_bit & mjPLUGIN_ACTUATOR) actuator->ComputeForce(m, d, instance);
    if (capability_bit & mjPLUGIN_SENSOR) actuator->ComputeSensors(m, d, instance);
  };
  plugin.advance = +[](const mjModel* m, mjData* d, int instance) {
    reinterpret_cast<const ServoActuator*>(d->plugin_data[instance])->Advance(m, d, instance);
  };
  mjp_registerPlugin(&plugin);
}

}  // namespace roadsim::hydraulics
