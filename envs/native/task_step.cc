// The tracking task's agent step over n simulations, in one call: what envs/task.py's
// TrackingTask.after_step and observation compute (their docstrings and FourPostEnv's are
// the manual), with the arithmetic of the NumPy expressions they replace, operation for
// operation, so the doubles are the same bit for bit (tests/test_env_step_paths.py checks
// them against the named accessors). Its arguments are declared in task_step_schema.h;
// envs/task_step.py builds them once per layout and calls it through ctypes; nothing here
// allocates.
//
// Per row r, after the physics ran one agent period:
//   k_r += 1; the reference window starts at min(k_r, last window) (the table is padded)
//   e = x_p - x_d(k_r); sum e^2 += e^2; e / tracking scale              (Eq 5.15, the reward)
//   the termination reason, first of: a non-finite state entry (qpos, qvel, plugin state),
//   the plugin's diverged bit, its integration failure bit, a chamber pressure outside
//   (-0.1 p_S, 1.5 p_S), a plate past the stroke margin                  (task.TERMINATIONS)
//   truncated at the episode's last step unless terminated; a row that goes on gets its
//   next reference block in userdata                                    (set_reference_blocks)
//   observation entry j = (numerator_j - subtrahend_j) / scale_{r,j}    (the Observation table)

#include <cmath>
#include <cstdint>

#include "servo_actuator_schema.h"
#include "task_step_schema.h"

namespace {

using namespace roadsim::envs::task_step;
namespace actuator_state = roadsim::hydraulics::schema::actuator_state;
using roadsim::hydraulics::schema::kFaultDiverged;
using roadsim::hydraulics::schema::kFaultIntegration;

// Row r's sources: its MjData rows, its window from min(k_r, last window), the constants
// (stride 0), its specimen loads.
struct Row {
  const double* at[kSources];

  Row(const Arguments& a, int r) {
    for (int s = 0; s < kSources; ++s) at[s] = a.source[s] ? a.source[s] + r * a.stride[s] : nullptr;
    const int64_t start = a.k[r] < a.last_window ? a.k[r] : a.last_window;
    at[window] += start * a.block_size;
    at[specimen_load] = a.load + static_cast<int64_t>(r) * a.n_posts;
  }
  double operator()(int32_t source, int32_t column) const { return at[source][column]; }
  double Actuator(const Arguments& a, int post, int offset) const { return at[plugin_state][a.state[post] + offset]; }
};

// K_L x_p + B_L v_p per post of row r (physics.RigPhysics.load_forces), where the load is a
// specimen.
void SpecimenLoads(const Arguments& a, const Row& row, int r) {
  if (!a.spring) return;
  double* load = a.load + static_cast<int64_t>(r) * a.n_posts;
  for (int p = 0; p < a.n_posts; ++p) {
    load[p] = a.spring[p] * row(qpos, a.x[p]) + a.damper[p] * row(qvel, a.v[p]);
  }
}

void Observe(const Arguments& a, const Row& row, int r) {
  const double* scale = a.scale + static_cast<int64_t>(r) * a.size;
  double* out = a.observation + static_cast<int64_t>(r) * a.size;
  for (int j = 0; j < a.size; ++j) {
    out[j] = (row(a.num_source[j], a.num_column[j]) - row(a.sub_source[j], a.sub_column[j])) / scale[j];
  }
}

Reason Check(const Arguments& a, const Row& row, int r) {
  const Source checked[3] = {qpos, qvel, plugin_state};
  for (int s = 0; s < 3; ++s) {
    for (int c = 0; c < a.state_width[s]; ++c) {
      if (!std::isfinite(row(checked[s], c))) return non_finite;
    }
  }
  const int n = a.n_posts;
  bool diverged_bit = false, integration_bit = false;
  for (int p = 0; p < n; ++p) {
    const int64_t word = static_cast<int64_t>(row.Actuator(a, p, actuator_state::faults));  // finite: checked above
    diverged_bit |= (word & kFaultDiverged) != 0;
    integration_bit |= (word & kFaultIntegration) != 0;
  }
  if (diverged_bit) return diverged;
  if (integration_bit) return integration_failure;
  const double* lower = a.bounds + static_cast<int64_t>(r) * 6 * n;
  const double* upper = lower + 3 * n;
  bool outside = false, past_stroke = false;
  for (int p = 0; p < n; ++p) {
    const double p_b = row.Actuator(a, p, actuator_state::p_b), p_t = row.Actuator(a, p, actuator_state::p_t), x = row(qpos, a.x[p]);
    outside |= lower[p] > p_b || lower[n + p] > p_t || p_b > upper[p] || p_t > upper[n + p];
    past_stroke |= lower[2 * n + p] > x || x > upper[2 * n + p];
  }
  if (outside) return pressure;
  return past_stroke ? stroke : none;
}

}  // namespace

