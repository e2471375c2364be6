#include "servo_actuator.h"

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <utility>
#include <vector>

#include <mujoco/mujoco.h>

#include "attribute_reader.h"
#include "bound_instance.h"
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
    // supply and return lines (line_modes.h)
    "lines", "line_modes", "line_correction", "oil_density", "oil_viscosity",
    "pump_pressure", "tank_pressure",
    "supply1_length", "supply1_diameter", "supply1_bulk_modulus",
    "supply2_length", "supply2_diameter", "supply2_bulk_modulus",
    "supply_accumulator_line_length", "supply_accumulator_line_diameter",
    "supply_accumulator_capacity", "supply_accumulator_precharge",
    "supply_accumulator_polytropic", "supply_hsm_resistance",
    "return1_length", "return1_diameter", "return1_bulk_modulus",
    "return2_length", "return2_diameter", "return2_bulk_modulus",
    "return_accumulator_line_length", "return_accumulator_line_diameter",
    "return_accumulator_capacity", "return_accumulator_precharge",
    "return_accumulator_polytropic", "return_hsm_resistance",
    // inner position loop (inner_controller.h)
    "controller", "controller_rate", "controller_gains", "controller_mass", "controller_g_floor",
    "controller_spool_bandwidth", "controller_reference", "controller_load_site",
    "controller_load_stiffness", "nominal_bulk_modulus", "nominal_flow_coefficient",
    "nominal_leakage_internal", "nominal_supply_pressure", "nominal_return_pressure",
    "nominal_friction_scale",
};

// Whether the instance runs an inner loop (an unknown value is reported by FromModel).
bool HasLoop(const mjModel* m, int instance) {
  const char* text = mj_getPluginConfig(m, instance, "controller");
  const std::string value = (text && text[0]) ? text : "none";
  return value == "nlc" || value == "nlc_valve" || value == "pid_dp";
}

// Reads the line layout; an unknown value counts as "none" here and is reported by FromModel.
LineLayout ReadLayout(const mjModel* m, int instance) {
  const char* text = mj_getPluginConfig(m, instance, "lines");
  const std::string value = (text && text[0]) ? text : "none";
  if (value == "full") return LineLayout::kFull;
  if (value == "close_coupled") return LineLayout::kCloseCoupled;
  return LineLayout::kNone;
}

// Modes per hose section as FromModel reads it (strtod, then checked for an integer there).
int ReadModes(const mjModel* m, int instance) {
  const char* text = mj_getPluginConfig(m, instance, "line_modes");
  if (!(text && text[0])) return 6;
  const double value = std::strtod(text, nullptr);
  return (std::isfinite(value) && value >= 1 && value <= kMaxLineModes) ? static_cast<int>(value) : 1;
}

}  // namespace

int StateSize(const mjModel* m, int instance) {
  const LineLayout layout = ReadLayout(m, instance);
  const int loop = HasLoop(m, instance) ? kControllerStateSize : 0;
  if (layout == LineLayout::kNone) return kStateSize + loop;
  const int modes = ReadModes(m, instance);
  const int per_side = 2 * modes * (layout == LineLayout::kFull ? 2 : 1) + 2;
  return kLineStateOffset + 2 * per_side + loop;
}

