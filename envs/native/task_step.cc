// The tracking task's agent step over n simulations, in one call: what envs/task.py's
// TrackingTask.after_step and observation compute (their docstrings and FourPostEnv's are
// the manual), with the arithmetic of the NumPy expressions they replace, operation for
// operation, so the doubles are the same bit for bit (tests/test_env_step_paths.py checks
// them against the named accessors). envs/task_step.py builds the arguments once per
// layout and calls it through ctypes; nothing here allocates.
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
#include <cstddef>
#include <cstdint>

namespace {

// Where a column is read (envs/task_step.py SOURCES, same order): MjData arrays with one
// row per simulation, the row's reference window (blocks k .. k + preview side by side),
// the constants 0 and g, and a specimen's load force K_L x_p + B_L v_p per post.
enum Source : int32_t { kQpos, kQvel, kPluginState, kSensordata, kWindow, kConstant, kSpecimenLoad, kSources };

// Reason codes, in checking order (envs/task_step.py REASONS; 0: none).
enum Reason : int8_t { kNone, kNonFinite, kDiverged, kIntegrationFailure, kPressure, kStroke, kReasons };

constexpr int kMaxPosts = 8;  // the most posts a rig has here is 4 (envs/task_step.py checks)

}  // namespace

extern "C" {

// Arguments of one task (envs/task_step.py _Arguments mirrors it field by field). Arrays
// are row-major with one row per simulation; a source's row stride is in doubles.
struct roadsim_task_step {
  int32_t nsim, n_posts, size;           // simulations, posts, observation entries
  int32_t block_size;                    // doubles per reference block: n_posts x REFERENCE_SIZE
  int32_t state_width[3];                // nq, nv, plugin state: the finiteness check's columns
  int32_t diverged_bit, integration_bit; // the plugin's fault bits that end an episode
  const double* source[kSources];        // kWindow: the blocks table; kConstant: (0, g); kSpecimenLoad: null
  int64_t stride[kSources];              // kConstant: 0
  int64_t last_window;                   // the last window start k (the table is padded past it)
  // columns (their sources' indices) per observation entry, and each row's scales
  const int32_t *num_source, *num_column, *sub_source, *sub_column;
  const double* scale;                   // (nsim, size)
  // per post: x_p (qpos), v_p (qvel), p_b, p_t, fault word (plugin state) columns, x_d's
  // window column, a specimen's K_L [N/m] and B_L [N s/m]
  const int32_t *x, *v, *p_b, *p_t, *faults, *x_d;
  const double *spring, *damper;
  const double* bounds;                  // (nsim, 6 n_posts): lower p_b, p_t, x_p | upper p_b, p_t, x_p
  const double* tracking_scale;          // (n_posts) [m]
  const int64_t* episode_steps;          // (nsim)
  int64_t* k;                            // (nsim) agent steps into the episode
  double *last_error, *sq_error;         // (nsim, n_posts) [m], [m^2]
  double* reward_error;                  // row stride 2 n_posts: (x_p - x_d) / tracking scale
  int8_t* reason;                        // (nsim) Reason
  uint8_t *terminated, *truncated;       // (nsim) bool
  double* userdata;                      // where the reference blocks go (null: no inner loop)
  int64_t userdata_stride;
  double* observation;                   // (nsim, size) before the float32 cast
  // the running metrics: each row's agent period [s], each post's valve current column
  // (sensordata), and where they go, (nsim, 1 + 2 n_posts): time [s], the Euclidean
  // position error so far per post [mm] (Eq 5.15), the valve currents [A]
  const double* period;
  const int32_t* current;
  double* metrics;
};

}  // extern "C"

namespace {

using Args = roadsim_task_step;

// Row r's sources: its MjData rows, its window from min(k_r, last window), the constants
// (stride 0), its specimen loads.
struct Row {
  const double* at[kSources];

