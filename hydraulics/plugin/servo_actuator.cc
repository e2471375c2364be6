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
  f.smoothing = r.Read("friction_smoothing", "s/m", 0, false, 1e3);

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
    spool_ = DiscretiseSpool(config_.valve_omega, config_.valve_damping,
                             timestep_ / config_.substeps);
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

void ServoActuator::ComputeForce(const mjModel* m, mjData* d, int instance) const {
  const mjtNum* s = d->plugin_state + m->plugin_stateadr[instance];
  const int out = m->actuator_outadr[actuator_];
  const double x = d->actuator_length[out], v = d->actuator_velocity[out];
  const Chambers& ch = config_.chambers;
  d->actuator_force[out] = ch.area_b * s[0] - ch.area_t * s[1] - config_.friction.Force(v) +
                           EndStopForce(x, v);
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

  // piston velocity after MuJoCo's velocity update, and the position it implies
  double v1 = 0;
  const int adr = d->moment_rowadr[out];
  for (int j = 0; j < d->moment_rownnz[out]; ++j) {
    v1 += d->actuator_moment[adr + j] * d->qvel[d->moment_colind[adr + j]];
  }
  const double dt = m->opt.timestep;
  const double x0 = d->actuator_length[out];
  const int n = config_.substeps;
  const double h = dt / n;
  const SpoolStep spool = (config_.valve_model == ValveModel::kSecondOrder && dt != timestep_)
                              ? DiscretiseSpool(config_.valve_omega, config_.valve_damping, h)
                              : spool_;

  double ps, pr;
  config_.source.Pressures(&ps, &pr);
  const double tol = 1e-12 * ps;
  double x_v = s[2], v_v = s[3], p_b = s[0], p_t = s[1];
  for (int k = 1; k <= n; ++k) {
    if (config_.valve_model == ValveModel::kSecondOrder) {
      const double xn = spool.phi[0] * x_v + spool.phi[1] * v_v + spool.gamma[0] * x_ss;
      v_v = spool.phi[2] * x_v + spool.phi[3] * v_v + spool.gamma[1] * x_ss;
      x_v = xn;
    } else {
      x_v = x_ss;
      v_v = 0;
    }
    const double x = x0 + (k * h) * v1;

    // backward Euler on (p_b, p_t), Newton on the 2x2 residual
    const double pb0 = p_b, pt0 = p_t;
    bool converged = false;
    for (int it = 0; it < 30 && !converged; ++it) {
      const PortFlows q = ComputePortFlows(config_.orifices, x_v, p_b, p_t, ps, pr);
      const PressureRates r = ComputePressureRates(config_.chambers, x, v1, p_b, p_t, q.q_b,
                                                   q.dqb_dpb, q.q_t, q.dqt_dpt);
      const double rb = p_b - pb0 - h * r.dpb, rt = p_t - pt0 - h * r.dpt;
      const double a = 1 - h * r.j[0], b = -h * r.j[1], c = -h * r.j[2], e = 1 - h * r.j[3];
      const double det = a * e - b * c;
      const double db = (e * rb - b * rt) / det, dt_ = (a * rt - c * rb) / det;
      p_b -= db;
      p_t -= dt_;
      converged = std::fabs(db) + std::fabs(dt_) <= tol;
    }
    if (!converged || !std::isfinite(p_b) || !std::isfinite(p_t)) {
      flags |= kFaultIntegration;
      p_b = pb0;
      p_t = pt0;
    }
    if (p_b < config_.pressure_floor || p_t < config_.pressure_floor) {
      flags |= kFaultCavitation;
      p_b = std::fmax(p_b, config_.pressure_floor);
      p_t = std::fmax(p_t, config_.pressure_floor);
    }
  }
  const double x1 = x0 + dt * v1;
  if (std::fabs(x1) > 0.5 * config_.stroke) flags |= kFaultEndStop;

  s[0] = p_b;
  s[1] = p_t;
  s[2] = x_v;
  s[3] = v_v;
  s[4] = flags;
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