std::optional<Config> Config::FromModel(const mjModel* m, int instance, std::string* error) {
  AttributeReader r(m, instance, kPluginName);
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
  const double substeps = r.Read("substeps", "-", 1, false, 1);
  r.Check(substeps == std::floor(substeps) && substeps <= 64,
          "attribute 'substeps' must be an integer in [1, 64]");
  c.substeps = static_cast<int>(substeps);

  const char* layout = mj_getPluginConfig(m, instance, "lines");
  const std::string layout_name = (layout && layout[0]) ? layout : "none";
  r.Check(layout_name == "none" || layout_name == "close_coupled" || layout_name == "full",
          "attribute 'lines' = '" + layout_name +
              "' is not one of the allowed values 'none', 'close_coupled', 'full'");
  LineConfig& lc = c.lines;
  lc.layout = ReadLayout(m, instance);
  if (lc.layout != LineLayout::kNone) {
    const double modes = r.Read("line_modes", "-", 1, false, 6);
    r.Check(modes == std::floor(modes) && modes <= kMaxLineModes,
            "attribute 'line_modes' must be an integer in [1, " + std::to_string(kMaxLineModes) + "]");
    lc.modes = static_cast<int>(modes);
    const char* corr = mj_getPluginConfig(m, instance, "line_correction");
    const std::string correction = (corr && corr[0]) ? corr : "dissipative";
    r.Check(correction == "dissipative" || correction == "none",
            "attribute 'line_correction' = '" + correction +
                "' is not one of the allowed values 'dissipative', 'none'");
    lc.dissipative = correction == "dissipative";
    const double rho = r.Read("oil_density", "kg/m^3", 0, true);
    const double nu = r.Read("oil_viscosity", "m^2/s", 0, true);
    const double pump = r.Read("pump_pressure", "Pa", 0, true, c.source.supply_pressure);
    const double tank = r.Read("tank_pressure", "Pa", 0, false, c.source.return_pressure);
    r.Check(pump > tank, "attribute 'pump_pressure' must exceed 'tank_pressure'");
    auto read_side = [&](const std::string& side, double source, LineSide* out) {
      auto name = [&](const char* suffix) { return side + suffix; };
      auto section = [&](const char* k, double default_bulk) {
        LineSection l;
        l.length = r.Read(name((std::string(k) + "_length").c_str()).c_str(), "m", 0, true);
        l.diameter = r.Read(name((std::string(k) + "_diameter").c_str()).c_str(), "m", 0, true);
        l.bulk_modulus =
            r.Read(name((std::string(k) + "_bulk_modulus").c_str()).c_str(), "Pa", 0, true,
                   default_bulk);
        l.density = rho;
        l.viscosity = nu;
        return l;
      };
      out->section_1 = section("1", c.chambers.bulk_modulus);
      if (lc.layout == LineLayout::kFull) {
        out->section_2 = section("2", c.chambers.bulk_modulus);
      }
      out->branch.length = r.Read(name("_accumulator_line_length").c_str(), "m", 0, true);
      out->branch.diameter = r.Read(name("_accumulator_line_diameter").c_str(), "m", 0, true);
      out->branch.bulk_modulus = c.chambers.bulk_modulus;
      out->branch.density = rho;
      out->branch.viscosity = nu;
      out->accumulator.capacity = r.Read(name("_accumulator_capacity").c_str(), "m^3", 0, true);
      out->accumulator.precharge =
          r.Read(name("_accumulator_precharge").c_str(), "Pa", 0, true);
      out->accumulator.polytropic =
          r.Read(name("_accumulator_polytropic").c_str(), "-", 0, true, 1.4);
      out->hsm_resistance = r.Read(name("_hsm_resistance").c_str(), "Pa s/m^3", 0, false, 0.0);
      out->source_pressure = source;
      r.Check(out->accumulator.precharge <= source,
              "attribute '" + name("_accumulator_precharge") +
                  "' must not exceed the line pressure it is charged to");
    };
    read_side("supply", pump, &lc.supply);
    read_side("return", tank, &lc.ret);
  }

  NominalModel plant;
  plant.area_b = ch.area_b;
  plant.area_t = ch.area_t;
  plant.volume_b = ch.volume_b;
  plant.volume_t = ch.volume_t;
  plant.bulk_modulus = ch.bulk_modulus;
  plant.leak_internal = ch.leak_internal;
  plant.cv = 0;
  for (int k = 0; k < 4; ++k) plant.cv += 0.25 * c.valve_gain * c.orifices.kv[k];  // App. B
  plant.supply_pressure = c.source.supply_pressure;
  plant.return_pressure = c.source.return_pressure;
  plant.friction = c.friction;
  plant.friction_scale = 1;
  plant.valve_gain = c.valve_gain;
  plant.valve_omega = c.valve_omega;
  plant.valve_damping = c.valve_damping;
  c.loop = LoopConfig::FromModel(m, instance, plant, &r);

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
  const int loop_state = m->plugin_statenum[instance] -
                         (config->loop.kind != LoopKind::kNone ? kControllerStateSize : 0);
  std::unique_ptr<ServoActuator> plant(new ServoActuator(
      std::move(*config), actuator, std::move(sensor_adr), m->opt.timestep, loop_state));
  const LineConfig& lc = plant->config_.lines;
  if (lc.layout != LineLayout::kNone) {
    const bool cc = lc.layout == LineLayout::kCloseCoupled;
    SideSystem supply, ret;
    std::string err;
    if (!BuildSide(lc.supply, cc, lc.modes, lc.dissipative, &supply, &err) ||
        !BuildSide(lc.ret, cc, lc.modes, lc.dissipative, &ret, &err)) {
      mju_warning("%s: %s", kPluginName, err.c_str());
      return nullptr;
    }
    if (plant->loop_state_ != kLineStateOffset + supply.n + ret.n) {
      mju_warning("%s: plugin state size %d does not match the line model (%d)", kPluginName,
                  plant->loop_state_, kLineStateOffset + supply.n + ret.n);
      return nullptr;
    }
    const double h = m->opt.timestep / plant->config_.substeps;
    plant->supply_ = DiscretiseLines(supply, h);
    plant->return_ = DiscretiseLines(ret, h);
  }
  return plant;
}

