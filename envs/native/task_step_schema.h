// The native task step's interface, written once: the argument struct's fields, where a
// column is read, and the termination reasons. They drive the struct and enums of
// task_step.cc and, through task_step_schema_export.cc, roadsim/envs/_task_step_schema.py
// (FIELDS, SOURCES, REASONS), from which envs/task_step.py builds its ctypes mirror. Arrays
// are row-major with one row per simulation.
//
// This header depends on nothing but the C++ library, so the exporter compiles without
// MuJoCo.

#ifndef ROADSIM_ENVS_NATIVE_TASK_STEP_SCHEMA_H_
#define ROADSIM_ENVS_NATIVE_TASK_STEP_SCHEMA_H_

#include <cstdint>

namespace roadsim::envs::task_step {

// Where a column is read: MjData arrays with one row per simulation, the row's reference
// window (blocks k .. k + preview side by side), the constants 0 and g, and a specimen's
// load force K_L x_p + B_L v_p per post.
#define ROADSIM_TASK_SOURCES(X) X(qpos) X(qvel) X(plugin_state) X(sensordata) X(window) X(constant) X(specimen_load)

// Why an episode terminates, in checking order (code k + 1; 0: it goes on).
#define ROADSIM_TASK_REASONS(X) X(non_finite) X(diverged) X(integration_failure) X(pressure) X(stroke)

#define ROADSIM_TASK_ENUM(name) name,
enum Source : int32_t { ROADSIM_TASK_SOURCES(ROADSIM_TASK_ENUM) kSources };
enum Reason : int8_t { none, ROADSIM_TASK_REASONS(ROADSIM_TASK_ENUM) kReasons };
#undef ROADSIM_TASK_ENUM

// The argument struct: X(name, C type, kind for Python (i32, i64, ptr), count, doc).
#define ROADSIM_TASK_STEP_FIELDS(X)                                                                       \
  X(nsim, int32_t, i32, 1, "simulations")                                                                 \
  X(n_posts, int32_t, i32, 1, "posts")                                                                    \
  X(size, int32_t, i32, 1, "observation entries")                                                         \
  X(block_size, int32_t, i32, 1, "doubles per reference block: n_posts x REFERENCE_SIZE")                 \
  X(state_width, int32_t, i32, 3, "nq, nv, plugin state: the finiteness check's columns")                 \
  X(source, const double*, ptr, kSources, "each source's first row (window: the blocks table; constant: (0, g))") \
  X(stride, int64_t, i64, kSources, "each source's row stride [doubles] (constant: 0)")                   \
  X(last_window, int64_t, i64, 1, "the last window start k (the table is padded past it)")                \
  X(num_source, const int32_t*, ptr, 1, "per observation entry: the numerator's source")                  \
  X(num_column, const int32_t*, ptr, 1, "per observation entry: the numerator's column")                  \
  X(sub_source, const int32_t*, ptr, 1, "per observation entry: the subtrahend's source")                 \
  X(sub_column, const int32_t*, ptr, 1, "per observation entry: the subtrahend's column")                 \
  X(scale, const double*, ptr, 1, "(nsim, size): each row's scale per entry")                             \
  X(x, const int32_t*, ptr, 1, "per post: x_p's qpos column")                                             \
  X(v, const int32_t*, ptr, 1, "per post: v_p's qvel column")                                             \
  X(state, const int32_t*, ptr, 1, "per post: the actuator's first plugin-state column")                  \
  X(x_d, const int32_t*, ptr, 1, "per post: x_d's window column")                                         \
  X(spring, const double*, ptr, 1, "per post: a specimen's K_L [N/m] (null: tires)")                      \
  X(damper, const double*, ptr, 1, "per post: a specimen's B_L [N s/m] (null: tires)")                    \
  X(load, double*, ptr, 1, "(nsim, n_posts): a specimen's load forces [N], the step's scratch")          \
  X(bounds, const double*, ptr, 1, "(nsim, 6 n_posts): lower p_b, p_t, x_p | upper p_b, p_t, x_p")        \
  X(tracking_scale, const double*, ptr, 1, "(n_posts) [m]")                                               \
  X(episode_steps, const int64_t*, ptr, 1, "(nsim)")                                                      \
  X(k, int64_t*, ptr, 1, "(nsim) agent steps into the episode")                                           \
  X(last_error, double*, ptr, 1, "(nsim, n_posts) x_p - x_d [m]")                                         \
  X(sq_error, double*, ptr, 1, "(nsim, n_posts) its squared sum [m^2]")                                   \
  X(reward_error, double*, ptr, 1, "row stride 2 n_posts: (x_p - x_d) / tracking scale")                  \
  X(reason, int8_t*, ptr, 1, "(nsim) Reason")                                                             \
  X(terminated, uint8_t*, ptr, 1, "(nsim) bool")                                                          \
  X(truncated, uint8_t*, ptr, 1, "(nsim) bool")                                                           \
  X(userdata, double*, ptr, 1, "where the reference blocks go (null: no inner loop)")                     \
  X(userdata_stride, int64_t, i64, 1, "its row stride [doubles]")                                         \
  X(observation, double*, ptr, 1, "(nsim, size) before the float32 cast")                                 \
  X(period, const double*, ptr, 1, "(nsim) each row's agent period [s]")                                  \
  X(current, const int32_t*, ptr, 1, "per post: the valve current's sensordata column")                   \
  X(metrics, double*, ptr, 1, "(nsim, 1 + 2 n_posts): time [s], error so far [mm], valve currents [A]")

// A field's declaration: one value, or an array of `count`.
template <typename T, int count>
struct Field {
  using type = T[count];
};
template <typename T>
struct Field<T, 1> {
  using type = T;
};

#define ROADSIM_TASK_STEP_MEMBER(name, ctype, kind, count, doc) typename Field<ctype, count>::type name;

// The arguments of one call (envs/task_step.py _Arguments mirrors it from _task_step_schema.py).
struct Arguments {
  ROADSIM_TASK_STEP_FIELDS(ROADSIM_TASK_STEP_MEMBER)
};

#undef ROADSIM_TASK_STEP_MEMBER

}  // namespace roadsim::envs::task_step

#endif  // ROADSIM_ENVS_NATIVE_TASK_STEP_SCHEMA_H_
