cmake_minimum_required(VERSION 3.20)
project(roadsim_hydraulics LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()

# Headers and library of the mujoco wheel in the build environment (pinned in pyproject.toml).
find_package(Python3 REQUIRED COMPONENTS Interpreter)
execute_process(
  COMMAND "${Python3_EXECUTABLE}" -c
    "import importlib.metadata as md, importlib.util as u; print(u.find_spec('mujoco').submodule_search_locations[0]); print(md.version('mujoco'))"
  OUTPUT_VARIABLE _mujoco_info OUTPUT_STRIP_TRAILING_WHITESPACE
  RESULT_VARIABLE _mujoco_found)
if(NOT _mujoco_found EQUAL 0)
  message(FATAL_ERROR "roadsim: the mujoco Python package is needed to build the plugin")
endif()
string(REPLACE "\n" ";" _mujoco_info "${_mujoco_info}")
list(GET _mujoco_info 0 MUJOCO_DIR)
list(GET _mujoco_info 1 MUJOCO_VERSION)
set(MUJOCO_LIBRARY "${MUJOCO_DIR}/libmujoco.so.${MUJOCO_VERSION}")
if(NOT EXISTS "${MUJOCO_LIBRARY}")
  message(FATAL_ERROR "roadsim: ${MUJOCO_LIBRARY} not found in the mujoco wheel")
endif()
message(STATUS "roadsim: building against MuJoCo ${MUJOCO_VERSION} in ${MUJOCO_DIR}")

# -ffp-contract=off: no fused multiply-adds where a target has them (x86-64 without -march
# has none), so the native doubles are the same on every target; site_motion.h repeats
# MuJoCo's own arithmetic and relies on it.
set(ROADSIM_COMPILE_OPTIONS -Wall -Wextra -Wno-unused-parameter -ffp-contract=off)

add_library(roadsim_hydraulics SHARED
  hydraulics/plugin/register.cc
  hydraulics/plugin/servo_actuator.cc
  hydraulics/plugin/servo_actuator_config.cc
  hydraulics/plugin/servo_actuator_substeps.cc
  hydraulics/plugin/pressure_step.cc
  hydraulics/plugin/line_step.cc
  hydraulics/plugin/inner_controller.cc
  hydraulics/plugin/servovalve.cc
  hydraulics/plugin/line_modes.cc
  hydraulics/plugin/modal_form.cc
  hydraulics/plugin/suspension.cc)
target_include_directories(roadsim_hydraulics PRIVATE "${MUJOCO_DIR}/include" hydraulics/plugin)
target_link_libraries(roadsim_hydraulics PRIVATE "${MUJOCO_LIBRARY}")
target_compile_options(roadsim_hydraulics PRIVATE ${ROADSIM_COMPILE_OPTIONS})
set_target_properties(roadsim_hydraulics PROPERTIES
  CXX_VISIBILITY_PRESET hidden
  BUILD_RPATH "${MUJOCO_DIR}"
  INSTALL_RPATH "$ORIGIN/../../mujoco")

# The layers: hydraulics/plugin at the bottom, envs/native above it. envs/native's sources
# see the plugin's headers (task_step.cc reads the state layout and fault bits of
# servo_actuator_schema.h); no hydraulics target has envs/native on its include path. The
# task step is an object library linked into the plugin library, so that envs/task_step.py
# finds it in the library the rig already loads (one build, checked once against MuJoCo),
# and each layer exports its own tables to its own Python module.
add_library(roadsim_task_step OBJECT envs/native/task_step.cc)
target_include_directories(roadsim_task_step PRIVATE envs/native hydraulics/plugin)
target_compile_options(roadsim_task_step PRIVATE ${ROADSIM_COMPILE_OPTIONS})
set_target_properties(roadsim_task_step PROPERTIES
  POSITION_INDEPENDENT_CODE ON
  CXX_VISIBILITY_PRESET hidden)
target_sources(roadsim_hydraulics PRIVATE $<TARGET_OBJECTS:roadsim_task_step>)

# The tables as Python modules, each printed by a small exporter compiled from the same
# headers: the plugins' as roadsim.hydraulics._schema, the task step's as
# roadsim.envs._task_step_schema.
add_executable(roadsim_schema_export hydraulics/plugin/schema_export.cc)
add_custom_command(
  OUTPUT "${CMAKE_BINARY_DIR}/_schema.py"
  COMMAND roadsim_schema_export > "${CMAKE_BINARY_DIR}/_schema.py"
  DEPENDS roadsim_schema_export
  COMMENT "roadsim: writing _schema.py from the plugin tables")
add_custom_target(roadsim_schema ALL DEPENDS "${CMAKE_BINARY_DIR}/_schema.py")

add_executable(roadsim_task_step_schema_export envs/native/task_step_schema_export.cc)
target_include_directories(roadsim_task_step_schema_export PRIVATE envs/native hydraulics/plugin)
add_custom_command(
  OUTPUT "${CMAKE_BINARY_DIR}/_task_step_schema.py"
  COMMAND roadsim_task_step_schema_export > "${CMAKE_BINARY_DIR}/_task_step_schema.py"
  DEPENDS roadsim_task_step_schema_export
  COMMENT "roadsim: writing _task_step_schema.py from the task step's table")
add_custom_target(roadsim_task_step_schema ALL DEPENDS "${CMAKE_BINARY_DIR}/_task_step_schema.py")

# What the Python loader checks before it loads the library.
file(WRITE "${CMAKE_BINARY_DIR}/_build_info.py"
  "\"\"\"Written by CMake when the plugin was built.\"\"\"\n"
  "MUJOCO_VERSION = \"${MUJOCO_VERSION}\"\n"
  "LIBRARY = \"$<TARGET_FILE_NAME:roadsim_hydraulics>\"\n")
file(GENERATE OUTPUT "${CMAKE_BINARY_DIR}/_build_info_gen.py"
  INPUT "${CMAKE_BINARY_DIR}/_build_info.py")

install(TARGETS roadsim_hydraulics LIBRARY DESTINATION roadsim/hydraulics)
install(FILES "${CMAKE_BINARY_DIR}/_build_info_gen.py" DESTINATION roadsim/hydraulics
        RENAME _build_info.py)
install(FILES "${CMAKE_BINARY_DIR}/_schema.py" DESTINATION roadsim/hydraulics)
install(FILES "${CMAKE_BINARY_DIR}/_task_step_schema.py" DESTINATION roadsim/envs)
install(FILES __init__.py cli.py files.py plotting.py settings.py setups.py DESTINATION roadsim)