ServoActuator::LinePlant ServoActuator::DiscretiseLines(const SideSystem& sys, double h) {
  LinePlant p;
  p.sys = sys;
  const int n = sys.n;
  std::vector<double> phi_full;
  Discretise(sys, 0.5 * h, &p.phi_half, &p.gam_half);
  Discretise(sys, h, &phi_full, &p.gam_full);
  p.phigam_half.assign(n * 3, 0.0);
  for (int i = 0; i < n; ++i) {
    for (int k = 0; k < n; ++k) {
      for (int j = 0; j < 3; ++j) p.phigam_half[i * 3 + j] += p.phi_half[i * n + k] * p.gam_half[k * 3 + j];
    }
  }
  for (int j = 0; j < 3; ++j) {
    p.cg_full[j] = sys.d[j];
    p.cg_half[j] = sys.d[j];
    p.cpg_half[j] = 0;
    for (int i = 0; i < n; ++i) {
      p.cg_full[j] += sys.c[i] * p.gam_full[i * 3 + j];
      p.cg_half[j] += sys.c[i] * p.gam_half[i * 3 + j];
      p.cpg_half[j] += sys.c[i] * p.phigam_half[i * 3 + j];
    }
  }
  return p;
}

ServoActuator::ServoActuator(Config config, int actuator, std::vector<int> sensor_adr,
                             double timestep, int loop_state)
    : config_(std::move(config)),
      loop_(config_.loop),
      loop_state_(loop_state),
      actuator_(actuator),
      sensor_adr_(std::move(sensor_adr)),
      timestep_(timestep) {
  if (config_.valve_model == ValveModel::kSecondOrder) {
    spool_ = DiscretiseSpoolSteps(timestep_ / config_.substeps);
  }
}

void ServoActuator::Reset(mjtNum* state) const {
  const LineConfig& lc = config_.lines;
  const bool lines = lc.layout != LineLayout::kNone;
  const double ps = lines ? lc.supply.source_pressure : config_.source.supply_pressure;
  const double pr = lines ? lc.ret.source_pressure : config_.source.return_pressure;
  state[0] = 0.5 * (ps + pr + config_.initial_load_pressure);  // Eq 4.19
  state[1] = 0.5 * (ps + pr - config_.initial_load_pressure);  // Eq 4.20
  state[2] = -config_.valve_gain * config_.current_offset;     // spool at rest, zero current
  state[3] = 0;
  state[4] = 0;
  if (config_.loop.kind != LoopKind::kNone) loop_.Reset(state + loop_state_);
  if (!lines) return;
  // lines at rest with the valve closed (Eq 3.15): every pressure equals its source's, the
  // accumulators charged slowly (isothermally) to it from their precharge
  state[5] = ps;
  state[6] = pr;
  state[7] = lc.supply.accumulator.capacity * lc.supply.accumulator.precharge / ps;
  state[8] = lc.ret.accumulator.capacity * lc.ret.accumulator.precharge / pr;
  state[9] = 0;
  state[10] = 0;
  mjtNum* x = state + kLineStateOffset;
  for (const LinePlant* side : {&supply_, &return_}) {
    const double p = side == &supply_ ? ps : pr;
    const double u[3] = {p, p, 0.0};
    std::vector<double> rest;
    RestState(side->sys, u, &rest);
    for (int i = 0; i < side->sys.n; ++i) x[i] = rest[i];
    x += side->sys.n;
  }
}

