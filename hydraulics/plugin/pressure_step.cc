#include "pressure_step.h"

#include <cmath>

#include "chamber.h"
#include "linear_algebra.h"
#include "servovalve.h"

namespace roadsim::hydraulics {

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
  const Chambers& ch = chambers;
  const double tolerance = kNewtonTolerance * (ports.affine ? pump_pressure : supply_pressure);
  const double pb0 = z->p_b, pt0 = z->p_t;
  double u[4] = {z->p_b, z->p_t, z->p_s, z->p_r};
  for (int it = 0; it < iterations; ++it) {
    const OrificeFlows f = ComputeOrificeFlows(orifices, x_v, u[0], u[1], u[2], u[3]);
    const PressureRates r = ComputePressureRates(ch, x, v, u[0], u[1], f.q_b(), f.q_t());
    // d(q_b, q_t, q_s, q_r) / d(p_b, p_t, p_s, p_r)
    const double w1 = f.w[0] * f.dr[0], w2 = f.w[1] * f.dr[1], w3 = f.w[2] * f.dr[2],
                 w4 = f.w[3] * f.dr[3];
    const double cl = ch.leakage_internal;
    // residuals and Jacobian, rows: bottom, top, supply port, return port
    double res[4], jac[16] = {0};
    res[0] = u[0] - pb0 - h * r.dpb;
    res[1] = u[1] - pt0 - h * r.dpt;
    jac[0] = 1 - h * r.kb * (-w1 - w2 - cl - ch.leakage_external_bottom);
    jac[1] = -h * r.kb * cl;
    jac[4] = -h * r.kt * cl;
    jac[5] = 1 - h * r.kt * (-(w3 + w4) - cl - ch.leakage_external_top);
    int n = 2;
    if (ports.affine) {
      n = 4;
      jac[2] = -h * r.kb * w1;
      jac[3] = -h * r.kb * w2;
      jac[6] = -h * r.kt * w4;   // -q_t grows with p_s through orifice 4
      jac[7] = -h * r.kt * w3;   // and falls with p_r through orifice 3
      res[2] = u[2] - ports.a_s - ports.b_s * f.q_s();
      jac[8] = ports.b_s * w1;
      jac[9] = ports.b_s * w4;
      jac[10] = 1 - ports.b_s * (w1 + w4);
      res[3] = u[3] - ports.a_r + ports.b_r * f.q_r();
      jac[12] = ports.b_r * w2;
      jac[13] = ports.b_r * w3;
      jac[15] = 1 - ports.b_r * (w2 + w3);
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

}  // namespace roadsim::hydraulics
