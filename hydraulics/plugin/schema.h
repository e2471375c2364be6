// The declared interface of roadsim's plugins: what a row of an attribute table, a state
// layout or a sensor layout says. The tables themselves are in servo_actuator_schema.h and
// suspension_schema.h; they drive registration (mjpPlugin.attributes), parsing and range
// checks (attribute_reader.h), the state views (state_view.h), and the Python module
// roadsim/hydraulics/_schema.py that the build writes from them (schema_export.cc).
//
// This header depends on nothing but the C++ library, so the exporter compiles without
// MuJoCo.

#ifndef ROADSIM_HYDRAULICS_PLUGIN_SCHEMA_H_
#define ROADSIM_HYDRAULICS_PLUGIN_SCHEMA_H_

#include <cmath>
#include <limits>

namespace roadsim::hydraulics::schema {

inline constexpr double kInf = std::numeric_limits<double>::infinity();

// What an attribute's text holds.
enum class Kind {
  kNumber,   // one finite number in [lo, hi] (ends excluded where open)
  kInteger,  // one integer in [lo, hi]
  kRate,     // a sample rate [Hz] in [lo, hi] that divides the rate of the steps or substeps
  kKeyword,  // one of the blank-separated words of `words`
  kNumbers,  // blank-separated finite numbers; how many is checked by the reader's caller
  kSite,     // the name of a site of the model
};

struct Range {
  Kind kind;
  double lo, hi;
  bool lo_open, hi_open;
  const char* words;  // kKeyword: the allowed values, the first one the default
};

constexpr Range Above(double lo) { return {Kind::kNumber, lo, kInf, true, false, ""}; }
constexpr Range AtLeast(double lo) { return {Kind::kNumber, lo, kInf, false, false, ""}; }
constexpr Range AnyNumber() { return {Kind::kNumber, -kInf, kInf, false, false, ""}; }
constexpr Range Between(double lo, double hi) { return {Kind::kNumber, lo, hi, true, true, ""}; }
constexpr Range Integers(double lo, double hi) { return {Kind::kInteger, lo, hi, false, false, ""}; }
constexpr Range SampleRate(double lo, double hi) { return {Kind::kRate, lo, hi, true, true, ""}; }
constexpr Range OneOf(const char* words) { return {Kind::kKeyword, 0, 0, false, false, words}; }
constexpr Range Numbers() { return {Kind::kNumbers, -kInf, kInf, false, false, ""}; }
constexpr Range SiteName() { return {Kind::kSite, 0, 0, false, false, ""}; }

// Relative tolerance of a whole number of steps per sample: a rate written as a decimal is
// rarely an exact divisor (10000 / 3 Hz at 10 kHz: 3 steps give or take an ulp).
inline constexpr double kStepsPerSampleTolerance = 1e-9;

// The rule of Kind::kRate: whether a loop sampling at `rate` [Hz] on the grid of `timestep`
// [s] (the physics step, or with substeps the hydraulic substep) takes a whole number (>= 1) of steps per sample; else its sample spacing
// alternates (3000 Hz at 10 kHz: 4, 3, 3 steps). roadsim.hydraulics.schema's
// whole_steps_per_sample repeats it operation for operation.
inline bool WholeStepsPerSample(double rate, double timestep) {
  const double steps = 1.0 / (rate * timestep);
  return steps >= 1 - kStepsPerSampleTolerance &&
         std::fabs(steps - std::round(steps)) <= kStepsPerSampleTolerance * steps;
}

// What a missing attribute means.
struct Default {
  enum Type { kRequired, kValue, kDerived, kAbsent } type;
  double value;      // kValue (kKeyword: the first word)
  const char* from;  // kDerived: what the value is taken from, in words
};

constexpr Default Required() { return {Default::kRequired, 0, ""}; }
constexpr Default Value(double value) { return {Default::kValue, value, ""}; }
constexpr Default FirstWord() { return {Default::kValue, 0, ""}; }
constexpr Default From(const char* from) { return {Default::kDerived, 0, from}; }
constexpr Default Absent(const char* meaning) { return {Default::kAbsent, 0, meaning}; }

struct Attribute {
  const char* name;
  const char* unit;
  Range range;
  Default fallback;
  const char* doc;
};

// One entry of a state or sensor layout.
struct Slot {
  const char* name;
  const char* unit;
  const char* doc;
};

// A fault bit of the servo-actuator's fault state.
struct Fault {
  const char* name;
  int bit;
  const char* doc;
};

// Table rows of an X-macro list: X(name, ...) -> the entry, with the name spelled once.
#define ROADSIM_SCHEMA_ENUM(name, ...) name,
#define ROADSIM_SCHEMA_ATTRIBUTE(name, unit, range, fallback, doc) {#name, unit, range, fallback, doc},
#define ROADSIM_SCHEMA_SLOT(name, unit, doc) {#name, unit, doc},
#define ROADSIM_SCHEMA_NAME(name, ...) #name,

}  // namespace roadsim::hydraulics::schema

#endif  // ROADSIM_HYDRAULICS_PLUGIN_SCHEMA_H_