double ServoActuator::Current(const mjModel* m, const mjData* d, mjtNum* s, int* flags) const {
  double i = d->ctrl[m->actuator_ctrladr[actuator_]];
  if (!std::isfinite(i)) {
    *flags |= kFaultNonFiniteCurrent;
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
    const LoopMeasurement y{d->actuator_length[out], v, a, s[0], s[1], s[2], s[3],
                            loop_.LoadRate(m, d, v)};
    const double t = d->time - m->opt.timestep;  // Advance runs after the time update
    double r[4];
    loop_.Reference(d, t, r);
    i = loop_.Step(t, y, r, i, config_.current_max, config_.current_offset, s + loop_state_);
  }
  i = std::fmin(config_.current_max, std::fmax(-config_.current_max, i));
  return i - config_.current_offset;
}

double ServoActuator::AppliedCurrent(const mjModel* m, const mjData* d, const mjtNum* s) const {
  if (config_.loop.kind != LoopKind::kNone) return s[loop_state_];
  const double i = d->ctrl[m->actuator_ctrladr[actuator_]];
  return std::isfinite(i) ? std::fmin(config_.current_max, std::fmax(-config_.current_max, i)) : 0.0;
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

bool ServoActuator::ImplicitPressureStep(double h, double x, double v, double x_v, bool lines,
                                         double a_s, double b_s, double a_r, double b_r,
                                         PortState* z) const {
  const Chambers& ch = config_.chambers;
  const double tol = 1e-12 * (lines ? config_.lines.supply.source_pressure
                                    : config_.source.supply_pressure);
  const double pb0 = z->p_b, pt0 = z->p_t;
  double u[4] = {z->p_b, z->p_t, z->p_s, z->p_r};
  for (int it = 0; it < 30; ++it) {
    const OrificeFlows f = ComputeOrificeFlows(config_.orifices, x_v, u[0], u[1], u[2], u[3]);
    const PressureRates r = ComputePressureRates(ch, x, v, u[0], u[1], f.q_b(), f.q_t());
    // d(q_b, q_t, q_s, q_r) / d(p_b, p_t, p_s, p_r)
    const double w1 = f.w[0] * f.dr[0], w2 = f.w[1] * f.dr[1], w3 = f.w[2] * f.dr[2],
                 w4 = f.w[3] * f.dr[3];
    const double cl = ch.leak_internal;
    // residuals and Jacobian, rows: bottom, top, supply port, return port
    double res[4], jac[16] = {0};
    res[0] = u[0] - pb0 - h * r.dpb;
    res[1] = u[1] - pt0 - h * r.dpt;
    jac[0] = 1 - h * r.kb * (-w1 - w2 - cl - ch.leak_external_b);
    jac[1] = -h * r.kb * cl;
    jac[4] = -h * r.kt * cl;
    jac[5] = 1 - h * r.kt * (-(w3 + w4) - cl - ch.leak_external_t);
    int n = 2;
    if (lines) {
      n = 4;
      jac[2] = -h * r.kb * w1;
      jac[3] = -h * r.kb * w2;
      jac[6] = -h * r.kt * w4;   // -q_t grows with p_s through orifice 4
      jac[7] = -h * r.kt * w3;   // and falls with p_r through orifice 3
      res[2] = u[2] - a_s - b_s * f.q_s();
      jac[8] = b_s * w1;
      jac[9] = b_s * w4;
      jac[10] = 1 - b_s * (w1 + w4);
      res[3] = u[3] - a_r + b_r * f.q_r();
      jac[12] = b_r * w2;
      jac[13] = b_r * w3;
      jac[15] = 1 - b_r * (w2 + w3);
    }
    // Gaussian elimination with partial pivoting on the n x n block
    double m[16], du[4];
    for (int i = 0; i < n; ++i) {
      for (int j = 0; j < n; ++j) m[i * n + j] = jac[i * 4 + j];
      du[i] = res[i];
    }
    for (int k = 0; k < n; ++k) {
      int piv = k;
      for (int i = k + 1; i < n; ++i) if (std::fabs(m[i * n + k]) > std::fabs(m[piv * n + k])) piv = i;
      if (m[piv * n + k] == 0) return false;
      if (piv != k) {
        for (int j = 0; j < n; ++j) std::swap(m[k * n + j], m[piv * n + j]);
        std::swap(du[k], du[piv]);
      }
      for (int i = k + 1; i < n; ++i) {
        const double fct = m[i * n + k] / m[k * n + k];
        for (int j = k; j < n; ++j) m[i * n + j] -= fct * m[k * n + j];
        du[i] -= fct * du[k];
      }
    }
    double step = 0;
    for (int k = n - 1; k >= 0; --k) {
      for (int j = k + 1; j < n; ++j) du[k] -= m[k * n + j] * du[j];
      du[k] /= m[k * n + k];
      u[k] -= du[k];
      step += std::fabs(du[k]);
    }
    if (!(std::isfinite(u[0]) && std::isfinite(u[1]) && std::isfinite(u[2]) && std::isfinite(u[3]))) {
      return false;
    }
    if (step <= tol) {
      // the flows of the last iterate: the update was below the tolerance
      *z = {u[0], u[1], u[2], u[3], f.q_s(), f.q_r()};
      return true;
    }
  }
  return false;
}

void ServoActuator::PortPressures(const mjtNum* s, double* ps, double* pr) const {
  if (config_.lines.layout != LineLayout::kNone) {
    *ps = s[5];
    *pr = s[6];
  } else {
    config_.source.Pressures(ps, pr);
  }
}

void ServoActuator::ComputeForce(const mjModel* m, mjData* d, int instance) const {
  const mjtNum* s = d->plugin_state + m->plugin_stateadr[instance];
  const int out = m->actuator_outadr[actuator_];
  const double x = d->actuator_length[out], v = d->actuator_velocity[out];
  // The force acts over the whole step, so it uses the chamber pressures predicted at
  // the step's midpoint (an implicit half step from the current state, port pressures
  // held). This makes the hydraulic-mechanical coupling second order; the states
  // themselves are not changed.
  PortState z{s[0], s[1], 0, 0, 0, 0};
  PortPressures(s, &z.p_s, &z.p_r);
  const double half = 0.5 * m->opt.timestep;
  ImplicitPressureStep(half, x + half * v, v, s[2], false, 0, 0, 0, 0, &z);
  const Chambers& ch = config_.chambers;
  d->actuator_force[out] =
      ch.area_b * z.p_b - ch.area_t * z.p_t - config_.friction.Force(v) + EndStopForce(x, v);
}

void ServoActuator::ComputeSensors(const mjModel* m, mjData* d, int instance) const {
  if (sensor_adr_.empty()) return;
  const mjtNum* s = d->plugin_state + m->plugin_stateadr[instance];
  const int out = m->actuator_outadr[actuator_];
  double ps, pr;
  PortPressures(s, &ps, &pr);
  const OrificeFlows q = ComputeOrificeFlows(config_.orifices, s[2], s[0], s[1], ps, pr);
  const Chambers& ch = config_.chambers;
  const double values[kSensorSize] = {
      s[0], s[1], s[2], s[3], ps, pr, q.q_b(), q.q_t(),
      ch.area_b * s[0] - ch.area_t * s[1], config_.friction.Force(d->actuator_velocity[out]),
      AppliedCurrent(m, d, s)};
  for (int adr : sensor_adr_) {
    std::memcpy(d->sensordata + adr, values, sizeof(values));
  }
}

void ServoActuator::Advance(const mjModel* m, mjData* d, int instance) const {
  mjtNum* s = d->plugin_state + m->plugin_stateadr[instance];
  int flags = static_cast<int>(s[4]);
  const int out = m->actuator_outadr[actuator_];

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
    flags |= kFaultEndStop;
  }
  s[4] = flags;
}

