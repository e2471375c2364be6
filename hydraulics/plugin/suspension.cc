#include "suspension.h"

#include <cmath>
#include <cstdlib>
#include <cstring>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include <mujoco/mujoco.h>

#include "bound_instance.h"

namespace roadsim::hydraulics {
namespace {

constexpr char kPluginName[] = "roadsim.suspension";
const char* const kAttributes[] = {"body_site", "axle_site", "reference", "spring", "damper"};
constexpr int kSensorSize = 3;

// Parses "x1 y1 x2 y2 ..." with x strictly increasing; empty text gives an empty table.
bool ParseTable(const char* text, const char* name, Table* table, std::string* error) {
  table->x.clear();
  table->y.clear();
  if (text == nullptr || text[0] == '\0') return true;
  std::istringstream in(text);
  std::vector<double> v;
  std::string token;
  while (in >> token) {
    char* end = nullptr;
    const double value = std::strtod(token.c_str(), &end);
    if (end == token.c_str() || *end != '\0' || !std::isfinite(value)) {
      *error = std::string("attribute '") + name + "': '" + token + "' is not a finite number";
      return false;
    }
    v.push_back(value);
  }
  if (v.size() < 4 || v.size() % 2 != 0) {
    *error = std::string("attribute '") + name +
             "' needs pairs 'x1 y1 x2 y2 ...', at least two points";
    return false;
  }
  for (size_t k = 0; k < v.size(); k += 2) {
    if (k > 0 && !(v[k] > v[k - 2])) {
      *error = std::string("attribute '") + name + "': x values must increase";
      return false;
    }
    table->x.push_back(v[k]);
    table->y.push_back(v[k + 1]);
  }
  return true;
}

}  // namespace

double Table::operator()(double v) const {
  if (x.empty()) return 0;
  size_t k = 1;
  while (k + 1 < x.size() && v > x[k]) ++k;  // segment [k-1, k], end segments extrapolate
  const double w = (v - x[k - 1]) / (x[k] - x[k - 1]);
  return y[k - 1] + w * (y[k] - y[k - 1]);
}

std::unique_ptr<Suspension> Suspension::Create(const mjModel* m, int instance) {
  const char* name = mj_id2name(m, mjOBJ_PLUGIN, instance);
  const std::string prefix = std::string(kPluginName) + " instance '" + (name ? name : "") + "': ";
  auto site = [&](const char* attr) {
    const char* text = mj_getPluginConfig(m, instance, attr);
    return (text && text[0]) ? mj_name2id(m, mjOBJ_SITE, text) : -1;
  };
  const int body_site = site("body_site"), axle_site = site("axle_site");
  if (body_site < 0 || axle_site < 0) {
    mju_warning("%sattributes 'body_site' and 'axle_site' must name sites of the model",
                prefix.c_str());
    return nullptr;
  }
  const char* ref_text = mj_getPluginConfig(m, instance, "reference");
  char* end = nullptr;
  const double reference = ref_text ? std::strtod(ref_text, &end) : NAN;
  if (!ref_text || end == ref_text || !std::isfinite(reference)) {
    mju_warning("%sattribute 'reference' is required: (z_axle - z_body) at zero compression [m]",
                prefix.c_str());
    return nullptr;
  }
  Table spring, damper;
  std::string error;
  if (!ParseTable(mj_getPluginConfig(m, instance, "spring"), "spring", &spring, &error) ||
      !ParseTable(mj_getPluginConfig(m, instance, "damper"), "damper", &damper, &error)) {
    mju_warning("%s%s", prefix.c_str(), error.c_str());
    return nullptr;
  }
  if (spring.x.empty()) {
    mju_warning("%sattribute 'spring' is required", prefix.c_str());
    return nullptr;
  }
  std::vector<int> sensor_adr;
  for (int s = 0; s < m->nsensor; ++s) {
    if (m->sensor_type[s] == mjSENS_PLUGIN && m->sensor_plugin[s] == instance) {
      sensor_adr.push_back(m->sensor_adr[s]);
    }
  }
  return std::unique_ptr<Suspension>(new Suspension(body_site, axle_site, reference,
                                                    std::move(spring), std::move(damper),
                                                    std::move(sensor_adr)));
}

Suspension::Suspension(int body_site, int axle_site, double reference, Table spring,
                       Table damper, std::vector<int> sensor_adr)
    : body_site_(body_site),
      axle_site_(axle_site),
      reference_(reference),
      spring_(std::move(spring)),
      damper_(std::move(damper)),
      sensor_adr_(std::move(sensor_adr)) {}

void Suspension::Kinematics(const mjModel* m, const mjData* d, double* delta,
                            double* rate) const {
  mjtNum vel_b[6], vel_a[6];
  mj_objectVelocity(m, d, mjOBJ_SITE, body_site_, vel_b, 0);
  mj_objectVelocity(m, d, mjOBJ_SITE, axle_site_, vel_a, 0);
  *delta = (d->site_xpos[3 * axle_site_ + 2] - d->site_xpos[3 * body_site_ + 2]) - reference_;
  *rate = vel_a[5] - vel_b[5];  // linear z velocities
}

void Suspension::Compute(const mjModel* m, mjData* d, int instance) const {
  double delta, rate;
  Kinematics(m, d, &delta, &rate);
  const double force = spring_(delta) + damper_(rate);
  mjtNum up[3] = {0, 0, force}, down[3] = {0, 0, -force}, zero[3] = {0, 0, 0};
  mj_applyFT(m, d, up, zero, d->site_xpos + 3 * body_site_, m->site_bodyid[body_site_],
             d->qfrc_passive);
  mj_applyFT(m, d, down, zero, d->site_xpos + 3 * axle_site_, m->site_bodyid[axle_site_],
             d->qfrc_passive);
}

void Suspension::Sense(const mjModel* m, mjData* d, int instance) const {
  if (sensor_adr_.empty()) return;
  double delta, rate;
  Kinematics(m, d, &delta, &rate);
  const double values[kSensorSize] = {delta, rate, spring_(delta) + damper_(rate)};
  for (int adr : sensor_adr_) std::memcpy(d->sensordata + adr, values, sizeof(values));
}

void Suspension::RegisterPlugin() {
  mjpPlugin plugin;
  mjp_defaultPlugin(&plugin);
  plugin.name = kPluginName;
  plugin.capabilityflags |= mjPLUGIN_PASSIVE | mjPLUGIN_SENSOR;
  plugin.needstage = mjSTAGE_VEL;
  plugin.nsensordata = +[](const mjModel* m, int instance, int sensor_id) { return kSensorSize; };
  plugin.nattribute = sizeof(kAttributes) / sizeof(kAttributes[0]);
  plugin.attributes = kAttributes;
  plugin.nstate = +[](const mjModel* m, int instance) { return 0; };
  using Bound = BoundInstance<Suspension>;  // follows per-simulation models
  plugin.init = +[](const mjModel* m, mjData* d, int instance) { return Bound::Init(m, d, instance); };
  plugin.destroy = +[](mjData* d, int instance) { Bound::Destroy(d, instance); };
  plugin.reset = +[](const mjModel* m, mjtNum* plugin_state, void* plugin_data, int instance) {};
  plugin.compute = +[](const mjModel* m, mjData* d, int instance, int capability_bit) {
    const Suspension* s = Bound::Of(m, d->plugin_data[instance], instance);
    if (capability_bit & mjPLUGIN_PASSIVE) s->Compute(m, d, instance);
    if (capability_bit & mjPLUGIN_SENSOR) s->Sense(m, d, instance);
  };
  mjp_registerPlugin(&plugin);
}

}  // namespace roadsim::hydraulics