extern "C" {

// After one agent period: every row's step (above). Returns the rows that ended.
__attribute__((visibility("default"))) int roadsim_task_after_step(const Arguments* args) {
  const Arguments& a = *args;
  const int n = a.n_posts;
  int ended = 0;
  for (int r = 0; r < a.nsim; ++r) {
    a.k[r] += 1;
    Row row(a, r);
    SpecimenLoads(a, row, r);
    double* e = a.last_error + static_cast<int64_t>(r) * n;
    double* sq = a.sq_error + static_cast<int64_t>(r) * n;
    double* normalized = a.reward_error + static_cast<int64_t>(r) * 2 * n;
    for (int p = 0; p < n; ++p) {
      e[p] = row(qpos, a.x[p]) - row(window, a.x_d[p]);
      sq[p] = sq[p] + e[p] * e[p];
      normalized[p] = e[p] / a.tracking_scale[p];
    }
    a.reason[r] = Check(a, row, r);
    const bool at_end = a.k[r] >= a.episode_steps[r];
    a.terminated[r] = a.reason[r] != none;
    a.truncated[r] = at_end && !a.terminated[r];
    if (a.terminated[r] || at_end) {
      ++ended;
    } else if (a.userdata) {  // an inner loop's references (none without one)
      const double* next = row.at[window];  // block k: the references over the next period
      double* to = a.userdata + r * a.userdata_stride;
      for (int c = 0; c < a.block_size; ++c) to[c] = next[c];
    }
    Observe(a, row, r);
  }
  return ended;
}

// The argument struct's size: envs/task_step.py compares its ctypes mirror (built from the
// same schema) with it when it loads, so a library of another build is refused.
__attribute__((visibility("default"))) int roadsim_task_step_size() { return sizeof(Arguments); }

// Every row's running metrics at its step k.
__attribute__((visibility("default"))) void roadsim_task_metrics(const Arguments* args) {
  const Arguments& a = *args;
  const int n = a.n_posts;
  for (int r = 0; r < a.nsim; ++r) {
    double* out = a.metrics + static_cast<int64_t>(r) * (1 + 2 * n);
    const double* sq = a.sq_error + static_cast<int64_t>(r) * n;
    const double* sensors = a.source[sensordata] + r * a.stride[sensordata];
    const double steps = static_cast<double>(a.k[r] > 1 ? a.k[r] : 1);
    out[0] = static_cast<double>(a.k[r]) * a.period[r];
    for (int p = 0; p < n; ++p) {
      out[1 + p] = 1e3 * std::sqrt(sq[p] / steps);
      out[1 + n + p] = sensors[a.current[p]];
    }
  }
}

// Every row's observation of the present state at its step k (after a reset).
__attribute__((visibility("default"))) void roadsim_task_observe(const Arguments* args) {
  const Arguments& a = *args;
  for (int r = 0; r < a.nsim; ++r) {
    Row row(a, r);
    SpecimenLoads(a, row, r);
    Observe(a, row, r);
  }
}

}  // extern "C"
