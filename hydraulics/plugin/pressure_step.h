// The steps of the chamber pressures, Eq 3.36-3.40, with the valve-port pressures either
// fixed or solved together with the chambers: the two-stage Rosenbrock scheme ROS2
// (RosenbrockPressureStep, the default with lines) and backward Euler by Newton's method
// (ImplicitPressureStep, for the Richardson scheme, the default without lines, and the
// midpoint force; servo_actuator_schema.h, pressure_scheme).

#ifndef ROADSIM_HYDRAULICS_PLUGIN_PRESSURE_STEP_H_
#define ROADSIM_HYDRAULICS_PLUGIN_PRESSURE_STEP_H_

#include "chamber.h"
#include "servovalve.h"

namespace roadsim::hydraulics {

// Unknowns of one implicit step: chamber pressures and valve-port pressures [Pa], with the
// valve's supply draw q_s and return delivery q_r [m^3/s] at the solution.
struct PortState {
  double p_b, p_t, p_s, p_r, q_s, q_r;
};

// How the valve-port pressures respond over the step: held at their values in the state
// (a constant source, or the lines' pressures held for a midpoint force), or affine in the
// valve flows (the lines' response to them, see line_step.h): for flows held over the step
// p_s = a_s + b_s q_s and p_r = a_r - b_r q_r (backward Euler); for flows ramping from q0 at
// the step's start to q1 at its end p_s = a_s + (b_s - d_s) q0_s + d_s q1_s and
// p_r = a_r - (b_r - d_r) q0_r - d_r q1_r (Rosenbrock), d the response to the ramp's end.
struct PortModel {
  bool affine;
  double a_s, b_s, a_r, b_r;  // [Pa], [Pa s/m^3]
  double d_s, d_r;            // [Pa s/m^3]

  // The end pressures p_s, p_r [Pa] for the valve flows ramping from q0 to q1 [m^3/s]
  // (the Rosenbrock form above; affine ports only).
  double Supply(double q0, double q1) const { return a_s + (b_s - d_s) * q0 + d_s * q1; }
  double Return(double q0, double q1) const { return a_r - (b_r - d_r) * q0 - d_r * q1; }

