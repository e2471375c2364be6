// Python literals for the build's table exporters (schema_export.cc, and those of the
// layers above that export tables of their own), so that every generated module reads back
// exactly what the C++ tables hold.
//
// This header depends on nothing but the C++ library, so the exporters compile without
// MuJoCo.

#ifndef ROADSIM_HYDRAULICS_PLUGIN_PYTHON_LITERAL_H_
#define ROADSIM_HYDRAULICS_PLUGIN_PYTHON_LITERAL_H_

#include <cmath>
#include <cstdio>
#include <string>

namespace roadsim::python {

// A Python string literal (the tables hold ASCII without quotes or backslashes).
inline std::string Str(const char* text) { return std::string("\"") + text + "\""; }

// A Python float that round-trips exactly (the module defines INF).
inline std::string Num(double v) {
  if (std::isinf(v)) return v > 0 ? "INF" : "-INF";
  char text[40];
  std::snprintf(text, sizeof(text), "%.17g", v);
  return text;
}

}  // namespace roadsim::python

#endif  // ROADSIM_HYDRAULICS_PLUGIN_PYTHON_LITERAL_H_
