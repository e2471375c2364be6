#include "modal_form.h"

#include <algorithm>
#include <cmath>
#include <complex>
#include <limits>
#include <string>
#include <utility>
#include <vector>

#include "linear_algebra.h"

namespace roadsim::hydraulics {
namespace {

using Complex = std::complex<double>;
constexpr double kEps = std::numeric_limits<double>::epsilon();

// The Givens rotation G = [[c, s], [-conj(s), c]] (c real) with G (f, g) = (r, 0).
struct Givens {
  double c;
  Complex s;
  Givens(Complex f, Complex g) {
    const double af = std::abs(f), norm = std::hypot(af, std::abs(g));
    if (norm == 0) {
      c = 1, s = 0;
    } else if (af == 0) {
      c = 0, s = 1;
    } else {
      c = af / norm;
      s = (f / af) * std::conj(g) / norm;
    }
  }
  // rows p, q of h (row-major, n columns) from the left, columns j0..j1
  void Left(std::vector<Complex>* h, int n, int p, int q, int j0, int j1) const {
    for (int j = j0; j <= j1; ++j) {
      const Complex x = (*h)[p * n + j], y = (*h)[q * n + j];
      (*h)[p * n + j] = c * x + s * y;
      (*h)[q * n + j] = -std::conj(s) * x + c * y;
    }
  }
  // columns p, q of h times G^H from the right, rows i0..i1
  void Right(std::vector<Complex>* h, int n, int p, int q, int i0, int i1) const {
    for (int i = i0; i <= i1; ++i) {
      const Complex x = (*h)[i * n + p], y = (*h)[i * n + q];
      (*h)[i * n + p] = x * c + y * std::conj(s);
      (*h)[i * n + q] = -x * s + y * c;
    }
  }
};

// Eigenvalues of the n x n matrix h (row-major): Hessenberg reduction by Givens
// similarity rotations, then single-shift QR steps (Wilkinson shift, an exceptional
// shift every 10 iterations without deflation) on the active window.
bool Eigenvalues(std::vector<Complex> h, int n, std::vector<Complex>* lambda) {
  for (int k = 0; k + 2 < n; ++k) {
    for (int i = n - 1; i > k + 1; --i) {
      const Givens g(h[(i - 1) * n + k], h[i * n + k]);
      g.Left(&h, n, i - 1, i, k, n - 1);
      g.Right(&h, n, i - 1, i, 0, n - 1);
      h[i * n + k] = 0;
    }
  }
  lambda->assign(n, 0.0);
  int hi = n - 1, iterations = 0;
  std::vector<Givens> rotations;
  while (hi >= 0) {
    int lo = hi;
    while (lo > 0 && std::abs(h[lo * n + lo - 1]) >
                         kEps * (std::abs(h[(lo - 1) * n + lo - 1]) + std::abs(h[lo * n + lo]))) {
      --lo;
    }
    if (lo == hi) {  // h[hi][hi] deflated
      (*lambda)[hi] = h[hi * n + hi];
      --hi;
      iterations = 0;
      continue;
    }
    if (lo > 0) h[lo * n + lo - 1] = 0;
    if (++iterations > 300) return false;
    // the eigenvalue of the trailing 2x2 block nearer its last diagonal entry
    const Complex a = h[(hi - 1) * n + hi - 1], b = h[(hi - 1) * n + hi];
    const Complex c = h[hi * n + hi - 1], d = h[hi * n + hi];
    const Complex half_trace = 0.5 * (a + d), root = std::sqrt(half_trace * half_trace - (a * d - b * c));
    Complex mu = std::abs(half_trace + root - d) < std::abs(half_trace - root - d) ? half_trace + root
                                                                                 : half_trace - root;
    if (iterations % 10 == 0) mu = d + 0.75 * std::abs(c);
    // one QR step on the window lo..hi: h - mu I = QR, h <- RQ + mu I
    for (int i = lo; i <= hi; ++i) h[i * n + i] -= mu;
    rotations.clear();
    for (int k = lo; k < hi; ++k) {
      rotations.emplace_back(h[k * n + k], h[(k + 1) * n + k]);
      rotations.back().Left(&h, n, k, k + 1, k, hi);
      h[(k + 1) * n + k] = 0;
    }
    for (int k = lo; k < hi; ++k) rotations[k - lo].Right(&h, n, k, k + 1, lo, std::min(k + 2, hi));
    for (int i = lo; i <= hi; ++i) h[i * n + i] += mu;
  }
  return true;
}

// The eigenvector of the n x n matrix m for its eigenvalue lambda, by two steps of inverse
// iteration from (1, ..., 1) with (m - lambda I) factored once (Gaussian elimination,
// partial pivoting; a zero pivot replaced by eps ||m||), scaled to a largest entry of 1.
std::vector<Complex> Eigenvector(const std::vector<Complex>& m, int n, Complex lambda) {
  double norm = 0;
  for (const Complex& v : m) norm = std::fmax(norm, std::abs(v));
  std::vector<Complex> lu = m;
  for (int i = 0; i < n; ++i) lu[i * n + i] -= lambda;
  std::vector<int> perm(n);
  for (int k = 0; k < n; ++k) {
    int piv = k;
    for (int i = k + 1; i < n; ++i) {
      if (std::abs(lu[i * n + k]) > std::abs(lu[piv * n + k])) piv = i;
    }
    perm[k] = piv;
    if (piv != k) {
      for (int j = 0; j < n; ++j) std::swap(lu[k * n + j], lu[piv * n + j]);
    }
    if (std::abs(lu[k * n + k]) < kEps * norm) lu[k * n + k] = kEps * norm;
    for (int i = k + 1; i < n; ++i) {
      const Complex f = lu[i * n + k] / lu[k * n + k];
      lu[i * n + k] = f;
      for (int j = k + 1; j < n; ++j) lu[i * n + j] -= f * lu[k * n + j];
    }
  }
  std::vector<Complex> v(n, 1.0);
  for (int step = 0; step < 2; ++step) {
    for (int k = 0; k < n; ++k) {
      std::swap(v[k], v[perm[k]]);
      for (int i = k + 1; i < n; ++i) v[i] -= lu[i * n + k] * v[k];
    }
    for (int k = n - 1; k >= 0; --k) {
      for (int j = k + 1; j < n; ++j) v[k] -= lu[k * n + j] * v[j];
      v[k] /= lu[k * n + k];
    }
    Complex largest = 0;
    for (const Complex& x : v) {
      if (std::abs(x) > std::abs(largest)) largest = x;
    }
    for (Complex& x : v) x /= largest;
  }
  return v;
}

}  // namespace

std::vector<double> Balance(std::vector<double>* m, int n) {
  std::vector<double>& a = *m;
  std::vector<double> balance(n, 1.0);
  for (int sweep = 0; sweep < 50; ++sweep) {
    bool done = true;
    for (int i = 0; i < n; ++i) {
      double c = 0, r = 0;
      for (int j = 0; j < n; ++j) {
        if (j == i) continue;
        c += std::fabs(a[j * n + i]);
        r += std::fabs(a[i * n + j]);
      }
      if (c == 0 || r == 0) continue;
      double f = 1;
      const double total = c + r;
      while (c < r / 2) { c *= 2; r /= 2; f *= 2; }
      while (c >= r * 2) { c /= 2; r *= 2; f /= 2; }
      if (c + r < 0.95 * total) {
        done = false;
        balance[i] *= f;
        for (int j = 0; j < n; ++j) a[i * n + j] /= f;
        for (int j = 0; j < n; ++j) a[j * n + i] *= f;
      }
    }
    if (done) break;
  }
  return balance;
}

bool ModalForm(const std::vector<double>& a, int n, ModalBasis* out, std::string* error) {
  std::vector<double> balanced = a;
  const std::vector<double> d = Balance(&balanced, n);  // balanced = D^-1 a D
  const std::vector<Complex> m(balanced.begin(), balanced.end());
  std::vector<Complex> lambda;
  if (!Eigenvalues(m, n, &lambda)) {
    *error = "the line system's poles: QR iteration did not converge";
    return false;
  }
  // a real matrix: poles with Im > 0 stand for their pairs; |Im| at rounding level is real
  std::vector<Complex> upper, real;
  int lower = 0;
  for (const Complex& l : lambda) {
    const double tol = 1e-9 * std::abs(l);
    if (l.imag() > tol) upper.push_back(l);
    else if (l.imag() < -tol) ++lower;
    else real.emplace_back(l.real(), 0.0);
  }
  if (lower != int(upper.size())) {
    *error = "the line system's poles are not in conjugate pairs";
    return false;
  }
  out->pairs = int(upper.size());
  out->reals = int(real.size());
  // T = [Re v_1, Im v_1, ..., Re v_pairs, Im v_pairs, v_real...]: the pairs by rising
  // Im lambda, the real poles by rising lambda, each eigenvector v = D v_balanced scaled to
  // 1 at its largest entry (the convention supply_lines.LineSideModel.modal_basis repeats)
  const auto by_imag = [](const Complex& p, const Complex& q) { return p.imag() < q.imag(); };
  const auto by_real = [](const Complex& p, const Complex& q) { return p.real() < q.real(); };
  std::sort(upper.begin(), upper.end(), by_imag);
  std::sort(real.begin(), real.end(), by_real);
  const auto eigenvector = [&](Complex l) {
    std::vector<Complex> v = Eigenvector(m, n, l);
    int largest = 0;
    for (int i = 0; i < n; ++i) {
      v[i] *= d[i];
      if (std::abs(v[i]) > std::abs(v[largest])) largest = i;
    }
    const Complex scale = v[largest];
    for (Complex& x : v) x /= scale;
    return v;
  };
  out->t.assign(n * n, 0.0);
  int col = 0;
  for (const Complex& l : upper) {
    const std::vector<Complex> v = eigenvector(l);
    for (int i = 0; i < n; ++i) {
      out->t[i * n + col] = v[i].real();
      out->t[i * n + col + 1] = v[i].imag();
    }
    col += 2;
  }
  for (const Complex& l : real) {
    const std::vector<Complex> v = eigenvector(l);
    for (int i = 0; i < n; ++i) out->t[i * n + col] = v[i].real();
    ++col;
  }
  // T^-1 = (D^-1 T)^-1 D^-1: the elimination on the balanced rows (in raw units T's rows
  // differ by ~1e12, and partial pivoting then loses about 7 digits)
  std::vector<double> t_balanced(n * n);
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < n; ++j) t_balanced[i * n + j] = out->t[i * n + j] / d[i];
  }
  out->t_inv.assign(n * n, 0.0);
  for (int i = 0; i < n; ++i) out->t_inv[i * n + i] = 1.0;
  if (!SolveInPlace(t_balanced.data(), n, out->t_inv.data(), n)) {
    *error = "the line system's modal basis is singular";
    return false;
  }
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < n; ++j) out->t_inv[i * n + j] /= d[j];
  }
  return true;
}

}  // namespace roadsim::hydraulics
