// Prints roadsim/envs/_task_step_schema.py, the Python view of the native task step's
// interface (task_step_schema.h), from which envs/task_step.py builds its ctypes mirror.
// CMake builds and runs it with the plugin library.
//
// The task step is envs' own (it lies above the plugin), so its interface gets its own
// exporter and module rather than a section of roadsim.hydraulics._schema: the plugin's
// sources and targets never see envs/native.

#include <cstdio>

#include "python_literal.h"
#include "task_step_schema.h"

int main() {
  using roadsim::python::Str;
  std::printf(
      "\"\"\"The native task step's interface, written by the build\n"
      "(envs/native/task_step_schema_export.cc) from envs/native/task_step_schema.h. Do not edit;\n"
      "use roadsim.envs.task_step.\"\"\"\n\n");
  std::printf("# the argument struct's fields (name, kind, count)\nFIELDS = (\n");
#define ROADSIM_TASK_FIELD_ROW(name, ctype, kind, count, doc) \
  std::printf("    (%s, %s, %d),\n", Str(#name).c_str(), Str(#kind).c_str(), static_cast<int>(count));
  using namespace roadsim::envs::task_step;
  ROADSIM_TASK_STEP_FIELDS(ROADSIM_TASK_FIELD_ROW)
#undef ROADSIM_TASK_FIELD_ROW
  std::printf(")\n");
#define ROADSIM_TASK_WORD(name) std::printf("%s, ", Str(#name).c_str());
  std::printf("# where a column is read\nSOURCES = (");
  ROADSIM_TASK_SOURCES(ROADSIM_TASK_WORD)
  std::printf(")\n# the termination reasons in checking order\nREASONS = (");
  ROADSIM_TASK_REASONS(ROADSIM_TASK_WORD)
  std::printf(")\n");
#undef ROADSIM_TASK_WORD
  return 0;
}