  Row(const Args& a, int r, const double* load) {
    for (int s = 0; s < kSources; ++s) at[s] = a.source[s] ? a.source[s] + r * a.stride[s] : nullptr;
    const int64_t start = a.k[r] < a.last_window ? a.k[r] : a.last_window;
    at[kWindow] += start * a.block_size;
    at[kSpecimenLoad] = load;
  }
  double operator()(int32_t source, int32_t column) const { return at[source][column]; }
};

// K_L x_p + B_L v_p per post (physics.RigPhysics.load_forces), where the load is a specimen.
void SpecimenLoads(const Args& a, const Row& row, double* load) {
  if (!a.spring) return;
  for (int p = 0; p < a.n_posts; ++p) {
    load[p] = a.spring[p] * row(kQpos, a.x[p]) + a.damper[p] * row(kQvel, a.v[p]);
  }
}

void Observe(const Args& a, const Row& row, int r) {
  const double* scale = a.scale + static_cast<int64_t>(r) * a.size;
  double* out = a.observation + static_cast<int64_t>(r) * a.size;
  for (int j = 0; j < a.size; ++j) {
    out[j] = (row(a.num_source[j], a.num_column[j]) - row(a.sub_source[j], a.sub_column[j])) / scale[j];
  }
}

Reason Check(const Args& a, const Row& row, int r) {
  const Source state[3] = {kQpos, kQvel, kPluginState};
  for (int s = 0; s < 3; ++s) {
    for (int c = 0; c < a.state_width[s]; ++c) {
      if (!std::isfinite(row(state[s], c))) return kNonFinite;
    }
  }
  const int n = a.n_posts;
  bool diverged = false, integration = false;
  for (int p = 0; p < n; ++p) {
    const int64_t word = static_cast<int64_t>(row(kPluginState, a.faults[p]));  // finite: checked above
    diverged |= (word & a.diverged_bit) != 0;
    integration |= (word & a.integration_bit) != 0;
  }
  if (diverged) return kDiverged;
  if (integration) return kIntegrationFailure;
  const double* lower = a.bounds + static_cast<int64_t>(r) * 6 * n;
  const double* upper = lower + 3 * n;
  bool pressure = false, stroke = false;
  for (int p = 0; p < n; ++p) {
    const double p_b = row(kPluginState, a.p_b[p]), p_t = row(kPluginState, a.p_t[p]), x = row(kQpos, a.x[p]);
    pressure |= lower[p] > p_b || lower[n + p] > p_t || p_b > upper[p] || p_t > upper[n + p];
    stroke |= lower[2 * n + p] > x || x > upper[2 * n + p];
  }
  if (pressure) return kPressure;
  return stroke ? kStroke : kNone;
}

}  // namespace

