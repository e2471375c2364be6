// Reading a plugin instance's config attributes by their table entry (schema.h): the text
// is parsed as the entry's kind, checked against its range, or its default taken; the
// first violation becomes one message naming the instance, the attribute, the value and
// the allowed range. Every value read is kept (by entry) for the schema's round-trip check.

#ifndef ROADSIM_HYDRAULICS_PLUGIN_ATTRIBUTE_READER_H_
#define ROADSIM_HYDRAULICS_PLUGIN_ATTRIBUTE_READER_H_

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <utility>
#include <vector>

#include <mujoco/mujoco.h>

#include "schema.h"

namespace roadsim::hydraulics {

// The values an instance's attributes were read as, by table entry: a number, a keyword's
// index among its allowed words, a site id, or a list; empty where not read.
using AttributeValues = std::vector<std::vector<double>>;

template <class Id>
class AttributeReader {
 public:
  AttributeReader(const mjModel* m, int instance, const char* plugin,
                  const schema::Attribute* table)
      : m_(m), instance_(instance), plugin_(plugin), table_(table),
        values_(static_cast<int>(Id::kCount)) {}

  bool Present(Id id) const { return !Text(id).empty(); }
  const char* Name(Id id) const { return Entry(id).name; }

  // kNumber, kInteger or kRate; a missing attribute takes the entry's default, or `derived`
  // where the entry's default is derived from other values.
  double Number(Id id, double derived = NAN) {
    const schema::Attribute& a = Entry(id);
    const std::string text = Text(id);
    double value = 0;
    if (text.empty()) {
      if (a.fallback.type == schema::Default::kRequired) {
        Fail(a, "is required");
      } else {
        value = a.fallback.type == schema::Default::kDerived ? derived : a.fallback.value;
      }
    } else {
      char* end = nullptr;
      value = std::strtod(text.c_str(), &end);
      const bool decimal = Decimal(text.c_str(), end);
      while (*end == ' ' || *end == '\t') ++end;
      if (!decimal || *end != '\0' || !std::isfinite(value)) {
        Fail(a, "= '" + text + "' is not a finite decimal number");
      } else if (!InRange(a.range, value)) {
        Fail(a, "= " + text + " is out of range");
      } else if (a.range.kind == schema::Kind::kRate &&
                 !schema::WholeStepsPerSample(value, m_->opt.timestep / rate_substeps_)) {
        Check(false, std::string("attribute '") + a.name + "' = " + text + " " + a.unit +
                         " must divide " + RateGrid() + " (a whole number of steps per sample)");
      }
    }
    Record(id, {value});
    return value;
  }

  // kKeyword: the index of the value among the entry's words (0, the default, if missing).
  int Keyword(Id id) {
    const schema::Attribute& a = Entry(id);
    const std::vector<std::string> words = Words(a.range.words);
    const std::string text = Text(id);
    int index = 0;
    if (!text.empty()) {
      index = -1;
      for (size_t k = 0; k < words.size(); ++k) {
        if (words[k] == text) index = static_cast<int>(k);
      }
      if (index < 0) {
        std::string allowed;
        for (const std::string& w : words) allowed += (allowed.empty() ? "'" : ", '") + w + "'";
        Check(false, std::string("attribute '") + a.name + "' = '" + text +
                         "' is not one of the allowed values " + allowed);
        index = 0;
      }
    }
    Record(id, {static_cast<double>(index)});
    return index;
  }

  // kNumbers: the blank-separated finite numbers (empty if missing: an error if required).
  std::vector<double> Numbers(Id id) {
    const schema::Attribute& a = Entry(id);
    const std::string text = Text(id);
    std::vector<double> values;
    if (text.empty()) {
      if (a.fallback.type == schema::Default::kRequired) Fail(a, "is required");
      return values;
    }
    const char* p = text.c_str();
    while (*p == ' ' || *p == '\t') ++p;
    while (*p) {
      char* end = nullptr;
      const double value = std::strtod(p, &end);
      if (!Decimal(p, end) || !std::isfinite(value)) break;
      values.push_back(value);
      p = end;
      while (*p == ' ' || *p == '\t') ++p;
    }
    if (*p != '\0') {
      Check(false, std::string("attribute '") + a.name + "' = '" + text +
                       "' must be finite decimal numbers [" + a.unit + "]");
      values.clear();
    }
    Record(id, values);
    return values;
  }