void ServoActuator::AdvanceStates(const mjModel* m, mjtNum* s, double x_ss, double x0,
                                  double v0, double accel, int* flags) const {
  auto velocity = [&](double tau) { return v0 + accel * tau; };
  auto position = [&](double tau) { return x0 + v0 * tau + 0.5 * accel * tau * tau; };
  const double dt = m->opt.timestep;
  const int n = config_.substeps;
  const double h = dt / n;
  const bool dynamic = config_.valve_model == ValveModel::kSecondOrder;
  const bool retimed = dt != timestep_;  // timestep changed after the data was made
  const SpoolSteps spool = (dynamic && retimed) ? DiscretiseSpoolSteps(h) : spool_;
  const bool lines = config_.lines.layout != LineLayout::kNone;
  LinePlant supply_retimed, return_retimed;
  if (lines && retimed) {
    supply_retimed = DiscretiseLines(supply_.sys, h);
    return_retimed = DiscretiseLines(return_.sys, h);
  }
  const LinePlant* sides[2] = {retimed ? &supply_retimed : &supply_,
                               retimed ? &return_retimed : &return_};

  double x_v = s[2], v_v = s[3];
  PortState z{s[0], s[1], 0, 0, 0, 0};
  PortPressures(s, &z.p_s, &z.p_r);
  for (int k = 0; k < n; ++k) {
    const double tau = k * h;
    // spool at the substep's midpoint and end (exact for the held current)
    double xv_mid = x_ss, xv_end = x_ss, vv_end = 0;
    if (dynamic) {
      xv_mid = spool.half.phi[0] * x_v + spool.half.phi[1] * v_v + spool.half.gamma[0] * x_ss;
      xv_end = spool.full.phi[0] * x_v + spool.full.phi[1] * v_v + spool.full.gamma[0] * x_ss;
      vv_end = spool.full.phi[2] * x_v + spool.full.phi[3] * v_v + spool.full.gamma[1] * x_ss;
    }
    const double tm = tau + 0.5 * h, te = tau + h;
    // backward Euler over h and over two h/2, Richardson-extrapolated: second order and
    // L-stable, so the stiff orifice dynamics near zero pressure drop stay damped
    PortState full = z, half = z;
    bool ok;
    if (!lines) {
      ok = ImplicitPressureStep(h, position(te), velocity(te), xv_end, false, 0, 0, 0, 0, &full) &&
           ImplicitPressureStep(0.5 * h, position(tm), velocity(tm), xv_mid, false, 0, 0, 0, 0,
                                &half) &&
           ImplicitPressureStep(0.5 * h, position(te), velocity(te), xv_end, false, 0, 0, 0, 0,
                                &half);
    } else {
      ok = StepWithLines(sides, s, h, position(tm), velocity(tm), position(te), velocity(te),
                         xv_mid, xv_end, &full, &half);
    }
    if (ok) {
      z.p_b = 2 * half.p_b - full.p_b;
      z.p_t = 2 * half.p_t - full.p_t;
      z.p_s = 2 * half.p_s - full.p_s;
      z.p_r = 2 * half.p_r - full.p_r;
    } else {
      *flags |= kFaultIntegration;  // pressures held at their last good values
    }
    if (z.p_b < config_.pressure_floor || z.p_t < config_.pressure_floor) {
      *flags |= kFaultCavitation;
      z.p_b = std::fmax(z.p_b, config_.pressure_floor);
      z.p_t = std::fmax(z.p_t, config_.pressure_floor);
    }
    x_v = xv_end;
    v_v = vv_end;
  }
  s[0] = z.p_b;
  s[1] = z.p_t;
  s[2] = x_v;
  s[3] = v_v;
  if (lines) {
    s[5] = z.p_s;
    s[6] = z.p_r;
  }
}

