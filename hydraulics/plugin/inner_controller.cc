#include "inner_controller.h"

#include <cmath>
#include <string>

#include <mujoco/mujoco.h>

#include "servo_actuator_schema.h"
#include "site_motion.h"
#include "state_view.h"

namespace roadsim::hydraulics {
namespace {

double SignedRoot(double dp) { return dp >= 0 ? std::sqrt(dp) : -std::sqrt(-dp); }

}  // namespace

LoopConfig LoopConfig::FromModel(const mjModel* m, const NominalModel& plant, int substeps,
                                 AttributeReader<schema::ServoAttr>* r) {
  using A = schema::ServoAttr;
  constexpr LoopKind kKinds[] = {LoopKind::kNone, LoopKind::kNLC, LoopKind::kNLCValve,
                                 LoopKind::kPIDDeltaP};  // the words of `controller`
  LoopConfig c;
  c.kind = kKinds[r->Keyword(A::controller)];
  if (c.kind == LoopKind::kNone) return c;

  c.rate = r->Number(A::controller_rate, substeps / m->opt.timestep);  // on the substeps' grid (kRate)
  const bool nlc = c.kind != LoopKind::kPIDDeltaP;
  const std::vector<double> gains = r->Numbers(A::controller_gains);
  r->Check(gains.size() == (nlc ? 3u : 4u),
           nlc ? "attribute 'controller_gains' must be 3 numbers k1 k2 k3 [1/s^3 1/s^2 1/s]"
               : "attribute 'controller_gains' must be 4 numbers K_p K_I K_D K_dp "
                 "[A/m A/(m s) A s/m A/Pa]");
  for (size_t k = 0; k < gains.size() && k < 4; ++k) c.gains[k] = gains[k];
  if (nlc && gains.size() == 3) {
    // Routh-Hurwitz for s^3 + k3 s^2 + k2 s + k1 (Eq 4.33)
    r->Check(gains[0] > 0 && gains[1] > 0 && gains[2] > 0 && gains[2] * gains[1] > gains[0],
             "attribute 'controller_gains' (k1 k2 k3) must be positive with k3 k2 > k1 "
             "(poles of Eq 4.33 in the left half-plane)");
  }
  if (!nlc && gains.size() == 4) {
    r->Check(gains[0] > 0 && gains[1] >= 0 && gains[2] >= 0 && gains[3] >= 0,
             "attribute 'controller_gains' (K_p K_I K_D K_dp) needs K_p > 0 and the others >= 0");
  }
  if (nlc) {
    c.mass = r->Number(A::controller_mass);
    c.g_floor = r->Number(A::controller_g_floor);
    r->Check(plant.friction.smoothing > 0,
             "the NLC's friction estimate needs a differentiable law: 'friction_smoothing' > 0");
  }
  if (c.kind == LoopKind::kNLCValve) {
    c.spool_bandwidth = r->Number(A::controller_spool_bandwidth);
    r->Check(plant.valve_omega > 0,
             "controller 'nlc_valve' needs valve_model = 'second_order' (a spool to invert)");
  }
  const double ref = r->Number(A::controller_reference);
  r->Check(ref + kReferenceSize <= m->nuserdata,
           "attribute 'controller_reference' must be an integer userdata address with 5 "
           "entries (t_ref, x_d, x_d', x_d'', x_d''') inside nuserdata = " +
               std::to_string(m->nuserdata));
  c.reference = static_cast<int>(ref);
  c.load_site = r->Site(A::controller_load_site);
  c.load_stiffness = r->Number(A::controller_load_stiffness);

  NominalModel& n = c.nominal;
  n = plant;
  n.bulk_modulus = r->Number(A::nominal_bulk_modulus, plant.bulk_modulus);
  n.cv = r->Number(A::nominal_flow_coefficient, plant.cv);
  n.leakage_internal = r->Number(A::nominal_leakage_internal, plant.leakage_internal);
  n.supply_pressure = r->Number(A::nominal_supply_pressure, plant.supply_pressure);
  n.return_pressure = r->Number(A::nominal_return_pressure, plant.return_pressure);
  r->Check(n.supply_pressure > n.return_pressure,
           "attribute 'nominal_supply_pressure' must exceed 'nominal_return_pressure'");
  n.friction_scale = r->Number(A::nominal_friction_scale);
  return c;
}

InnerLoop::InnerLoop(const LoopConfig& config) : config_(config), period_(1.0 / config.rate) {
  // the guard of Sec. 4.1.4.1: g_F at mid-stroke with zero load (p_b = p_t = (p_S + p_R)/2)
  const double mid = 0.5 * (config_.nominal.supply_pressure + config_.nominal.return_pressure);
  LoopMeasurement y{0, 0, 0, mid, mid, 0, 0, 0};
  double f, g;
  g_min_ = 0;
  ForceRates(y, 1.0, &f, &g);
  g_min_ = config_.g_floor * g;
}

void InnerLoop::Reset(mjtNum* state) const {
  for (int k = 0; k < schema::loop_state::kSize; ++k) state[k] = 0;
}

bool InnerLoop::Reference(const mjData* d, double t, double r[4]) const {
  const mjtNum* u = d->userdata + config_.reference;
  const double tau = t - u[0];
  r[0] = u[1] + tau * (u[2] + tau * (0.5 * u[3] + tau * u[4] / 6.0));
  r[1] = u[2] + tau * (u[3] + 0.5 * tau * u[4]);
  r[2] = u[3] + tau * u[4];
  r[3] = u[4];
  return std::isfinite(r[0]) && std::isfinite(r[1]) && std::isfinite(r[2]) && std::isfinite(r[3]);
}

double InnerLoop::LoadRate(const mjModel* m, const mjData* d, double v) const {
  if (config_.load_site < 0) return config_.load_stiffness * v;  // a spring to the ground
  return config_.load_stiffness * (v - SiteVerticalVelocity(m, d, config_.load_site));
}

void InnerLoop::ForceRates(const LoopMeasurement& y, double sign, double* f, double* g) const {
  const NominalModel& n = config_.nominal;
  const double v_b = n.volume_bottom + n.area_bottom * y.x, v_t = n.volume_top - n.area_top * y.x;
  const double beta = n.bulk_modulus, a_b = n.area_bottom, a_t = n.area_top;
  // Eq 4.7
  *f = -y.v * beta * (a_b * a_b / v_b + a_t * a_t / v_t) +
       a_b * beta * n.leakage_internal * (y.p_t - y.p_b) / v_b +
       a_t * beta * n.leakage_internal * (y.p_t - y.p_b) / v_t;
  // Eq 4.8, the branch of the current's sign
  const double ps = n.supply_pressure, pr = n.return_pressure;
  const double gb = a_b * beta * n.cv / v_b, gt = a_t * beta * n.cv / v_t;
  const double value = sign >= 0 ? gb * SignedRoot(ps - y.p_b) + gt * SignedRoot(y.p_t - pr)
                                 : gb * SignedRoot(y.p_b - pr) + gt * SignedRoot(ps - y.p_t);
  *g = std::fmax(value, g_min_);
}

double InnerLoop::FrictionSlope(double v) const {
  // central difference of the smooth law, as controllers/friction_estimate.py
  const double dv = 1e-7;
  const Friction& fr = config_.nominal.friction;
  return config_.nominal.friction_scale * (fr.Force(v + dv) - fr.Force(v - dv)) / (2 * dv);
}

double InnerLoop::NLC(const LoopMeasurement& y, const double r[4], double sign) const {
  const double e = y.x - r[0], de = y.v - r[1], dde = y.a - r[2];
  double f, g;
  ForceRates(y, sign, &f, &g);
  const double* k = config_.gains;
  const double command = r[3] - k[2] * dde - k[1] * de - k[0] * e;  // Eq 4.33-4.34
  const double mass = config_.mass;
  return mass / g * (command - (f - FrictionSlope(y.v) * y.a - y.load_rate) / mass);  // Eq 4.37
}

double InnerLoop::Law(const LoopMeasurement& y, const double r[4], mjtNum* state) const {
  const LoopStateView<mjtNum> s{state};
  const bool first = s.samples() == 0;
  switch (config_.kind) {
    case LoopKind::kNLC:
      return NLC(y, r, first || s.previous_current() >= 0 ? 1.0 : -1.0);
    case LoopKind::kNLCValve: {
      const NominalModel& n = config_.nominal;
      // the g_F branch follows the static-valve demand x_v*
      const double target = n.valve_gain * NLC(y, r, first || s.previous_spool_demand() >= 0 ? 1.0 : -1.0);
      const double d1 = first ? 0.0 : (target - s.previous_spool_demand()) / period_;
      s.previous_spool_demand() = target;
      const double c0 = config_.spool_bandwidth * config_.spool_bandwidth;
      const double c1 = 2 * config_.spool_bandwidth;
      const double accel = -c1 * (y.v_v - d1) - c0 * (y.x_v - target);
      const double w = n.valve_omega;
      return (y.x_v + 2 * n.valve_damping / w * y.v_v + accel / (w * w)) / n.valve_gain;
    }
    case LoopKind::kPIDDeltaP: {
      const double e = r[0] - y.x, de = r[1] - y.v;
      s.position_integral() += e * period_;
      const double* k = config_.gains;
      return k[0] * e + k[1] * s.position_integral() + k[2] * de - k[3] * (y.p_b - y.p_t);  // Eq D.19
    }
    case LoopKind::kNone:
      break;
  }
  return 0;
}

double InnerLoop::Step(double t, const LoopMeasurement& y, const double r[4], double residual,
                       double current_max, double current_offset, mjtNum* state) const {
  const LoopStateView<mjtNum> s{state};
  const double samples = s.samples();
  const bool due = samples == 0 || t >= s.first_sample_time() + samples * period_ - 1e-6 * period_;
  auto clip = [&](double i) { return std::fmin(current_max, std::fmax(-current_max, i)); };
  if (due) {
    const double i_bar = Law(y, r, state);
    s.held_current() = clip(i_bar + current_offset);
    if (samples == 0) s.first_sample_time() = t;
    // the next grid point after t (a late step does not bunch samples up)
    s.samples() = std::floor((t - s.first_sample_time()) / period_ + 1e-6) + 1;
  }
  const double applied = clip(s.held_current() + residual);
  if (due) s.previous_current() = applied - current_offset;
  s.applied_current() = applied;
  return applied;
}

}  // namespace roadsim::hydraulics
