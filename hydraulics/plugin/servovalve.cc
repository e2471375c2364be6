#include "servovalve.h"

#include <cmath>

#include "orifice_flow.h"

namespace roadsim::hydraulics {

void OrificeWeights(const ValveOrifices& v, double x_v, double w[4]) {
  w[0] = v.kv[0] * Sg(x_v + v.lap[0]);   // supply -> bottom
  w[1] = v.kv[1] * Sg(-x_v + v.lap[1]);  // bottom -> return
  w[2] = v.kv[2] * Sg(x_v + v.lap[2]);   // top -> return
  w[3] = v.kv[3] * Sg(-x_v + v.lap[3]);  // supply -> top
}

OrificeFlows ComputeOrificeFlows(const ValveOrifices& v, double x_v, double p_b, double p_t,
                                 double p_s, double p_r) {
  double w[4];
  OrificeWeights(v, x_v, w);
  return ComputeOrificeFlows(v, w, p_b, p_t, p_s, p_r);
}

OrificeFlows ComputeOrificeFlows(const ValveOrifices& v, const double w[4], double p_b, double p_t,
                                 double p_s, double p_r) {
  const double dp_t = v.transition_pressure;
  OrificeFlows f;
  for (int k = 0; k < 4; ++k) f.w[k] = w[k];
  f.r[0] = SignedRoot(p_s - p_b, dp_t, &f.dr[0]);
  f.r[1] = SignedRoot(p_b - p_r, dp_t, &f.dr[1]);
  f.r[2] = SignedRoot(p_t - p_r, dp_t, &f.dr[2]);
  f.r[3] = SignedRoot(p_s - p_t, dp_t, &f.dr[3]);
  return f;
}

namespace {

// expm of a 3x3 matrix by scaling and squaring of a Taylor series.
void Expm3(const double a[9], double out[9]) {
  double norm = 0;
  for (int i = 0; i < 9; ++i) norm = std::fmax(norm, std::fabs(a[i]));
  int squarings = 0;
  double scale = 1.0;
  while (norm * scale * 3 > 0.25) {
    scale *= 0.5;
    ++squarings;
  }
  double term[9], next[9];
  for (int i = 0; i < 9; ++i) {
    out[i] = (i % 4 == 0) ? 1.0 : 0.0;
    term[i] = out[i];
  }
  for (int k = 1; k <= 18; ++k) {
    for (int r = 0; r < 3; ++r) {
      for (int c = 0; c < 3; ++c) {
        double s = 0;
        for (int j = 0; j < 3; ++j) s += term[3 * r + j] * a[3 * j + c] * scale;
        next[3 * r + c] = s / k;
      }
    }
    for (int i = 0; i < 9; ++i) {
      term[i] = next[i];
      out[i] += term[i];
    }
  }
  for (int s = 0; s < squarings; ++s) {
    for (int r = 0; r < 3; ++r) {
      for (int c = 0; c < 3; ++c) {
        double v = 0;
        for (int j = 0; j < 3; ++j) v += out[3 * r + j] * out[3 * j + c];
        next[3 * r + c] = v;
      }
    }
    for (int i = 0; i < 9; ++i) out[i] = next[i];
  }
}

}  // namespace

SpoolStep DiscretiseSpool(double omega, double zeta, double h) {
  // augmented system [x, v, u]' = [[0, 1, 0], [-w^2, -2 zeta w, w^2], [0, 0, 0]] [x, v, u]
  const double a[9] = {0, h, 0, -omega * omega * h, -2 * zeta * omega * h, omega * omega * h,
                       0, 0, 0};
  double e[9];
  Expm3(a, e);
  SpoolStep s;
  s.phi[0] = e[0];
  s.phi[1] = e[1];
  s.phi[2] = e[3];
  s.phi[3] = e[4];
  s.gamma[0] = e[2];
  s.gamma[1] = e[5];
  return s;
}

}  // namespace roadsim::hydraulics
