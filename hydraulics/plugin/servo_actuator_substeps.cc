// ServoActuator::AdvanceStates: the spool, chamber-pressure and line states integrated over
// one MuJoCo step in config_.substeps substeps, each by the configured pressure scheme
// (pressure_step.h), with the valve current of each substep from its start's states (an
// inner loop samples there when due). With several substeps this is the multi-rate rig:
// the mechanics at MuJoCo's step, the hydraulics, valve and loop at timestep / substeps on
// the piston's motion over the step (docs/plugin.md, Multi-rate). A substep ROS2 cannot
// take is the Richardson scheme's; one whose Newton solves do not converge is retried in
// backward-Euler steps (RetrySubstep).

#include <cmath>

#include <mujoco/mujoco.h>

#include "line_step.h"
#include "pressure_step.h"
#include "servo_actuator.h"
#include "servo_actuator_schema.h"
#include "state_view.h"

namespace roadsim::hydraulics {
namespace {

// Substeps that Newton could not converge on at h or h/2 (seen where a piston enters an
// end-stop cushion and the pressure jumps across the orifices' smoothed zero-drop region)
// are retried as kRetrySteps backward-Euler steps of h / kRetrySteps, the spool taken
// linearly from x_v to its end value: first order but L-stable, and Newton starts much
// closer to the root. Only when those fail too is the step an integration failure.
constexpr int kRetrySteps = 8;

template <typename Position, typename Velocity>
bool RetrySubstep(const ImplicitPressureStep& step, double x_v, double xv_end, double tau, double h,
                  const Position& position, const Velocity& velocity, PortState* z) {
  PortState retry = *z;
  const double hj = h / kRetrySteps;
  for (int j = 1; j <= kRetrySteps; ++j) {
    const double t = tau + j * hj, share = static_cast<double>(j) / kRetrySteps;
    if (!step(hj, position(t), velocity(t), x_v + share * (xv_end - x_v), PortModel::Held(), &retry)) {
      return false;
    }
  }
  *z = retry;
  return true;
}

}  // namespace

void ServoActuator::AdvanceStates(const mjModel* m, const mjData* d, mjtNum* s, double x0,
                                  double v0, double accel, double a, int* flags) const {
  auto velocity = [&](double tau) { return v0 + accel * tau; };
  auto position = [&](double tau) { return x0 + v0 * tau + 0.5 * accel * tau * tau; };
  const double dt = m->opt.timestep;
  const int n = config_.substeps;
  const double h = dt / n;
  const bool dynamic = config_.valve_model == ValveModel::kSecondOrder;
  const Discretisation& discrete = DiscretisationFor(dt);
  const SpoolSteps& spool = discrete.spool;
  const bool lines = config_.lines.layout != LineLayout::kNone;
  const LinePlant* plants[2] = {&discrete.supply, &discrete.return_};
  const LineSide* sides[2] = {&config_.lines.supply, &config_.lines.return_};
  const ImplicitPressureStep step = PressureStep();
  const RosenbrockPressureStep rosenbrock{config_.chambers, config_.orifices, config_.pressure_floor};
  const PortModel held = PortModel::Held();

  const ActuatorStateView<mjtNum> st = ActuatorStates(s);
  double x_v = st.x_v(), v_v = st.v_v();
  PortState z{st.p_b(), st.p_t(), 0, 0, 0, 0};
  PortPressures(s, &z.p_s, &z.p_r);
  for (int k = 0; k < n; ++k) {
    const double tau = k * h;
    // the valve current held over the substep, from the states at its start; its steady
    // spool position
    const LoopMeasurement y{position(tau), velocity(tau), a, z.p_b, z.p_t, x_v, v_v, 0};
    const double x_ss = config_.valve_gain * Current(m, d, s, tau, y, flags);
    // spool at the substep's midpoint and end (exact for the held current), then stopped
    // at its travel
    double xv_mid = x_ss, xv_end = x_ss, vv_end = 0;
    if (dynamic) {
      xv_mid = spool.half.phi[0] * x_v + spool.half.phi[1] * v_v + spool.half.gamma[0] * x_ss;
      xv_end = spool.full.phi[0] * x_v + spool.full.phi[1] * v_v + spool.full.gamma[0] * x_ss;
      vv_end = spool.full.phi[2] * x_v + spool.full.phi[3] * v_v + spool.full.gamma[1] * x_ss;
    }
    xv_mid = SpoolStop(xv_mid, nullptr);
    xv_end = SpoolStop(xv_end, &vv_end);
    const double tm = tau + 0.5 * h, te = tau + h;
    bool ok = false;
    if (config_.pressure_scheme == PressureScheme::kRosenbrock) {
      // the spool enters the stages as the straight line with its path's change over the
      // substep and its mean (Simpson's rule, exact for a cubic): where the orifice openings
      // are linear in the spool (outside the lap region), the stages' trapezoid of them then
      // has Simpson's accuracy, not the trapezoid's (a static valve's spool follows the
      // current held from the substep's start)
      const double xv_start = dynamic ? x_v : xv_end;
      const double shift = (2.0 / 3.0) * (xv_mid - 0.5 * (xv_start + xv_end));
      const StagePoint start{position(tau), velocity(tau), xv_start + shift},
          end{position(te), velocity(te), xv_end + shift};
      // ROS2's R(z) is negative for z < -2.4 (down to -0.21): it can undershoot where the
      // solution stays above the pressure floor, and it rings where a piston in an end-stop
      // cushion compresses a chamber's dead volume (the post of tests/test_road_evaluation.py's
      // end-stop case then stays longer in the cushion and cavitates, which it does not
      // under the Richardson scheme). Such substeps (a result below the floor, which the
      // step refuses, or the piston beyond the stroke) are done by the Richardson scheme
      // below, whose backward Euler steps keep the floor's side.
      const double half_stroke = config_.chambers.half_stroke;
      if (std::fabs(start.x) <= half_stroke && std::fabs(end.x) <= half_stroke) {
        ok = lines ? RosenbrockWithLines(rosenbrock, sides, plants, LineStates(s), h, start, end, &z)
                   : rosenbrock(h, start, end, held, &z);
      }
    }
    if (!ok) {
      // backward Euler over h and over two h/2, Richardson-extrapolated: second order and
      // L-stable, so the stiff orifice dynamics near zero pressure drop stay damped
      PortState full = z, half = z;
      if (!lines) {
        ok = step(h, position(te), velocity(te), xv_end, held, &full) &&
             step(0.5 * h, position(tm), velocity(tm), xv_mid, held, &half) &&
             step(0.5 * h, position(te), velocity(te), xv_end, held, &half);
      } else {
        ok = StepWithLines(step, sides, plants, LineStates(s), h, position(tm), velocity(tm),
                           position(te), velocity(te), xv_mid, xv_end, &full, &half);
      }
      if (ok) {
        z.p_b = 2 * half.p_b - full.p_b;
        z.p_t = 2 * half.p_t - full.p_t;
        z.p_s = 2 * half.p_s - full.p_s;
        z.p_r = 2 * half.p_r - full.p_r;
      } else if (lines || !RetrySubstep(step, x_v, xv_end, tau, h, position, velocity, &z)) {
        *flags |= schema::kFaultIntegration;  // pressures held at their last good values
      }
    }
    if (z.p_b < config_.pressure_floor || z.p_t < config_.pressure_floor) {
      *flags |= schema::kFaultCavitation;
      z.p_b = std::fmax(z.p_b, config_.pressure_floor);
      z.p_t = std::fmax(z.p_t, config_.pressure_floor);
    }
    x_v = xv_end;
    v_v = vv_end;
  }
  st.p_b() = z.p_b;
  st.p_t() = z.p_t;
  st.x_v() = x_v;
  st.v_v() = v_v;
  if (lines) {
    const LineStateView<mjtNum> l = LineStates(s);
    l.supply_port_pressure() = z.p_s;
    l.return_port_pressure() = z.p_r;
  }
}

}  // namespace roadsim::hydraulics
