#include "line_modes.h"

#include <cmath>
#include <complex>
#include <string>
#include <vector>

#include "linear_algebra.h"
#include "modal_form.h"

namespace roadsim::hydraulics {
namespace {

using Complex = std::complex<double>;

// I0(z) / I2(z) for complex z with Re z > 0: power series for small |z|, the large-argument
// expansion (the common factor e^z / sqrt(2 pi z) cancels) otherwise.
Complex BesselRatio(Complex z) {
  if (std::abs(z) < 18.0) {
    const Complex q = 0.25 * z * z;
    Complex t0 = 1.0, s0 = 1.0, t2 = 1.0, s2 = 1.0;
    for (int k = 1; k < 400; ++k) {
      t0 *= q / double(k * k);
      t2 *= q / double(k * (k + 2));
      s0 += t0;
      s2 += t2;
      if (std::abs(t0) < 1e-17 * std::abs(s0) && std::abs(t2) < 1e-17 * std::abs(s2)) break;
    }
    return s0 / (0.5 * q * s2);  // I2 = (z/2)^2 / 2! * s2
  }
  auto series = [&](double nu) {
    const double mu = 4 * nu * nu;
    Complex term = 1.0, sum = 1.0;
    for (int k = 1; k < 40; ++k) {
      const double odd = 2 * k - 1;
      const Complex next = -term * (mu - odd * odd) / (double(k) * 8.0 * z);
      if (std::abs(next) > std::abs(term)) break;  // asymptotic series: stop at the smallest term
      term = next;
      sum += term;
      if (std::abs(term) < 1e-17 * std::abs(sum)) break;
    }
    return sum;
  };
  return series(0) / series(2);
}

Complex DissipativeGamma(Complex s_bar, double dn) {
  return dn * s_bar * std::sqrt(BesselRatio(std::sqrt(s_bar)));
}

void Inverse2(const double m[4], double out[4]) {
  const double det = m[0] * m[3] - m[1] * m[2];
  out[0] = m[3] / det;
  out[1] = -m[1] / det;
  out[2] = -m[2] / det;
  out[3] = m[0] / det;
}

// One pressure-in/pressure-out section (Eq 3.8-3.14): 2*modes states, inputs (p_u, q_d),
// outputs (p_d, q_u) = sum of the modal states.
struct Section {
  int n;
  std::vector<double> a, b;  // n*n, n*2 (G applied)
};

bool BuildSection(const LineSection& line, int modes, bool dissipative, Section* out,
                  std::string* error) {
  const double z0 = line.Impedance(), wc = line.ViscosityFrequency(), c = line.WaveSpeed();
  const double l = line.length, dn = line.DissipationNumber();
  const int n = 2 * modes;
  out->n = n;
  out->a.assign(n * n, 0.0);
  std::vector<double> b(n * 2, 0.0);
  double total[4] = {0, 0, 0, 0};  // sum of A_i^-1 B_i
  for (int i = 1; i <= modes; ++i) {
    double alpha = 1, beta = 1;
    if (dissipative) {
      Complex pole;
      if (!DissipativePole(i, dn, &pole)) {
        *error = "no dissipative pole found for line mode " + std::to_string(i);
        return false;
      }
      const double w_ci = M_PI * (i - 0.5) / dn, w_n = std::abs(pole);
      alpha = w_ci / w_n;
      beta = (-pole.real() / w_n) * w_ci / 4;
    }
    const double sign = (i % 2 == 1) ? 1.0 : -1.0;
    const double w_ci = M_PI * (i - 0.5) * c / l;  // Eq 3.9
    const double ai[4] = {0, sign * z0 * w_ci, -sign * w_ci / (z0 * alpha * alpha),
                          -8 * wc * beta / alpha};
    const double bi[4] = {0, -2 * z0 * c / l, 2 * c / (l * z0 * alpha * alpha), 0};
    const int r = 2 * (i - 1);
    for (int p = 0; p < 2; ++p) {
      for (int q = 0; q < 2; ++q) {
        out->a[(r + p) * n + r + q] = ai[2 * p + q];
        b[(r + p) * 2 + q] = bi[2 * p + q];
      }
    }
    double inv[4];
    Inverse2(ai, inv);
    for (int p = 0; p < 2; ++p) {
      for (int q = 0; q < 2; ++q) {
        total[2 * p + q] += inv[2 * p] * bi[q] + inv[2 * p + 1] * bi[2 + q];
      }
    }
  }
  // G = -(sum A_i^-1 B_i)^-1 [[1, -8 Z_0 D_n], [0, 1]]   (Eq 3.14)
  const double target[4] = {1, -8 * z0 * dn, 0, 1};
  double inv[4];
  Inverse2(total, inv);
  double g[4];
  for (int p = 0; p < 2; ++p) {
    for (int q = 0; q < 2; ++q) {
      g[2 * p + q] = -(inv[2 * p] * target[q] + inv[2 * p + 1] * target[2 + q]);
    }
  }
  out->b.assign(n * 2, 0.0);
  for (int r = 0; r < n; ++r) {
    for (int q = 0; q < 2; ++q) {
      out->b[r * 2 + q] = b[r * 2] * g[q] + b[r * 2 + 1] * g[2 + q];
    }
  }
  return true;
}

}  // namespace

double LineSection::WaveSpeed() const { return std::sqrt(bulk_modulus / density); }
double LineSection::DissipationNumber() const {
  return 4 * length * viscosity / (WaveSpeed() * diameter * diameter);
}
double LineSection::Impedance() const {
  return 4 * density * WaveSpeed() / (M_PI * diameter * diameter);
}
double LineSection::ViscosityFrequency() const {
  return viscosity / (0.25 * diameter * diameter);
}

bool DissipativePole(int mode, double dn, std::complex<double>* pole) {
  const Complex target(0, M_PI * (mode - 0.5));
  const double lam = M_PI * (mode - 0.5) / dn;
  Complex s = -4.0 + std::sqrt(Complex(16 - lam * lam, 0));  // the linear-friction pole
  if (s.imag() < 0) s = std::conj(s);
  for (int it = 0; it < 100; ++it) {
    const double h = 1e-7 * std::abs(s);
    const Complex f = DissipativeGamma(s, dn) - target;
    const Complex df = (DissipativeGamma(s + h, dn) - DissipativeGamma(s - h, dn)) / (2 * h);
    const Complex step = f / df;
    s -= step;
    if (!std::isfinite(s.real()) || !std::isfinite(s.imag())) return false;
    if (std::abs(step) < 1e-13 * std::abs(s)) {
      *pole = s;
      return true;
    }
  }
  return false;
}

bool BuildSide(const LineSide& side, bool close_coupled, int modes, bool dissipative,
               SideSystem* out, std::string* error) {
  Section s1, s2;
  if (!BuildSection(side.section_1, modes, dissipative, &s1, error)) return false;
  if (!close_coupled && !BuildSection(side.section_2, modes, dissipative, &s2, error)) {
    return false;
  }
  const int n1 = s1.n, n2 = close_coupled ? 0 : s2.n, na = 2, n = n1 + n2 + na;
  const int o2 = n1, oa = n1 + n2;
  const double r = side.hsm_resistance;
  // branch (Eq 3.25, first-order term only): x_a' = w_c (-8 x_a + [1 -1; 1 -1]/(Z0 Dn) (p_H, p_gas))
  const double wcb = side.branch.ViscosityFrequency();
  const double gb = wcb / (side.branch.Impedance() * side.branch.DissipationNumber());

  // q_d1 = e_q x + f_q u, p_H = e_p x + f_p u
  std::vector<double> e_q(n, 0.0), e_p(n, 0.0);
  double f_q[3] = {0, 0, 0}, f_p[3];
  e_q[oa] = 1.0;  // branch upstream flow
  if (close_coupled) {
    f_q[2] = 1.0;
  } else {
    for (int k = 0; k < n2; k += 2) e_q[o2 + k + 1] = 1.0;  // q_u2 = sum of odd states
  }
  for (int k = 0; k < n; ++k) e_p[k] = -r * e_q[k];
  for (int k = 0; k < n1; k += 2) e_p[k] += 1.0;  // p_d1 = sum of even states of section I
  for (int j = 0; j < 3; ++j) f_p[j] = -r * f_q[j];

  out->n = n;
  out->a.assign(n * n, 0.0);
  out->b.assign(n * 3, 0.0);
  auto A = [&](int i, int j) -> double& { return out->a[i * n + j]; };
  auto B = [&](int i, int j) -> double& { return out->b[i * 3 + j]; };
  // section I: inputs (p_src, q_d1)
  for (int i = 0; i < n1; ++i) {
    for (int j = 0; j < n1; ++j) A(i, j) += s1.a[i * n1 + j];
    B(i, 0) += s1.b[i * 2];
    for (int j = 0; j < n; ++j) A(i, j) += s1.b[i * 2 + 1] * e_q[j];
    for (int j = 0; j < 3; ++j) B(i, j) += s1.b[i * 2 + 1] * f_q[j];
  }
  // accumulator branch: inputs (p_H, p_gas)
  for (int i = 0; i < na; ++i) {
    A(oa + i, oa + i) += -8 * wcb;
    for (int j = 0; j < n; ++j) A(oa + i, j) += gb * e_p[j];
    for (int j = 0; j < 3; ++j) B(oa + i, j) += gb * f_p[j];
    B(oa + i, 1) += -gb;
  }
  // section II: inputs (p_H, q_v)
  for (int i = 0; i < n2; ++i) {
    for (int j = 0; j < n2; ++j) A(o2 + i, o2 + j) += s2.a[i * n2 + j];
    for (int j = 0; j < n; ++j) A(o2 + i, j) += s2.b[i * 2] * e_p[j];
    for (int j = 0; j < 3; ++j) B(o2 + i, j) += s2.b[i * 2] * f_p[j];
    B(o2 + i, 2) += s2.b[i * 2 + 1];
  }
  out->c.assign(3 * n, 0.0);
  out->d.assign(9, 0.0);
  if (close_coupled) {
    for (int j = 0; j < n; ++j) out->c[j] = e_p[j];
    for (int j = 0; j < 3; ++j) out->d[j] = f_p[j];
  } else {
    for (int k = 0; k < n2; k += 2) out->c[o2 + k] = 1.0;  // p_d2
  }
  for (int k = 0; k < n1; k += 2) out->c[n + k + 1] = 1.0;  // q_u1
  out->c[2 * n + oa + 1] = 1.0;                             // branch downstream flow
  return true;
}

namespace {

// expm(M) of the row-major m x m M by scaling and squaring of a Taylor series, on the
// balanced D^-1 M D (states and inputs mix Pa and m^3/s, so rows differ by ~1e12
// unbalanced): writes expm(M) = D expm(D^-1 M D) D^-1 to *e.
void BalancedExpm(std::vector<double> aug, int m, std::vector<double>* e) {
  const std::vector<double> balance = Balance(&aug, m);  // Parlett-Reinsch, powers of 2
  double norm = 0;
  for (int i = 0; i < m; ++i) {
    double row = 0;
    for (int j = 0; j < m; ++j) row += std::fabs(aug[i * m + j]);
    norm = std::fmax(norm, row);
  }
  int squarings = 0;
  while (norm > 0.25) {
    norm *= 0.5;
    ++squarings;
  }
  const double scale = std::ldexp(1.0, -squarings);
  for (double& v : aug) v *= scale;
  std::vector<double> term(m * m, 0.0), next;
  e->assign(m * m, 0.0);
  for (int i = 0; i < m; ++i) (*e)[i * m + i] = term[i * m + i] = 1.0;
  for (int k = 1; k <= 16; ++k) {
    next = MatMul(term, aug, m, m, m);
    for (int i = 0; i < m * m; ++i) {
      term[i] = next[i] / k;
      (*e)[i] += term[i];
    }
  }
  for (int k = 0; k < squarings; ++k) {
    next = MatMul(*e, *e, m, m, m);
    e->swap(next);
  }
  for (int i = 0; i < m; ++i) {
    for (int j = 0; j < m; ++j) (*e)[i * m + j] = balance[i] * (*e)[i * m + j] / balance[j];
  }
}

// The augmented M = [[a h, b h, 0], [0, 0, r], [0, 0, 0]] of n + 3 + ramps rows, r the
// 3 x ramps selection of the inputs that ramp (zero for none).
std::vector<double> Augmented(const SideSystem& s, double h, int ramps, int ramp_input) {
  const int n = s.n, m = n + 3 + ramps;
  std::vector<double> aug(m * m, 0.0);
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < n; ++j) aug[i * m + j] = s.a[i * n + j] * h;
    for (int j = 0; j < 3; ++j) aug[i * m + n + j] = s.b[i * 3 + j] * h;
  }
  if (ramps > 0) aug[(n + ramp_input) * m + n + 3] = 1.0;
  return aug;
}

}  // namespace

