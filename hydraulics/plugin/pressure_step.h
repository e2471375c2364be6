// The implicit (backward-Euler) step of the chamber pressures, Eq 3.36-3.40, with the
// valve-port pressures either fixed or solved together with the chambers.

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
// held valve flows, p_s = a_s + b_s q_s and p_r = a_r - b_r q_r (the lines' response to
// the flows, see line_step.h).
struct PortModel {
  bool affine;
  double a_s, b_s, a_r, b_r;  // [Pa], [Pa s/m^3]

  static PortModel Held() { return {false, 0, 0, 0, 0}; }
  static PortModel Affine(double a_s, double b_s, double a_r, double b_r) {
    return {true, a_s, b_s, a_r, b_r};
  }
};

// The chambers and valve of one actuator, stepped implicitly: a backward-Euler step of
// length h [s] of the chamber pressures from *z for piston position x [m], velocity v
// [m/s] and spool position x_v [m] at the step's end, by Newton's method until the update
// is below kNewtonTolerance of the supply pressure [Pa] (p_S for held ports, the pump's for
// affine ones). Returns false (*z unchanged) if Newton fails.
//
// kNewtonTolerance = 1e-6 (~20 Pa at 20.7 MPa): Newton converges quadratically on the
// smoothed orifice law, so the last update leaves the iterate ~(1e-6)^2 p_S from the root.
// Against a 1e-12 stop (measured, 1 s runs): the single actuator's open-loop signals move by
// < 1e-12 of their range without lines and < 2e-8 with them, the four-post under PID + Delta p
// by < 1e-11; the step costs 0.8x (roadsim bench, fourpost_step_vs_bare_mechanics_ratio).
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
  bool Solve(double h, double x, double v, double x_v, const PortModel& ports, int iterations,
             PortState* z) const;
};

}  // namespace roadsim::hydraulics

#endif  // ROADSIM_HYDRAULICS_PLUGIN_PRESSURE_STEP_H_
