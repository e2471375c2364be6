#include "pressure_step.h"

#include <cmath>

#include "chamber.h"
#include "linear_algebra.h"
#include "servovalve.h"

namespace roadsim::hydraulics {

namespace {

// s J, J = d(dp_b/dt, dp_t/dt) / d(p_b, p_t) with the ports held (Eq 3.36-3.38), row-major
// 2x2, from the rates r and the orifices' slopes g[k] = w[k] dr[k].
void ScaledJacobian(const Chambers& ch, const PressureRates& r, const double g[4], double s,
                    double sj[4]) {
  const double cl = ch.leakage_internal;
  sj[0] = s * r.kb * (-g[0] - g[1] - cl - ch.leakage_external_bottom);
  sj[1] = s * r.kb * cl;
  sj[2] = s * r.kt * cl;
  sj[3] = s * r.kt * (-(g[2] + g[3]) - cl - ch.leakage_external_top);
}

}  // namespace

bool ImplicitPressureStep::operator()(double h, double x, double v, double x_v,
                                      const PortModel& ports, PortState* z) const {
  return Solve(h, x, v, x_v, ports, 30, z);
}

bool ImplicitPressureStep::LinearlyImplicit(double h, double x, double v, double x_v,
                                            const PortModel& ports, PortState* z) const {
  return Solve(h, x, v, x_v, ports, 1, z);
}

bool ImplicitPressureStep::Solve(double h, double x, double v, double x_v, const PortModel& ports,
                                 int iterations, PortState* z) const {
  // the block size as a constant: 4 with the lines' affine ports, else 2
  return ports.affine ? Solve<4>(h, x, v, x_v, ports, iterations, z)
                      : Solve<2>(h, x, v, x_v, ports, iterations, z);
}

template <int n>
bool ImplicitPressureStep::Solve(double h, double x, double v, double x_v, const PortModel& ports,
                                 int iterations, PortState* z) const {
  const Chambers& ch = chambers;
  const double tolerance = kNewtonTolerance * (n == 4 ? pump_pressure : supply_pressure);
  const double pb0 = z->p_b, pt0 = z->p_t;
  double u[4] = {z->p_b, z->p_t, z->p_s, z->p_r};
  for (int it = 0; it < iterations; ++it) {
    const OrificeFlows f = ComputeOrificeFlows(orifices, x_v, u[0], u[1], u[2], u[3]);
    const PressureRates r = ComputePressureRates(ch, x, v, u[0], u[1], f.q_b(), f.q_t());
    // d(q_b, q_t, q_s, q_r) / d(p_b, p_t, p_s, p_r)
    const double g[4] = {f.w[0] * f.dr[0], f.w[1] * f.dr[1], f.w[2] * f.dr[2], f.w[3] * f.dr[3]};
    // residuals and Jacobian, rows: bottom, top, supply port, return port
    double res[4], jac[16] = {0}, hj[4];
    res[0] = u[0] - pb0 - h * r.dpb;
    res[1] = u[1] - pt0 - h * r.dpt;
    ScaledJacobian(ch, r, g, h, hj);
    jac[0] = 1 - hj[0];
    jac[1] = -hj[1];
    jac[4] = -hj[2];
    jac[5] = 1 - hj[3];
    if constexpr (n == 4) {
      jac[2] = -h * r.kb * g[0];
      jac[3] = -h * r.kb * g[1];
      jac[6] = -h * r.kt * g[3];   // -q_t grows with p_s through orifice 4
      jac[7] = -h * r.kt * g[2];   // and falls with p_r through orifice 3
      res[2] = u[2] - ports.a_s - ports.b_s * f.q_s();
      jac[8] = ports.b_s * g[0];
      jac[9] = ports.b_s * g[3];
      jac[10] = 1 - ports.b_s * (g[0] + g[3]);
      res[3] = u[3] - ports.a_r + ports.b_r * f.q_r();
      jac[12] = ports.b_r * g[1];
      jac[13] = ports.b_r * g[2];
      jac[15] = 1 - ports.b_r * (g[1] + g[2]);
    }
    // the Newton update du of the n x n block
    double m[16], du[4];
    for (int i = 0; i < n; ++i) {
      for (int j = 0; j < n; ++j) m[i * n + j] = jac[i * 4 + j];
      du[i] = res[i];
    }
    if (!SolveInPlace(m, n, du, 1)) return false;
    double step = 0;
    for (int k = n - 1; k >= 0; --k) {
      u[k] -= du[k];
      step += std::fabs(du[k]);
    }
    if (!(std::isfinite(u[0]) && std::isfinite(u[1]) && std::isfinite(u[2]) && std::isfinite(u[3]))) {
      return false;
    }
    if (step <= tolerance || iterations == 1) {
      // the flows of the last iterate: the update was below the tolerance (or is the
      // linearly implicit step's one)
      *z = {u[0], u[1], u[2], u[3], f.q_s(), f.q_r()};
      return true;
    }
  }
  return false;
}

bool RosenbrockPressureStep::operator()(double h, const StagePoint& start, const StagePoint& end,
                                        const PortModel& ports, PortState* z,
                                        double q_start[2]) const {
  const Chambers& ch = chambers;
  const double gamma = 1 - 1 / std::sqrt(2.0);  // L-stable ROS2
  // stage 1, at the step's start
  const OrificeFlows f1 = ComputeOrificeFlows(orifices, start.x_v, z->p_b, z->p_t, z->p_s, z->p_r);
  const PressureRates r1 = ComputePressureRates(ch, start.x, start.v, z->p_b, z->p_t, f1.q_b(), f1.q_t());
  const double g[4] = {f1.w[0] * f1.dr[0], f1.w[1] * f1.dr[1], f1.w[2] * f1.dr[2], f1.w[3] * f1.dr[3]};
  double gj[4];  // gamma h J
  ScaledJacobian(ch, r1, g, gamma * h, gj);
  if (ports.affine) {
    // the ports' linearised response to the chambers, dp_s = s_b dp_b + s_t dp_t from
    // p_s = a_s + b_s q_s (and likewise p_r), substituted into J
    const double ks = -ports.b_s / (1 - ports.b_s * (g[0] + g[3]));
    const double kr = -ports.b_r / (1 - ports.b_r * (g[1] + g[2]));
    const double s_b = ks * g[0], s_t = ks * g[3], r_b = kr * g[1], r_t = kr * g[2];
    const double cb = gamma * h * r1.kb, ct = gamma * h * r1.kt;
    gj[0] += cb * (g[0] * s_b + g[1] * r_b);  // q_b grows with p_s (orifice 1) and p_r (2)
    gj[1] += cb * (g[0] * s_t + g[1] * r_t);
    gj[2] += ct * (g[3] * s_b + g[2] * r_b);  // -q_t grows with p_s (orifice 4) and p_r (3)
    gj[3] += ct * (g[3] * s_t + g[2] * r_t);
  }
  // W = I - gamma h J and its inverse (2x2)
  const double w00 = 1 - gj[0], w01 = -gj[1], w10 = -gj[2], w11 = 1 - gj[3];
  const double det = w00 * w11 - w01 * w10;
  if (!(std::isfinite(det) && det != 0)) return false;
  const double i00 = w11 / det, i01 = -w01 / det, i10 = -w10 / det, i11 = w00 / det;
  // h f_t, the change of f over the step at the start's pressures: the lands' openings
  // and the piston at the end, with affine ports the roots linearised to the ports' end
  // pressures for the first stage's flow held. Without it the scheme lags a stiffly
  // followed equilibrium that moves (the stiff limit of W k = h f alone is first order);
  // any approximation of it keeps the order two (its terms cancel to O(h^3)).
  double w[4];
  OrificeWeights(orifices, end.x_v, w);
  double dps = 0, dpr = 0;
  if (ports.affine) {
    dps = ports.a_s + ports.b_s * f1.q_s() - z->p_s;
    dpr = ports.a_r - ports.b_r * f1.q_r() - z->p_r;
  }
  const double q_b1 = w[0] * (f1.r[0] + f1.dr[0] * dps) - w[1] * (f1.r[1] - f1.dr[1] * dpr);
  const double q_t1 = w[2] * (f1.r[2] - f1.dr[2] * dpr) - w[3] * (f1.r[3] + f1.dr[3] * dps);
  const PressureRates rt = ComputePressureRates(ch, end.x, end.v, z->p_b, z->p_t, q_b1, q_t1);
  const double ft_b = gamma * h * (rt.dpb - r1.dpb), ft_t = gamma * h * (rt.dpt - r1.dpt);  // gamma h^2 f_t
  const double e1b = h * r1.dpb + ft_b, e1t = h * r1.dpt + ft_t;
  const double k1b = i00 * e1b + i01 * e1t;
  const double k1t = i10 * e1b + i11 * e1t;
  // stage 2, at the step's end
  const double pb2 = z->p_b + k1b, pt2 = z->p_t + k1t;
  double ps2 = z->p_s, pr2 = z->p_r;
  if (ports.affine) {
    // p_s = a_s + (b_s - d_s) q1 + d_s q2 with q2 linearised about stage 1 (the flows'
    // roots and slopes of stage 1, the lands' openings at the end), and likewise p_r; each
    // port is one linear equation
    const double qs0 = w[0] * (f1.r[0] - f1.dr[0] * k1b) + w[3] * (f1.r[3] - f1.dr[3] * k1t);
    const double gs = w[0] * f1.dr[0] + w[3] * f1.dr[3];
    ps2 += (ports.Supply(f1.q_s(), qs0) - z->p_s) / (1 - ports.d_s * gs);
    const double qr0 = w[1] * (f1.r[1] + f1.dr[1] * k1b) + w[2] * (f1.r[2] + f1.dr[2] * k1t);
    const double gr = w[1] * f1.dr[1] + w[2] * f1.dr[2];
    pr2 += (ports.Return(f1.q_r(), qr0) - z->p_r) / (1 - ports.d_r * gr);
  }
  const OrificeFlows f2 = ComputeOrificeFlows(orifices, w, pb2, pt2, ps2, pr2);  // the lands at end.x_v
  const PressureRates r2 = ComputePressureRates(ch, end.x, end.v, pb2, pt2, f2.q_b(), f2.q_t());
  const double e_b = h * r2.dpb - 2 * k1b - ft_b, e_t = h * r2.dpt - 2 * k1t - ft_t;
  const double k2b = i00 * e_b + i01 * e_t, k2t = i10 * e_b + i11 * e_t;
  PortState out = *z;
  out.p_b = z->p_b + 1.5 * k1b + 0.5 * k2b;
  out.p_t = z->p_t + 1.5 * k1t + 0.5 * k2t;
  out.q_s = f2.q_s();
  out.q_r = f2.q_r();
  if (ports.affine) {
    out.p_s = ports.Supply(f1.q_s(), out.q_s);
    out.p_r = ports.Return(f1.q_r(), out.q_r);
  }
  if (!(std::isfinite(out.p_b) && std::isfinite(out.p_t) && std::isfinite(out.p_s) &&
        std::isfinite(out.p_r)) ||
      out.p_b < pressure_floor || out.p_t < pressure_floor) {
    return false;
  }
  *z = out;
  if (q_start != nullptr) {
    q_start[0] = f1.q_s();
    q_start[1] = f1.q_r();
  }
  return true;
}

}  // namespace roadsim::hydraulics
