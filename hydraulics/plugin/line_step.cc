#include "line_step.h"

#include <cmath>
#include <vector>

#include <mujoco/mujoco.h>

#include "line_modes.h"
#include "modal_form.h"
#include "pressure_step.h"
#include "servo_actuator_schema.h"
#include "state_view.h"

namespace roadsim::hydraulics {

namespace {

// out = x y for row-major x (rows x inner) and y (inner x cols)
std::vector<double> Product(const std::vector<double>& x, const std::vector<double>& y, int rows,
                            int inner, int cols) {
  std::vector<double> out(rows * cols, 0.0);
  for (int i = 0; i < rows; ++i) {
    for (int k = 0; k < inner; ++k) {
      for (int j = 0; j < cols; ++j) out[i * cols + j] += x[i * inner + k] * y[k * cols + j];
    }
  }
  return out;
}

}  // namespace

LinePlant DiscretiseLines(const SideSystem& sys, const ModalBasis& basis, double h) {
  LinePlant p;
  p.sys = sys;
  p.basis = basis;
  const int n = sys.n;
  std::vector<double> phi_half, gam_half, phi_full, gam_full;
  Discretise(sys, 0.5 * h, &phi_half, &gam_half);
  Discretise(sys, h, &phi_full, &gam_full);  // = phi_half^2, the two half steps' free response
  const std::vector<double> phigam_half = Product(phi_half, gam_half, n, n, 3);
  const std::vector<double> c_phi_half = Product(sys.c, phi_half, 1, n, n);  // the valve row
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
  const std::vector<double> phi_modal = Product(basis.t_inv, Product(phi_full, basis.t, n, n, n), n, n, n);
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
  p.c = Product(sys.c, basis.t, 3, n, n);
  p.c_phi_half = Product(c_phi_half, basis.t, 1, n, n);
  p.gam_half = Product(basis.t_inv, gam_half, n, n, 3);
  p.gam_full = Product(basis.t_inv, gam_full, n, n, 3);
  p.phigam_half = Product(basis.t_inv, phigam_half, n, n, 3);
  return p;
}

bool StepWithLines(const ImplicitPressureStep& step, const LineSide* const sides[2],
                   const LinePlant* const plants[2], LineStateView<mjtNum> lines, double h,
                   double x_mid, double v_mid, double x_end, double v_end, double xv_mid,
                   double xv_end, PortState* full, PortState* half) {
  // Each side's line system is linear with inputs (p_src, p_gas, q_v) held over a step, so
  // its valve-port pressure at the end of a step is affine in the held valve flow q_v:
  // p_valve = a + b q_v. The chambers and both ports are solved together for that flow.
  constexpr int kMaxSideStates = 2 * 2 * schema::kMaxLineModes + 2;
  mjtNum* x[2];
  x[0] = lines.modes();
  x[1] = x[0] + plants[0]->sys.n;
  double p_src[2], p_gas[2], a_full[2], a_h1[2], c_y2[2], b_full[2], b_half[2];
  // free response over h; fixed-size, so the step allocates nothing
  double y2[2][kMaxSideStates];
  for (int k = 0; k < 2; ++k) {
    const LinePlant& p = *plants[k];
    const int n = p.sys.n;
    const Accumulator& acc = sides[k]->accumulator;
    p_src[k] = sides[k]->source_pressure;
    // gas pressure (Eq 3.33) at the gas volume predicted for the substep's midpoint from
    // the flow into the accumulator now, so the gas coupling is second order too
    double q_acc = 0;
    for (int i = 0; i < n; ++i) q_acc += p.c[2 * n + i] * x[k][i];
    const double v_charged = acc.capacity * acc.precharge / p_src[k];
    p_gas[k] = p_src[k] * std::pow(v_charged / (lines.gas_volume(k) - 0.5 * h * q_acc), acc.polytropic);
    // the free response: a 2x2 rotation-decay per pole pair, a decay per real pole
    const double* z = x[k];
    for (int b = 0; b < p.basis.pairs; ++b) {
      const double* e = &p.phi_pairs[4 * b];
      y2[k][2 * b] = e[0] * z[2 * b] + e[1] * z[2 * b + 1];
      y2[k][2 * b + 1] = e[2] * z[2 * b] + e[3] * z[2 * b + 1];
    }
    for (int r = 0; r < p.basis.reals; ++r) {
      const int i = 2 * p.basis.pairs + r;
      y2[k][i] = p.phi_reals[r] * z[i];
    }
    double c_y1 = 0;
    c_y2[k] = 0;
    for (int i = 0; i < n; ++i) {
      c_y1 += p.c_phi_half[i] * z[i];
      c_y2[k] += p.c[i] * y2[k][i];
    }
    a_full[k] = c_y2[k] + p.cg_full[0] * p_src[k] + p.cg_full[1] * p_gas[k];
    a_h1[k] = c_y1 + p.cg_half[0] * p_src[k] + p.cg_half[1] * p_gas[k];
    b_full[k] = p.cg_full[2];
    b_half[k] = p.cg_half[2];
  }
  // the return side's flow input is toward the valve: q_v = -q_r
  if (!step(h, x_end, v_end, xv_end, PortModel::Affine(a_full[0], b_full[0], a_full[1], b_full[1]),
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
    a_h2[k] = c_y2[k] + p.cpg_half[0] * p_src[k] + p.cpg_half[1] * p_gas[k] + p.cpg_half[2] * q1[k] +
              p.cg_half[0] * p_src[k] + p.cg_half[1] * p_gas[k];
  }
  if (!step(0.5 * h, x_end, v_end, xv_end, PortModel::Affine(a_h2[0], b_half[0], a_h2[1], b_half[1]),
            half)) {
    return false;
  }
  // line states, extrapolated like the pressures; accumulator gas and source volumes by
  // the trapezoidal rule on the (state) flows q_src and q_acc
  const double qf[2] = {full->q_s, -full->q_r}, q2[2] = {half->q_s, -half->q_r};
  for (int k = 0; k < 2; ++k) {
    const LinePlant& p = *plants[k];
    const int n = p.sys.n;
    double src0 = 0, acc0 = 0, src1 = 0, acc1 = 0;
    for (int i = 0; i < n; ++i) {
      src0 += p.c[n + i] * x[k][i];
      acc0 += p.c[2 * n + i] * x[k][i];
    }
    for (int i = 0; i < n; ++i) {
      const double* gf = &p.gam_full[i * 3];
      const double* gh = &p.gam_half[i * 3];
      const double* pg = &p.phigam_half[i * 3];
      const double xf = y2[k][i] + gf[0] * p_src[k] + gf[1] * p_gas[k] + gf[2] * qf[k];
      const double xh = y2[k][i] + pg[0] * p_src[k] + pg[1] * p_gas[k] + pg[2] * q1[k] +
                        gh[0] * p_src[k] + gh[1] * p_gas[k] + gh[2] * q2[k];
      x[k][i] = 2 * xh - xf;
      src1 += p.c[n + i] * x[k][i];
      acc1 += p.c[2 * n + i] * x[k][i];
    }
    lines.gas_volume(k) -= 0.5 * h * (acc0 + acc1);  // V_gas' = -q_acc
    const double delivered = 0.5 * h * (src0 + src1);
    lines.source_volume(k) += k == 0 ? delivered : -delivered;  // pump out; tank in (flow toward valve < 0)
  }
  return true;
}

void ResetLines(const LineSide* const sides[2], const LinePlant* const plants[2],
                LineStateView<mjtNum> lines) {
  mjtNum* x = lines.modes();
  for (int k = 0; k < 2; ++k) {
    const double p = sides[k]->source_pressure;
    const Accumulator& acc = sides[k]->accumulator;
    lines.port_pressure(k) = p;
    lines.gas_volume(k) = acc.capacity * acc.precharge / p;
    lines.source_volume(k) = 0;
    const double u[3] = {p, p, 0.0};
    std::vector<double> rest;
    RestState(plants[k]->sys, u, &rest);
    const int n = plants[k]->sys.n;
    const std::vector<double>& t_inv = plants[k]->basis.t_inv;
    for (int i = 0; i < n; ++i) {  // z = T^-1 x
      x[i] = 0;
      for (int j = 0; j < n; ++j) x[i] += t_inv[i * n + j] * rest[j];
    }
    x += n;
  }
}

}  // namespace roadsim::hydraulics
