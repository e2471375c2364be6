// Supply and return lines with accumulators (thesis Sec. 3.2, Fig 3.9), as one linear
// system per side; mirrors roadsim/hydraulics/{line_modes,supply_lines}.py.
//
// A side (supply or return) is a source pressure p_src -> hose SECTION I (pressure-in/
// pressure-out modes, Eq 3.8-3.14, with G and optional dissipative corrections alpha_i,
// beta_i) -> HSM resistance (Eq 3.1) -> HSM node, with a branch to a polytropic gas
// accumulator (Eq 3.34) through a short line (its R-L term, Eq 3.30) -> hose SECTION II
// (removed when close-coupled) -> the valve port. Inputs u = (p_src, p_gas, q_v), q_v the
// flow from the line into the valve (for the return side: toward the valve); outputs
// y = (p_valve, q_src, q_acc) = C x + D u. The gas is integrated outside this system.

#ifndef ROADSIM_HYDRAULICS_PLUGIN_LINE_MODES_H_
#define ROADSIM_HYDRAULICS_PLUGIN_LINE_MODES_H_

#include <complex>
#include <string>
#include <vector>

namespace roadsim::hydraulics {

struct LineSection {
  double length, diameter, density, viscosity, bulk_modulus;  // SI
  double WaveSpeed() const;
  double DissipationNumber() const;  // D_n, Eq 3.5
  double Impedance() const;          // Z_0, Eq 3.6
  double ViscosityFrequency() const; // w_c = nu / r_0^2
};

struct Accumulator {
  double capacity;    // gas volume at precharge [m^3]
  double precharge;   // [Pa]
  double polytropic;  // m
  // the gas volume charged slowly (isothermally, Boyle) from the precharge to p [Pa]: V_0 p_0 / p [m^3]
  double ChargedVolume(double p) const { return capacity * precharge / p; }
};

struct LineSide {
  LineSection section_1, section_2, branch;
  Accumulator accumulator;
  double hsm_resistance;   // [Pa s/m^3]
  double source_pressure;  // pump or tank [Pa]
};

// Upper-half-plane blocked-line pole s_bar (normalised by w_c) of the dissipative model,
// mode = 1, 2, ...: the root of Gamma(s_bar) = j pi (mode - 1/2). Returns false if Newton
// fails.
bool DissipativePole(int mode, double dissipation_number, std::complex<double>* pole);

// Dense row-major linear system of one side, x' = a x + b u, y = c x + d u.
struct SideSystem {
  int n = 0;
  std::vector<double> a, b, c, d;  // n*n, n*3, 3*n, 3*3
};

// Builds the side; returns false (with *error set) if a dissipative pole is not found.
bool BuildSide(const LineSide& side, bool close_coupled, int modes, bool dissipative,
               SideSystem* out, std::string* error);

// Exact zero-order-hold discretisation over h: phi = e^{a h}, gamma = int_0^h e^{a t} dt b.
void Discretise(const SideSystem& s, double h, std::vector<double>* phi,
                std::vector<double>* gamma);

// The response at h from rest to input `input` rising linearly from 0 to 1 over [0, h]:
// int_0^h e^{a (h - t)} b_input t / h dt (n values; a first-order hold's ramp).
void RampResponse(const SideSystem& s, double h, int input, std::vector<double>* ramp);

// The state at rest for constant input u: -a^-1 b u. Returns false if a is singular.
bool RestState(const SideSystem& s, const double u[3], std::vector<double>* x);

}  // namespace roadsim::hydraulics

#endif  // ROADSIM_HYDRAULICS_PLUGIN_LINE_MODES_H_
