#include "line_step.h"

#include <cmath>
#include <vector>

#include <mujoco/mujoco.h>

#include "linear_algebra.h"
#include "line_modes.h"
#include "modal_form.h"
#include "pressure_step.h"
#include "servo_actuator_schema.h"
#include "state_view.h"

namespace roadsim::hydraulics {


LinePlant DiscretiseLines(const SideSystem& sys, const ModalBasis& basis, double h) {
  LinePlant p;
  p.sys = sys;
  p.basis = basis;
  const int n = sys.n;
  std::vector<double> phi_half, gam_half, phi_full, gam_full;
  Discretise(sys, 0.5 * h, &phi_half, &gam_half);
  Discretise(sys, h, &phi_full, &gam_full);  // = phi_half^2, the two half steps' free response
  const std::vector<double> phigam_half = MatMul(phi_half, gam_half, n, n, 3);
  const std::vector<double> c_phi_half = MatMul(sys.c, phi_half, 1, n, n);  // the valve row
  for (int j = 0; j < 3; ++j) {
    p.cg_full[j] = sys.d[j];
    p.cg_half[j] = sys.d[j];
    p.cpg_half[j] = 0;
    for (int i = 0; i < n; ++i) {
      p.cg_full[j] += sys.c[i] * gam_full[i * 3 + j];
      p.cg_half[j] += sys.c[i] * gam_half[i * 3 + j];
      p.cpg_half[j] += sys.c[i] * phigam_half[i * 3 + j];
    }
  }
  // to modal coordinates: T^-1 phi T is block diagonal (modal_form.h), its blocks kept
  const std::vector<double> phi_modal = MatMul(basis.t_inv, MatMul(phi_full, basis.t, n, n, n), n, n, n);
  p.phi_pairs.resize(4 * basis.pairs);
  for (int b = 0; b < basis.pairs; ++b) {
    for (int r = 0; r < 2; ++r) {
      for (int q = 0; q < 2; ++q) p.phi_pairs[4 * b + 2 * r + q] = phi_modal[(2 * b + r) * n + 2 * b + q];
    }
  }
  p.phi_reals.resize(basis.reals);
  for (int r = 0; r < basis.reals; ++r) {
    const int i = 2 * basis.pairs + r;
    p.phi_reals[r] = phi_modal[i * n + i];
  }
  p.c = MatMul(sys.c, basis.t, 3, n, n);
  p.c_phi_half = MatMul(c_phi_half, basis.t, 1, n, n);
  p.gam_half = MatMul(basis.t_inv, gam_half, n, n, 3);
  p.gam_full = MatMul(basis.t_inv, gam_full, n, n, 3);
  p.phigam_half = MatMul(basis.t_inv, phigam_half, n, n, 3);
  std::vector<double> ramp;
  RampResponse(sys, h, 2, &ramp);
  p.gam_ramp = MatMul(basis.t_inv, ramp, n, n, 1);
  p.cg_ramp = sys.d[2];
  for (int i = 0; i < n; ++i) p.cg_ramp += sys.c[i] * ramp[i];
  return p;
}

namespace {

constexpr int kMaxSideStates = 2 * 2 * schema::kMaxLineModes + 2;

// One side at a substep's start: the inputs held over it and the free response over h.
struct SideStart {
  double p_src, p_gas;  // source and gas pressure [Pa]
  double c_y2;          // valve pressure of the free response at h [Pa]
  double a_full;        // valve pressure at h for no valve flow: c_y2 + cg_full (p_src, p_gas) [Pa]
  double src0, acc0;    // source and accumulator flows now [m^3/s]
  double y2[kMaxSideStates];  // free response at h (modal); fixed-size, nothing allocated
};

void StartSide(const LineSide& side, const LinePlant& p, const mjtNum* z, double gas_volume,
               double h, SideStart* s) {
  const int n = p.sys.n;
  const Accumulator& acc = side.accumulator;
  s->p_src = side.source_pressure;
  s->src0 = 0;
  s->acc0 = 0;
  for (int i = 0; i < n; ++i) {
    s->src0 += p.c[n + i] * z[i];
    s->acc0 += p.c[2 * n + i] * z[i];
  }
  // gas pressure (Eq 3.33) at the gas volume predicted for the substep's midpoint from
  // the flow into the accumulator now, so the gas coupling is second order too
  const double v_charged = acc.ChargedVolume(s->p_src);
  s->p_gas = s->p_src * std::pow(v_charged / (gas_volume - 0.5 * h * s->acc0), acc.polytropic);
  // the free response: a 2x2 rotation-decay per pole pair, a decay per real pole
  for (int b = 0; b < p.basis.pairs; ++b) {
    const double* e = &p.phi_pairs[4 * b];
    s->y2[2 * b] = e[0] * z[2 * b] + e[1] * z[2 * b + 1];
    s->y2[2 * b + 1] = e[2] * z[2 * b] + e[3] * z[2 * b + 1];
  }
  for (int r = 0; r < p.basis.reals; ++r) {
    const int i = 2 * p.basis.pairs + r;
    s->y2[i] = p.phi_reals[r] * z[i];
  }
  s->c_y2 = 0;
  for (int i = 0; i < n; ++i) s->c_y2 += p.c[i] * s->y2[i];
  s->a_full = s->c_y2 + p.cg_full[0] * s->p_src + p.cg_full[1] * s->p_gas;
}

// The modal states of the supply (x[0]) and return (x[1]) sides in `lines`, one after the other.
void SideModes(LineStateView<mjtNum> lines, const LinePlant* const plants[2], mjtNum* x[2]) {
  x[0] = lines.modes();
  x[1] = x[0] + plants[0]->sys.n;
}

// The valve pressure of a side's free response at h/2 [Pa] (the Richardson scheme's half step).
double HalfStepFreeResponse(const LinePlant& p, const mjtNum* z) {
  double c_y1 = 0;
  for (int i = 0; i < p.sys.n; ++i) c_y1 += p.c_phi_half[i] * z[i];
  return c_y1;
}

// Sets the modal states z of a side to `end` (its i-th entry from end(i)) and integrates
// the accumulator gas and source volumes by the trapezoidal rule on the (state) flows
// q_src and q_acc.
template <typename End>
void EndSide(const LinePlant& p, const SideStart& s, const End& end, int k, double h, mjtNum* z,
             LineStateView<mjtNum> lines) {
  const int n = p.sys.n;
  double src1 = 0, acc1 = 0;
  for (int i = 0; i < n; ++i) {
    z[i] = end(i);
    src1 += p.c[n + i] * z[i];
    acc1 += p.c[2 * n + i] * z[i];
  }
  lines.gas_volume(k) -= 0.5 * h * (s.acc0 + acc1);  // V_gas' = -q_acc
  const double delivered = 0.5 * h * (s.src0 + src1);
  lines.source_volume(k) += k == 0 ? delivered : -delivered;  // pump out; tank in (flow toward valve < 0)
}

}  // namespace

bool StepWithLines(const ImplicitPressureStep& step, const LineSide* const sides[2],
                   const LinePlant* const plants[2], LineStateView<mjtNum> lines, double h,
                   double x_mid, double v_mid, double x_end, double v_end, double xv_mid,
                   double xv_end, PortState* full, PortState* half) {
  // Each side's line system is linear with inputs (p_src, p_gas, q_v) held over a step, so
  // its valve-port pressure at the end of a step is affine in the held valve flow q_v:
  // p_valve = a + b q_v. The chambers and both ports are solved together for that flow.
  mjtNum* x[2];
  SideModes(lines, plants, x);
  SideStart st[2];
  double a_h1[2], b_full[2], b_half[2];
  for (int k = 0; k < 2; ++k) {
    const LinePlant& p = *plants[k];
    StartSide(*sides[k], p, x[k], lines.gas_volume(k), h, &st[k]);
    a_h1[k] = HalfStepFreeResponse(p, x[k]) + p.cg_half[0] * st[k].p_src + p.cg_half[1] * st[k].p_gas;
    b_full[k] = p.cg_full[2];
    b_half[k] = p.cg_half[2];
  }
  // the return side's flow input is toward the valve: q_v = -q_r
  if (!step(h, x_end, v_end, xv_end, PortModel::Affine(st[0].a_full, b_full[0], st[1].a_full, b_full[1]),
            full)) {
    return false;
  }
  if (!step(0.5 * h, x_mid, v_mid, xv_mid, PortModel::Affine(a_h1[0], b_half[0], a_h1[1], b_half[1]),
            half)) {
    return false;
  }
  const double q1[2] = {half->q_s, -half->q_r};
  double a_h2[2];
  for (int k = 0; k < 2; ++k) {
    const LinePlant& p = *plants[k];
    const SideStart& si = st[k];
    a_h2[k] = si.c_y2 + p.cpg_half[0] * si.p_src + p.cpg_half[1] * si.p_gas + p.cpg_half[2] * q1[k] +
              p.cg_half[0] * si.p_src + p.cg_half[1] * si.p_gas;
  }
  if (!step(0.5 * h, x_end, v_end, xv_end, PortModel::Affine(a_h2[0], b_half[0], a_h2[1], b_half[1]),
            half)) {
    return false;
  }
  // line states, extrapolated like the pressures
  const double qf[2] = {full->q_s, -full->q_r}, q2[2] = {half->q_s, -half->q_r};
  for (int k = 0; k < 2; ++k) {
    const LinePlant& p = *plants[k];
    const SideStart& s = st[k];
    EndSide(p, s, [&](int i) {
      const double* gf = &p.gam_full[i * 3];
      const double* gh = &p.gam_half[i * 3];
      const double* pg = &p.phigam_half[i * 3];
      const double xf = s.y2[i] + gf[0] * s.p_src + gf[1] * s.p_gas + gf[2] * qf[k];
      const double xh = s.y2[i] + pg[0] * s.p_src + pg[1] * s.p_gas + pg[2] * q1[k] +
                        gh[0] * s.p_src + gh[1] * s.p_gas + gh[2] * q2[k];
      return 2 * xh - xf;
    }, k, h, x[k], lines);
  }
  return true;
}

bool RosenbrockWithLines(const RosenbrockPressureStep& step, const LineSide* const sides[2],
                         const LinePlant* const plants[2], LineStateView<mjtNum> lines, double h,
                         const StagePoint& start, const StagePoint& end, PortState* z) {
  mjtNum* x[2];
  SideModes(lines, plants, x);
  SideStart st[2];
  for (int k = 0; k < 2; ++k) StartSide(*sides[k], *plants[k], x[k], lines.gas_volume(k), h, &st[k]);
  // the return side's flow input is toward the valve: q_v = -q_r
  const LinePlant &s = *plants[0], &r = *plants[1];
  double q_start[2];
  if (!step(h, start, end,
            PortModel::Affine(st[0].a_full, s.cg_full[2], st[1].a_full, r.cg_full[2], s.cg_ramp, r.cg_ramp),
            z, q_start)) {
    return false;
  }
  // the line states at the step's end, the valve flow ramping from the start's to the end's
  const double q0[2] = {q_start[0], -q_start[1]}, q1[2] = {z->q_s, -z->q_r};
  for (int k = 0; k < 2; ++k) {
    const LinePlant& p = *plants[k];
    const SideStart& si = st[k];
    EndSide(p, si, [&](int i) {
      const double* g = &p.gam_full[i * 3];
      return si.y2[i] + g[0] * si.p_src + g[1] * si.p_gas + g[2] * q0[k] + p.gam_ramp[i] * (q1[k] - q0[k]);
    }, k, h, x[k], lines);
  }
  return true;
}

void ResetLines(const LineSide* const sides[2], const LinePlant* const plants[2],
                LineStateView<mjtNum> lines) {
  mjtNum* x[2];
  SideModes(lines, plants, x);
  for (int k = 0; k < 2; ++k) {
    const double p = sides[k]->source_pressure;
    lines.port_pressure(k) = p;
    lines.gas_volume(k) = sides[k]->accumulator.ChargedVolume(p);
    lines.source_volume(k) = 0;
    const double u[3] = {p, p, 0.0};
    std::vector<double> rest;
    RestState(plants[k]->sys, u, &rest);
    const int n = plants[k]->sys.n;
    const std::vector<double>& t_inv = plants[k]->basis.t_inv;
    for (int i = 0; i < n; ++i) {  // z = T^-1 x
      x[k][i] = 0;
      for (int j = 0; j < n; ++j) x[k][i] += t_inv[i * n + j] * rest[j];
    }
  }
}

}  // namespace roadsim::hydraulics
