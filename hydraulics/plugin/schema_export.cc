// Prints roadsim/hydraulics/_schema.py, the Python view of the plugins' tables
// (servo_actuator_schema.h, suspension_schema.h). CMake builds and runs it with the plugin.

#include <cstdio>
#include <string>

#include "python_literal.h"
#include "schema.h"
#include "servo_actuator_schema.h"
#include "suspension_schema.h"

namespace {

using namespace roadsim::hydraulics::schema;
using roadsim::python::Num;
using roadsim::python::Str;

const char* KindName(Kind kind) {
  switch (kind) {
    case Kind::kNumber: return "number";
    case Kind::kInteger: return "integer";
    case Kind::kRate: return "rate";
    case Kind::kKeyword: return "keyword";
    case Kind::kNumbers: return "numbers";
    case Kind::kSite: return "site";
  }
  return "";
}

std::string Words(const char* text) {
  std::string out = "(";
  std::string word;
  for (const char* p = text;; ++p) {
    if (*p == ' ' || *p == '\0') {
      if (!word.empty()) out += Str(word.c_str()) + ", ";
      word.clear();
      if (*p == '\0') break;
    } else {
      word += *p;
    }
  }
  return out + ")";
}

std::string FirstWord(const char* text) {
  std::string word;
  for (const char* p = text; *p && *p != ' '; ++p) word += *p;
  return Str(word.c_str());
}

template <int N>
void PrintAttributes(const char* name, const Attribute (&table)[N]) {
  std::printf("%s = (\n", name);
  for (const Attribute& a : table) {
    const Range& r = a.range;
    std::string fallback = "None";
    if (a.fallback.type == Default::kValue) {
      fallback = r.kind == Kind::kKeyword ? FirstWord(r.words) : Num(a.fallback.value);
    }
    const char* types[] = {"required", "value", "derived", "absent"};
    std::printf(
        "    Attribute(%s, %s, %s, %s, %s, %s, %s, %s, %s, %s, %s, %s),\n", Str(a.name).c_str(),
        Str(a.unit).c_str(), Str(KindName(r.kind)).c_str(), Num(r.lo).c_str(), Num(r.hi).c_str(),
        r.lo_open ? "True" : "False", r.hi_open ? "True" : "False",
        r.kind == Kind::kKeyword ? Words(r.words).c_str() : "()", Str(types[a.fallback.type]).c_str(),
        fallback.c_str(), Str(a.fallback.from).c_str(), Str(a.doc).c_str());
  }
  std::printf(")\n\n");
}

template <int N>
void PrintLayout(const char* name, const Slot (&slots)[N], int offset) {
  std::printf("%s = {\n", name);
  for (int k = 0; k < N; ++k) {
    std::printf("    %s: Slot(%d, %s, %s),\n", Str(slots[k].name).c_str(), offset + k,
                Str(slots[k].unit).c_str(), Str(slots[k].doc).c_str());
  }
  std::printf("}\n\n");
}

}  // namespace

int main() {
  std::printf(
      "\"\"\"The roadsim plugins' attribute tables and state and sensor layouts, written by the\n"
      "build (hydraulics/plugin/schema_export.cc) from hydraulics/plugin/*_schema.h. Do not edit;\n"
      "use roadsim.hydraulics.schema.\"\"\"\n\n"
      "from collections import namedtuple\n\n"
      "INF = float(\"inf\")\n"
      "Attribute = namedtuple(\"Attribute\", \"name unit kind lo hi lo_open hi_open words default_type \"\n"
      "                       \"default derived_from doc\")\n"
      "Slot = namedtuple(\"Slot\", \"offset unit doc\")\n\n");
  std::printf("# kind \"rate\": a whole number of physics steps per sample, to this relative tolerance\n");
  std::printf("STEPS_PER_SAMPLE_TOLERANCE = %s\n\n", Num(kStepsPerSampleTolerance).c_str());
  std::printf("SERVOACTUATOR = %s\n", Str(kServoActuatorPlugin).c_str());
  PrintAttributes("SERVOACTUATOR_ATTRIBUTES", kServoActuatorAttributes);
  std::printf("# plugin state: offsets from the instance's plugin_stateadr\n");
  PrintLayout("ACTUATOR_STATE", kActuatorStates, 0);
  std::printf("# with lines\n");
  PrintLayout("LINE_STATE", kLineStates, kLineStateOffset);
  std::printf("LINE_MODES_OFFSET = %d\n\n", kLineModesOffset);
  std::printf("# with an inner loop: offsets from the loop's first state, the instance's last %d\n",
              loop_state::kSize);
  PrintLayout("LOOP_STATE", kLoopStates, 0);
  PrintLayout("SERVOACTUATOR_SENSOR", kServoActuatorSensor, 0);
  std::printf("FAULTS = {\n");
  for (const Fault& f : kFaults) {
    std::printf("    %s: (%d, %s),\n", Str(f.name).c_str(), f.bit, Str(f.doc).c_str());
  }
  std::printf("}\n\n");
  std::printf("SUSPENSION = %s\n", Str(kSuspensionPlugin).c_str());
  PrintAttributes("SUSPENSION_ATTRIBUTES", kSuspensionAttributes);
  PrintLayout("SUSPENSION_SENSOR", kSuspensionSensor, 0);
  return 0;
}