extern "C" {

// After one agent period: every row's step (above). Returns the rows that ended.
__attribute__((visibility("default"))) int roadsim_task_after_step(const roadsim_task_step* args) {
  const Args& a = *args;
  const int n = a.n_posts;
  double load[kMaxPosts];
  int ended = 0;
  for (int r = 0; r < a.nsim; ++r) {
    a.k[r] += 1;
    Row row(a, r, load);
    SpecimenLoads(a, row, load);
    double* e = a.last_error + static_cast<int64_t>(r) * n;
    double* sq = a.sq_error + static_cast<int64_t>(r) * n;
    double* normalized = a.reward_error + static_cast<int64_t>(r) * 2 * n;
    for (int p = 0; p < n; ++p) {
      e[p] = row(kQpos, a.x[p]) - row(kWindow, a.x_d[p]);
      sq[p] = sq[p] + e[p] * e[p];
      normalized[p] = e[p] / a.tracking_scale[p];
    }
    a.reason[r] = Check(a, row, r);
    const bool at_end = a.k[r] >= a.episode_steps[r];
    a.terminated[r] = a.reason[r] != kNone;
    a.truncated[r] = at_end && !a.terminated[r];
    if (a.terminated[r] || at_end) {
      ++ended;
    } else if (a.userdata) {  // an inner loop's references (none without one)
      const double* next = row.at[kWindow];  // block k: the references over the next period
      double* to = a.userdata + r * a.userdata_stride;
      for (int c = 0; c < a.block_size; ++c) to[c] = next[c];
    }
    Observe(a, row, r);
  }
  return ended;
}

// The argument struct's size and each field's offset in declaration order, then the
// numbers of sources and reasons and kMaxPosts, into offsets[0 .. n): envs/task_step.py
// checks its ctypes mirror and its tables against them when it loads.
__attribute__((visibility("default"))) int roadsim_task_step_layout(int64_t* offsets, int n) {
#define ROADSIM_FIELD(name) offsetof(roadsim_task_step, name),
  const int64_t table[] = {
      static_cast<int64_t>(sizeof(roadsim_task_step)),
      ROADSIM_FIELD(nsim) ROADSIM_FIELD(n_posts) ROADSIM_FIELD(size) ROADSIM_FIELD(block_size)
      ROADSIM_FIELD(state_width) ROADSIM_FIELD(diverged_bit) ROADSIM_FIELD(integration_bit)
      ROADSIM_FIELD(source) ROADSIM_FIELD(stride) ROADSIM_FIELD(last_window)
      ROADSIM_FIELD(num_source) ROADSIM_FIELD(num_column) ROADSIM_FIELD(sub_source) ROADSIM_FIELD(sub_column)
      ROADSIM_FIELD(scale) ROADSIM_FIELD(x) ROADSIM_FIELD(v) ROADSIM_FIELD(p_b) ROADSIM_FIELD(p_t)
      ROADSIM_FIELD(faults) ROADSIM_FIELD(x_d) ROADSIM_FIELD(spring) ROADSIM_FIELD(damper)
      ROADSIM_FIELD(bounds) ROADSIM_FIELD(tracking_scale) ROADSIM_FIELD(episode_steps) ROADSIM_FIELD(k)
      ROADSIM_FIELD(last_error) ROADSIM_FIELD(sq_error) ROADSIM_FIELD(reward_error) ROADSIM_FIELD(reason)
      ROADSIM_FIELD(terminated) ROADSIM_FIELD(truncated) ROADSIM_FIELD(userdata) ROADSIM_FIELD(userdata_stride)
      ROADSIM_FIELD(observation) ROADSIM_FIELD(period) ROADSIM_FIELD(current) ROADSIM_FIELD(metrics)
      kSources, kReasons, kMaxPosts};
#undef ROADSIM_FIELD
  const int count = sizeof(table) / sizeof(table[0]);
  for (int i = 0; i < count && i < n; ++i) offsets[i] = table[i];
  return count;
}

// Every row's running metrics (the struct's last fields) at its step k.
__attribute__((visibility("default"))) void roadsim_task_metrics(const roadsim_task_step* args) {
  const Args& a = *args;
  const int n = a.n_posts;
  for (int r = 0; r < a.nsim; ++r) {
    double* out = a.metrics + static_cast<int64_t>(r) * (1 + 2 * n);
    const double* sq = a.sq_error + static_cast<int64_t>(r) * n;
    const double* sensors = a.source[kSensordata] + r * a.stride[kSensordata];
    const double steps = static_cast<double>(a.k[r] > 1 ? a.k[r] : 1);
    out[0] = static_cast<double>(a.k[r]) * a.period[r];
    for (int p = 0; p < n; ++p) {
      out[1 + p] = 1e3 * std::sqrt(sq[p] / steps);
      out[1 + n + p] = sensors[a.current[p]];
    }
  }
}

// Every row's observation of the present state at its step k (after a reset).
__attribute__((visibility("default"))) void roadsim_task_observe(const roadsim_task_step* args) {
  const Args& a = *args;
  double load[kMaxPosts];
  for (int r = 0; r < a.nsim; ++r) {
    Row row(a, r, load);
    SpecimenLoads(a, row, load);
    Observe(a, row, r);
  }
}

}  // extern "C"