  // kSite: the site id, or -1 if the attribute is missing (an error if required) or names
  // no site (an error).
  int Site(Id id) {
    const schema::Attribute& a = Entry(id);
    const std::string text = Text(id);
    int site = -1;
    if (text.empty()) {
      if (a.fallback.type == schema::Default::kRequired) Fail(a, "is required");
    } else {
      site = mj_name2id(m_, mjOBJ_SITE, text.c_str());
      Check(site >= 0, std::string("attribute '") + a.name + "' = '" + text + "' names no site");
    }
    Record(id, {static_cast<double>(site)});
    return site;
  }

  // Rates (kRate) read from now on sample on the grid of timestep / substeps, the hydraulic
  // substeps (1 until called: the physics steps).
  void RateSubsteps(int substeps) { rate_substeps_ = substeps; }

  void Check(bool condition, const std::string& message) {
    if (!condition && error_.empty()) error_ = Prefix() + message;
  }

  const std::string& error() const { return error_; }
  AttributeValues TakeValues() { return std::move(values_); }

 private:
  const schema::Attribute& Entry(Id id) const { return table_[static_cast<int>(id)]; }

  std::string Text(Id id) const {
    const char* text = mj_getPluginConfig(m_, instance_, Entry(id).name);
    return text ? text : "";
  }

  void Record(Id id, std::vector<double> values) { values_[static_cast<int>(id)] = std::move(values); }

  // Whether [begin, end) is a decimal number as strtod read it: digits, sign, point and
  // exponent only (strtod also takes hexadecimal, "inf" and "nan", refused here).
  static bool Decimal(const char* begin, const char* end) {
    if (end == begin) return false;
    for (const char* p = begin; p < end; ++p) {
      if (!std::strchr("0123456789+-.eE", *p)) return false;
    }
    return true;
  }

  static bool InRange(const schema::Range& r, double v) {
    const bool lo = r.lo_open ? v > r.lo : v >= r.lo;
    const bool hi = r.hi_open ? v < r.hi : v <= r.hi;
    return lo && hi && (r.kind != schema::Kind::kInteger || v == std::floor(v));
  }

  static std::vector<std::string> Words(const char* text) {
    std::vector<std::string> words;
    std::string word;
    for (const char* p = text;; ++p) {
      if (*p == ' ' || *p == '\0') {
        if (!word.empty()) words.push_back(word);
        word.clear();
        if (*p == '\0') break;
      } else {
        word += *p;
      }
    }
    return words;
  }

  // "the physics rate 1 / timestep = 10000 Hz", with substeps "the hydraulic rate
  // substeps / timestep = 5000 Hz"
  std::string RateGrid() const {
    char text[80];
    if (rate_substeps_ == 1) {
      std::snprintf(text, sizeof(text), "the physics rate 1 / timestep = %g Hz", 1.0 / m_->opt.timestep);
    } else {
      std::snprintf(text, sizeof(text), "the hydraulic rate substeps / timestep = %g Hz",
                    rate_substeps_ / m_->opt.timestep);
    }
    return text;
  }

  // "> 0 [Pa]", "an integer in [1, 64] [-]", "in (0, 1) [-]", "any finite value [m]",
  // "in (0.1, 1e+06) [Hz], dividing the physics rate 1 / timestep = 10000 Hz"
  std::string Allowed(const schema::Attribute& a) const {
    const schema::Range& r = a.range;
    char text[128];
    const char* integer = r.kind == schema::Kind::kInteger ? "an integer " : "";
    if (std::isinf(r.lo) && std::isinf(r.hi)) {
      std::snprintf(text, sizeof(text), "any finite value");
    } else if (std::isinf(r.hi)) {
      std::snprintf(text, sizeof(text), "%s%s %g", integer, r.lo_open ? ">" : ">=", r.lo);
    } else {
      std::snprintf(text, sizeof(text), "%sin %c%g, %g%c", integer, r.lo_open ? '(' : '[', r.lo,
                    r.hi, r.hi_open ? ')' : ']');
    }
    const std::string allowed = std::string(text) + " [" + a.unit + "]";
    return r.kind == schema::Kind::kRate ? allowed + ", dividing " + RateGrid() : allowed;
  }

  void Fail(const schema::Attribute& a, const std::string& what) {
    Check(false, std::string("attribute '") + a.name + "' " + what + "; allowed: " + Allowed(a));
  }

  std::string Prefix() const {
    const char* name = mj_id2name(m_, mjOBJ_PLUGIN, instance_);
    return std::string(plugin_) + " instance '" + (name ? name : std::to_string(instance_)) +
           "': ";
  }

  const mjModel* m_;
  int instance_;
  const char* plugin_;
  const schema::Attribute* table_;
  AttributeValues values_;
  std::string error_;
  int rate_substeps_ = 1;
};

}  // namespace roadsim::hydraulics

#endif  // ROADSIM_HYDRAULICS_PLUGIN_ATTRIBUTE_READER_H_
