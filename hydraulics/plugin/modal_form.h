// The real modal form of a side's line system (line_modes.h): x = T z with T^-1 a T block
// diagonal, a 2x2 block [[sigma, omega], [-omega, sigma]] per complex pole pair
// sigma +- j omega (each line mode of Eq 3.8 a damped oscillator, moved by the couplings of
// Fig 3.9 at the HSM node) and a 1x1 block per real pole (the accumulator branch, Eq 3.25).
// In z the free response over a step is one 2x2 rotation-decay per pole pair, so the line
// step costs O(n) instead of the dense n x n product of phi(h) (issue 15).
//
// Eigenvalues by the shifted QR algorithm on the Hessenberg form (Golub and Van Loan,
// Matrix Computations, 4th ed., Sec. 7.4-7.5; here in complex arithmetic with Wilkinson
// shifts and Givens rotations), eigenvectors by inverse iteration (ibid. Sec. 7.6.1), both
// on the balanced matrix (Parlett-Reinsch: the states mix Pa and m^3/s).

#ifndef ROADSIM_HYDRAULICS_PLUGIN_MODAL_FORM_H_
#define ROADSIM_HYDRAULICS_PLUGIN_MODAL_FORM_H_

#include <string>
#include <vector>

namespace roadsim::hydraulics {

// x = T z: z holds `pairs` (real, imaginary) coordinate pairs, then `reals` real ones.
struct ModalBasis {
  int pairs = 0, reals = 0;
  std::vector<double> t, t_inv;  // n*n row-major
};

// The modal basis of the n x n row-major matrix a; false (with *error set) if the QR
// iteration does not converge, the poles are not conjugate pairs and real ones, or T is
// singular.
bool ModalForm(const std::vector<double>& a, int n, ModalBasis* out, std::string* error);

// Diagonal D (powers of 2) with D^-1 m D balanced (Parlett-Reinsch); m (n x n row-major)
// is replaced by D^-1 m D, the diagonal returned.
std::vector<double> Balance(std::vector<double>* m, int n);

}  // namespace roadsim::hydraulics

#endif  // ROADSIM_HYDRAULICS_PLUGIN_MODAL_FORM_H_