bool ServoActuator::StepWithLines(const LinePlant* const sides[2], mjtNum* s, double h,
                                  double x_mid, double v_mid, double x_end, double v_end,
                                  double xv_mid, double xv_end, PortState* full,
                                  PortState* half) const {
  // Each side's line system is linear with inputs (p_src, p_gas, q_v) held over a step, so
  // its valve-port pressure at the end of a step is affine in the held valve flow q_v:
  // p_valve = a + b q_v. The chambers and both ports are solved together for that flow.
  const LineConfig& lc = config_.lines;
  const LineSide* cfg[2] = {&lc.supply, &lc.ret};
  mjtNum* x[2];
  x[0] = s + kLineStateOffset;
  x[1] = x[0] + sides[0]->sys.n;
  double p_src[2], p_gas[2], a_full[2], a_h1[2], c_y2[2], b_full[2], b_half[2];
  // free responses over h/2 and h; fixed-size, so the step allocates nothing
  double y1[2][kMaxSideStates], y2[2][kMaxSideStates];
  for (int k = 0; k < 2; ++k) {
    const LinePlant& p = *sides[k];
    const int n = p.sys.n;
    const Accumulator& acc = cfg[k]->accumulator;
    p_src[k] = cfg[k]->source_pressure;
    // gas pressure (Eq 3.33) at the gas volume predicted for the substep's midpoint from
    // the flow into the accumulator now, so the gas coupling is second order too
    double q_acc = 0;
    for (int i = 0; i < n; ++i) q_acc += p.sys.c[2 * n + i] * x[k][i];
    const double v_charged = acc.capacity * acc.precharge / p_src[k];
    p_gas[k] = p_src[k] * std::pow(v_charged / (s[7 + k] - 0.5 * h * q_acc), acc.polytropic);
    for (int i = 0; i < n; ++i) {
      double v = 0;
      for (int j = 0; j < n; ++j) v += p.phi_half[i * n + j] * x[k][j];
      y1[k][i] = v;
    }
    for (int i = 0; i < n; ++i) {
      double v = 0;
      for (int j = 0; j < n; ++j) v += p.phi_half[i * n + j] * y1[k][j];
      y2[k][i] = v;
    }
    double c_y1 = 0;
    c_y2[k] = 0;
    for (int i = 0; i < n; ++i) {
      c_y1 += p.sys.c[i] * y1[k][i];
      c_y2[k] += p.sys.c[i] * y2[k][i];
    }
    a_full[k] = c_y2[k] + p.cg_full[0] * p_src[k] + p.cg_full[1] * p_gas[k];
    a_h1[k] = c_y1 + p.cg_half[0] * p_src[k] + p.cg_half[1] * p_gas[k];
    b_full[k] = p.cg_full[2];
    b_half[k] = p.cg_half[2];
  }
  // the return side's flow input is toward the valve: q_v = -q_r
  if (!ImplicitPressureStep(h, x_end, v_end, xv_end, true, a_full[0], b_full[0], a_full[1],
                            b_full[1], full)) {
    return false;
  }
  if (!ImplicitPressureStep(0.5 * h, x_mid, v_mid, xv_mid, true, a_h1[0], b_half[0], a_h1[1],
                            b_half[1], half)) {
    return false;
  }
  const double q1[2] = {half->q_s, -half->q_r};
  double a_h2[2];
  for (int k = 0; k < 2; ++k) {
    const LinePlant& p = *sides[k];
    a_h2[k] = c_y2[k] + p.cpg_half[0] * p_src[k] + p.cpg_half[1] * p_gas[k] + p.cpg_half[2] * q1[k] +
              p.cg_half[0] * p_src[k] + p.cg_half[1] * p_gas[k];
  }
  if (!ImplicitPressureStep(0.5 * h, x_end, v_end, xv_end, true, a_h2[0], b_half[0], a_h2[1],
                            b_half[1], half)) {
    return false;
  }
  // line states, extrapolated like the pressures; accumulator gas and source volumes by
  // the trapezoidal rule on the (state) flows q_src and q_acc
  const double qf[2] = {full->q_s, -full->q_r}, q2[2] = {half->q_s, -half->q_r};
  for (int k = 0; k < 2; ++k) {
    const LinePlant& p = *sides[k];
    const int n = p.sys.n;
    double src0 = 0, acc0 = 0, src1 = 0, acc1 = 0;
    for (int i = 0; i < n; ++i) {
      src0 += p.sys.c[n + i] * x[k][i];
      acc0 += p.sys.c[2 * n + i] * x[k][i];
    }
    for (int i = 0; i < n; ++i) {
      const double* gf = &p.gam_full[i * 3];
      const double* gh = &p.gam_half[i * 3];
      const double* pg = &p.phigam_half[i * 3];
      const double xf = y2[k][i] + gf[0] * p_src[k] + gf[1] * p_gas[k] + gf[2] * qf[k];
      const double xh = y2[k][i] + pg[0] * p_src[k] + pg[1] * p_gas[k] + pg[2] * q1[k] +
                        gh[0] * p_src[k] + gh[1] * p_gas[k] + gh[2] * q2[k];
      x[k][i] = 2 * xh - xf;
      src1 += p.sys.c[n + i] * x[k][i];
      acc1 += p.sys.c[2 * n + i] * x[k][i];
    }
    s[7 + k] -= 0.5 * h * (acc0 + acc1);  // V_gas' = -q_acc
    const double delivered = 0.5 * h * (src0 + src1);
    s[9 + k] += k == 0 ? delivered : -delivered;  // pump out; tank in (flow toward valve < 0)
  }
  return true;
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
  plugin.nstate = +[](const mjModel* m, int instance) { return StateSize(m, instance); };
  plugin.nsensordata = +[](const mjModel* m, int instance, int sensor_id) {
    return kSensorSize;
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
