#include "suspension.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <string>
#include <utility>
#include <vector>

#include <mujoco/mujoco.h>

#include "attribute_reader.h"
#include "bound_instance.h"
#include "site_motion.h"
#include "suspension_schema.h"

namespace roadsim::hydraulics {
namespace {

using schema::kSuspensionPlugin;
using A = schema::SuspensionAttr;

// A table "x1 y1 x2 y2 ..." with x strictly increasing and at least two points, or empty if
// the attribute is missing (r records an error if it is required or malformed).
Table ReadTable(AttributeReader<A>* r, A id) {
  const std::vector<double> v = r->Numbers(id);
  Table table;
  if (v.empty()) return table;
  const std::string name = std::string("attribute '") + r->Name(id) + "'";
  r->Check(v.size() >= 4 && v.size() % 2 == 0, name + " needs pairs 'x1 y1 x2 y2 ...', at least two points");
  for (size_t k = 0; k + 1 < v.size(); k += 2) {
    r->Check(k == 0 || v[k] > v[k - 2], name + ": x values must increase");
    table.x.push_back(v[k]);
    table.y.push_back(v[k + 1]);
  }
  return table;
}

}  // namespace

double Table::operator()(double v) const {
  if (x.empty()) return 0;
  // segment [k-1, k]: k the first of x[1 .. n-2] not below v, else n - 1 (the end segments
  // extrapolate; a NaN v takes k = 1)
  const size_t k = std::lower_bound(x.begin() + 1, x.end() - 1, v) - x.begin();
  const double w = (v - x[k - 1]) / (x[k] - x[k - 1]);
  return y[k - 1] + w * (y[k] - y[k - 1]);
}

std::unique_ptr<Suspension> Suspension::Create(const mjModel* m, int instance) {
  AttributeReader<A> r(m, instance, kSuspensionPlugin, schema::kSuspensionAttributes);
  const int body_site = r.Site(A::body_site), axle_site = r.Site(A::axle_site);
  const double reference = r.Number(A::reference);
  Table spring = ReadTable(&r, A::spring), damper = ReadTable(&r, A::damper);
  if (!r.error().empty()) {
    mju_warning("%s", r.error().c_str());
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

double Suspension::Compression(const mjData* d) const {
  return (d->site_xpos[3 * axle_site_ + 2] - d->site_xpos[3 * body_site_ + 2]) - reference_;
}

void Suspension::Compute(const mjModel* m, mjData* d, int instance) const {
  // The element's vertical Jacobian row r = dz_axle/dq - dz_body/dq (1 x nv), computed once
  // and used twice: the compression rate is r qvel, and the force pair (+F on the body, -F
  // on the axle) is the generalised force -F r^T (what two mj_applyFT calls would add).
  // r is mj_jacSite's z rows subtracted entry by entry (site_motion.h), dense over nv, on
  // mjData's stack (freed on return, as MuJoCo's own plugins keep their scratch).
  const int nv = m->nv;
  mj_markStack(d);
  mjtNum* row = mj_stackAllocNum(d, nv);
  mju_zero(row, nv);
  ForEachVerticalJacobianEntry(m, d, axle_site_, [row](int i, double dz) { row[i] = dz; });
  ForEachVerticalJacobianEntry(m, d, body_site_, [row](int i, double dz) { row[i] -= dz; });
  double rate = 0;
  for (int j = 0; j < nv; ++j) rate += row[j] * d->qvel[j];
  const double force = spring_(Compression(d)) + damper_(rate);
  for (int j = 0; j < nv; ++j) d->qfrc_passive[j] -= force * row[j];
  mj_freeStack(d);
}

void Suspension::Sense(const mjModel* m, mjData* d, int instance) const {
  if (sensor_adr_.empty()) return;
  const double delta = Compression(d);
  const double rate = SiteVerticalVelocity(m, d, axle_site_) - SiteVerticalVelocity(m, d, body_site_);
  namespace k = schema::suspension_sensor;
  double values[k::kSize];
  values[k::compression] = delta;
  values[k::compression_rate] = rate;
  values[k::force] = spring_(delta) + damper_(rate);
  for (int adr : sensor_adr_) std::memcpy(d->sensordata + adr, values, sizeof(values));
}

void Suspension::RegisterPlugin() {
  mjpPlugin plugin;
  mjp_defaultPlugin(&plugin);
  plugin.name = kSuspensionPlugin;
  plugin.capabilityflags |= mjPLUGIN_PASSIVE | mjPLUGIN_SENSOR;
  plugin.needstage = kSensorStage;
  plugin.nsensordata = +[](const mjModel* m, int instance, int sensor_id) -> int { return schema::suspension_sensor::kSize; };
  plugin.nattribute = static_cast<int>(A::kCount);
  plugin.attributes = schema::kSuspensionAttributeNames;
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
