// The supply and return lines coupled to the valve over one substep (Sec. 3.2, Fig 3.9):
// each side's linear line system (line_modes.h) integrated exactly with the valve flow held
// (Richardson) or ramping (Rosenbrock), the valve-port pressures solved implicitly with the
// chambers (pressure_step.h), and the
// accumulator gas and source volumes integrated beside it. Mirrors the line part of
// roadsim/hydraulics/reference.py.

#ifndef ROADSIM_HYDRAULICS_PLUGIN_LINE_STEP_H_
#define ROADSIM_HYDRAULICS_PLUGIN_LINE_STEP_H_

#include <vector>

#include <mujoco/mujoco.h>

#include "line_modes.h"
#include "modal_form.h"
#include "pressure_step.h"
#include "state_view.h"

namespace roadsim::hydraulics {

// One side's line system, discretised for the substep h (phi over h/2 twice gives h), in the
// modal coordinates z of modal_form.h (x = T z; the plugin state holds z): the free
// response at h is one 2x2 block of T^-1 phi(h) T per pole pair and a factor per real pole,
// so the step is linear in the number of modes. At h/2 only its valve pressure,
// c phi_half x, is needed: the row c_phi_half is kept, not a second product.
struct LinePlant {
  SideSystem sys;
  ModalBasis basis;
  std::vector<double> phi_pairs, phi_reals;  // pairs*4 (row-major 2x2 blocks), reals
  std::vector<double> c;  // 3*n: c T, the outputs (p_valve, q_src, q_acc) of z
  std::vector<double> gam_half, gam_full, phigam_half;  // n*3: T^-1 times each
  std::vector<double> c_phi_half;  // n: the valve-pressure row of c phi_half T
  double cg_full[3], cg_half[3], cpg_half[3];  // valve-pressure row times gam (+ d)
  // the response at h to the valve flow ramping from 0 to 1 over the step (first-order
  // hold, RampResponse): T^-1 times it (n) and its valve pressure (+ d)
  std::vector<double> gam_ramp;
  double cg_ramp;
};

LinePlant DiscretiseLines(const SideSystem& sys, const ModalBasis& basis, double h);

// The three implicit solves of one substep (h, and h/2 twice) with the lines, for the
// piston at the substep's midpoint (x_mid, v_mid) and end (x_end, v_end) and the spool at
// xv_mid, xv_end; updates the modal, gas and volume states of `lines` to the extrapolated
// values and leaves the full and two-half-step port states in *full, *half. sides[k] and
// plants[k] are the supply (0) and return (1) sides.
bool StepWithLines(const ImplicitPressureStep& step, const LineSide* const sides[2],
                   const LinePlant* const plants[2], LineStateView<mjtNum> lines, double h,
                   double x_mid, double v_mid, double x_end, double v_end, double xv_mid,
                   double xv_end, PortState* full, PortState* half);

// One ROS2 step (pressure_step.h) of the chambers and ports over h with the lines, the
// piston and spool at the substep's start and end. Each side's line is driven by the valve
// flow ramping linearly from the first stage's to the second's (a first-order hold, so the
// lines' fast modes follow the flow at the step's end and the coupling stays second
// order), its source and gas pressures held: the ports' end pressures are affine in the
// two flows. Updates the modal, gas and volume states of `lines` and leaves the chambers,
// ports and end flows in *z; returns false, changing neither, if the step refuses (its
// result below the pressure floor included; the caller then redoes the substep by the
// Richardson scheme).
bool RosenbrockWithLines(const RosenbrockPressureStep& step, const LineSide* const sides[2],
                         const LinePlant* const plants[2], LineStateView<mjtNum> lines, double h,
                         const StagePoint& start, const StagePoint& end, PortState* z);

// The line states at rest with the valve closed (Eq 3.15): every pressure equals its
// source's, the accumulators charged slowly (isothermally) to it from their precharge.
void ResetLines(const LineSide* const sides[2], const LinePlant* const plants[2],
                LineStateView<mjtNum> lines);

}  // namespace roadsim::hydraulics

#endif  // ROADSIM_HYDRAULICS_PLUGIN_LINE_STEP_H_