void Discretise(const SideSystem& s, double h, std::vector<double>* phi,
                std::vector<double>* gamma) {
  // expm of the augmented M = [[a h, b h], [0, 0]]
  const int n = s.n, m = n + 3;
  std::vector<double> e;
  BalancedExpm(Augmented(s, h, 0, 0), m, &e);
  phi->assign(n * n, 0.0);
  gamma->assign(n * 3, 0.0);
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < n; ++j) (*phi)[i * n + j] = e[i * m + j];
    for (int j = 0; j < 3; ++j) (*gamma)[i * 3 + j] = e[i * m + n + j];
  }
}

void RampResponse(const SideSystem& s, double h, int input, std::vector<double>* ramp) {
  // the input u_j = t / h over the step is the state of u_j' = delta / h with delta = 1:
  // the last column of expm([[a h, b h, 0], [0, 0, e_j], [0, 0, 0]])
  const int n = s.n, m = n + 4;
  std::vector<double> e;
  BalancedExpm(Augmented(s, h, 1, input), m, &e);
  ramp->assign(n, 0.0);
  for (int i = 0; i < n; ++i) (*ramp)[i] = e[i * m + n + 3];
}

bool RestState(const SideSystem& s, const double u[3], std::vector<double>* x) {
  x->assign(s.n, 0.0);
  for (int i = 0; i < s.n; ++i) {
    for (int j = 0; j < 3; ++j) (*x)[i] -= s.b[i * 3 + j] * u[j];
  }
  std::vector<double> a = s.a;
  return SolveInPlace(a.data(), s.n, x->data(), 1);
}

}  // namespace roadsim::hydraulics
