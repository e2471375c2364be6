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

add_library(roadsim_hydraulics SHARED
  hydraulics/plugin/register.cc
  hydraulics/plugin/servo_actuator.cc
  hydraulics/plugin/pressure_step.cc
  hydraulics/plugin/line_step.cc
  hydraulics/plugin/inner_controller.cc
  hydraulics/plugin/servovalve.cc
  hydraulics/plugin/line_modes.cc
  hydraulics/plugin/modal_form.cc
  hydraulics/plugin/suspension.cc
  envs/native/task_step.cc)
target_include_directories(roadsim_hydraulics PRIVATE "${MUJOCO_DIR}/include" hydraulics/plugin envs/native)
target_link_libraries(roadsim_hydraulics PRIVATE "${MUJOCO_LIBRARY}")
# -ffp-contract=off: no fused multiply-adds where a target has them (x86-64 without -march
# has none), so the plugin's doubles are the same on every target; site_motion.h repeats
# MuJoCo's own arithmetic and relies on it.
target_compile_options(roadsim_hydraulics PRIVATE -Wall -Wextra -Wno-unused-parameter -ffp-contract=off)
set_target_properties(roadsim_hydraulics PROPERTIES
  CXX_VISIBILITY_PRESET hidden
  BUILD_RPATH "${MUJOCO_DIR}"
  INSTALL_RPATH "$ORIGIN/../../mujoco")

# The plugins' tables as a Python module (roadsim.hydraulics._schema), printed by a small
# exporter compiled from the same headers.
add_executable(roadsim_schema_export hydraulics/plugin/schema_export.cc)
target_include_directories(roadsim_schema_export PRIVATE envs/native)
add_custom_command(
  OUTPUT "${CMAKE_BINARY_DIR}/_schema.py"
  COMMAND roadsim_schema_export > "${CMAKE_BINARY_DIR}/_schema.py"
  DEPENDS roadsim_schema_export
  COMMENT "roadsim: writing _schema.py from the plugin tables")
add_custom_target(roadsim_schema ALL DEPENDS "${CMAKE_BINARY_DIR}/_schema.py")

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
install(FILES __init__.py cli.py files.py plotting.py settings.py setups.py DESTINATION roadsim)
