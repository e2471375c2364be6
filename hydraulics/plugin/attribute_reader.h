// Reading a plugin instance's config attributes with range checks: the first violation
// becomes one message naming the instance, the attribute and its allowed range.

#ifndef ROADSIM_HYDRAULICS_PLUGIN_ATTRIBUTE_READER_H_
#define ROADSIM_HYDRAULICS_PLUGIN_ATTRIBUTE_READER_H_

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <optional>
#include <string>
#include <vector>

#include <mujoco/mujoco.h>

namespace roadsim::hydraulics {

// Reads numeric attributes and records the first violation as a readable message.
class AttributeReader {
 public:
  AttributeReader(const mjModel* m, int instance, const char* plugin)
      : m_(m), instance_(instance), plugin_(plugin) {}

  // value > lo (strict) or value >= lo; a missing attribute takes fallback if given.
  double Read(const char* name, const char* unit, double lo, bool strict,
              std::optional<double> fallback = std::nullopt) {
    const char* text = mj_getPluginConfig(m_, instance_, name);
    if (text == nullptr || text[0] == '\0') {
      if (fallback.has_value()) return *fallback;
      Fail(name, "is required", lo, strict, unit);
      return 0;
    }
    char* end = nullptr;
    const double value = std::strtod(text, &end);
    while (end && (*end == ' ' || *end == '\t')) ++end;
    if (end == text || (end && *end != '\0') || !std::isfinite(value)) {
      Fail(name, (std::string("= '") + text + "' is not a finite number").c_str(), lo, strict,
           unit);
      return 0;
    }
    if (strict ? !(value > lo) : !(value >= lo)) {
      Fail(name, (std::string("= ") + text + " is out of range").c_str(), lo, strict, unit);
    }
    return value;
  }

  // Any finite value.
  double ReadAny(const char* name, const char* unit, double fallback) {
    return Read(name, unit, -HUGE_VAL, false, fallback);
  }

  // Exactly n finite numbers separated by blanks; a missing attribute gives an empty list
  // (an error if required).
  std::vector<double> ReadList(const char* name, const char* unit, int n, bool required) {
    std::vector<double> values;
    const char* text = mj_getPluginConfig(m_, instance_, name);
    if (text == nullptr || text[0] == '\0') {
      if (required) Check(false, std::string("attribute '") + name + "' is required");
      return values;
    }
    const char* p = text;
    while (*p) {
      char* end = nullptr;
      const double value = std::strtod(p, &end);
      if (end == p) break;
      if (!std::isfinite(value)) break;
      values.push_back(value);
      p = end;
      while (*p == ' ' || *p == '\t') ++p;
    }
    if (*p != '\0' || static_cast<int>(values.size()) != n) {
      Check(false, std::string("attribute '") + name + "' = '" + text + "' must be " +
                       std::to_string(n) + " finite numbers [" + unit + "]");
      values.clear();
    }
    return values;
  }

  void Check(bool condition, const std::string& message) {
    if (!condition && error_.empty()) error_ = Prefix() + message;
  }

  const std::string& error() const { return error_; }

 private:
  std::string Prefix() const {
    const char* name = mj_id2name(m_, mjOBJ_PLUGIN, instance_);
    return std::string(plugin_) + " instance '" + (name ? name : std::to_string(instance_)) +
           "': ";
  }

  void Fail(const char* name, const char* what, double lo, bool strict, const char* unit) {
    if (!error_.empty()) return;
    char range[96];
    if (std::isinf(lo)) {
      std::snprintf(range, sizeof(range), "any finite value [%s]", unit);
    } else {
      std::snprintf(range, sizeof(range), "%s %g [%s]", strict ? ">" : ">=", lo, unit);
    }
    error_ = Prefix() + "attribute '" + name + "' " + what + "; allowed: " + range;
  }

  const mjModel* m_;
  int instance_;
  const char* plugin_;
  std::string error_;
};

}  // namespace roadsim::hydraulics

#endif  // ROADSIM_HYDRAULICS_PLUGIN_ATTRIBUTE_READER_H_