  static PortModel Held() { return {false, 0, 0, 0, 0, 0, 0}; }
  static PortModel Affine(double a_s, double b_s, double a_r, double b_r, double d_s = 0,
                          double d_r = 0) {
    return {true, a_s, b_s, a_r, b_r, d_s, d_r};
  }
};

// The piston position x [m], velocity v [m/s] and spool position x_v [m] at one point of
// a step.
struct StagePoint {
  double x, v, x_v;
};

// One step of the chamber pressures by the two-stage Rosenbrock method ROS2 (Verwer, Spee,
// Blom and Hundsdorfer, SIAM J. Sci. Comput. 20 (1999) 1456-1480, Eq 2.3; Hairer and
// Wanner, Solving ODEs II, Sec. IV.7), for p' = f(t, p), p = (p_b, p_t):
//   W = I - gamma h J,  W k1 = h f(t_n, p_n) + gamma h^2 f_t,
//   W k2 = h f(t_n + h, p_n + k1) - 2 k1 - gamma h^2 f_t,  p_n+1 = p_n + 3/2 k1 + 1/2 k2.
// Its stability function R(z) = (1 + (1 - 2 gamma) z + (gamma^2 - 2 gamma + 1/2) z^2) /
// (1 - gamma z)^2 is A-stable for gamma >= 1/4, and gamma = 1 -+ 1/sqrt(2) are the roots of
// gamma^2 - 2 gamma + 1/2, so R(inf) = 0: L-stable, the stiff orifice dynamics near zero
// pressure drop are damped in one step. (L-stability is that of the exact Jacobian; with
// lines, W eliminates the ports through their held-flow slope while the second stage uses
// the ramp's, so for the port-coupled modes it holds only approximately; second order
// holds for any W.) gamma = 1 - 1/sqrt(2) is used: the smaller error constant of the two
// roots, and the more accurate against the SciPy reference (docs/plugin.md, Numerics, has
// the measured errors of both). Its R dips to -0.207 (at z = -8.2): a sign change, damped
// five-fold per step; where that rings (below the pressure floor and in an end-stop
// cushion) servo_actuator_substeps.cc uses the Richardson scheme instead. The caller
// passes the spool as the straight line with its path's mean over the step, so the
// stages' trapezoid of the openings has Simpson's accuracy (the Richardson scheme's
// midpoint rule has half the trapezoid's error). The method is second order
// for any W (a W-method): J is the Jacobian at the step's start (the chambers' with the
// ports held; with affine ports the ports eliminated through their linearised held-flow
// response), and h f_t is the difference of f at the step's end and start at the start's
// pressures (the lands' openings and the piston moved; with affine ports the roots
// linearised to the held-flow end pressures): its terms cancel to O(h^3), so an
// approximation keeps the order, while without it the stiff limit lags a moving
// equilibrium by O(h). Per step: one 2x2 factorisation, two orifice evaluations (the f_t
// difference reuses the first's roots), no iteration. With affine ports the port pressures
// at the step's end are the lines' response to the flows ramping from the first stage's
// to the second's, solved at the second stage with its flows linearised about the
// first's. *z gets the end pressures and the second stage's flows q_s, q_r; q_start (if
// given) the first's. Returns false (*z unchanged) if W is singular, a value is not
// finite or a chamber pressure ends below pressure_floor (R's undershoot; the caller then
// redoes the step by a scheme that keeps the floor's side, servo_actuator_substeps.cc).
struct RosenbrockPressureStep {
  const Chambers& chambers;
  const ValveOrifices& orifices;
  double pressure_floor;  // lowest chamber pressure accepted [Pa]

  bool operator()(double h, const StagePoint& start, const StagePoint& end, const PortModel& ports,
                  PortState* z, double q_start[2] = nullptr) const;
};

// The chambers and valve of one actuator, stepped implicitly: a backward-Euler step of
// length h [s] of the chamber pressures from *z for piston position x [m], velocity v
// [m/s] and spool position x_v [m] at the step's end, by Newton's method until the update
// is below kNewtonTolerance of the supply pressure [Pa] (p_S for held ports, the pump's for
// affine ones). Returns false (*z unchanged) if Newton fails.
//
// kNewtonTolerance = 1e-6 (~20 Pa at 20.7 MPa): Newton converges quadratically on the
// smoothed orifice law, so the last update leaves the iterate ~(1e-6)^2 p_S from the root;
// a tighter stop changes the signals by less than their round-off and costs time
// (docs/plugin.md, Numerics).
inline constexpr double kNewtonTolerance = 1e-6;
struct ImplicitPressureStep {
  const Chambers& chambers;
  const ValveOrifices& orifices;
  double supply_pressure;  // p_S of the constant source [Pa]
  double pump_pressure;    // with lines, the pump's [Pa]

  bool operator()(double h, double x, double v, double x_v, const PortModel& ports,
                  PortState* z) const;

  // The linearly implicit Euler step: the first Newton iterate from *z, taken as it is (a
  // prediction of the same first order; for the midpoint force of ComputeForce).
  bool LinearlyImplicit(double h, double x, double v, double x_v, const PortModel& ports,
                        PortState* z) const;

 private:
  // Newton's method of at most ``iterations`` updates on the block of Solve<n>
  bool Solve(double h, double x, double v, double x_v, const PortModel& ports, int iterations,
             PortState* z) const;
  // n = 2 (held ports) or 4 (affine): the block's size a constant, so its elimination unrolls
  template <int n>
  bool Solve(double h, double x, double v, double x_v, const PortModel& ports, int iterations,
             PortState* z) const;
};

}  // namespace roadsim::hydraulics

#endif  // ROADSIM_HYDRAULICS_PLUGIN_PRESSURE_STEP_H_
