# The compiled WBOS tick and the state estimator's update: a Python extension against the Pinocchio that the Python `pin`
# package uses (the C++ headers and libraries the `pin` wheel installs under cmeel.prefix,
# or a system Pinocchio when `pin` is one). Built by `pip install` (scikit-build-core, via
# `make setup`) or by `colcon build` (plain CMake).
cmake_minimum_required(VERSION 3.18)
project(biped_native LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()

find_package(Python 3.10 COMPONENTS Interpreter Development.Module REQUIRED)
# The prefix of the Pinocchio the Python `pinocchio` module is: the C++ side must be the
# same build, or a model serialized by Python would not load here.
execute_process(
  COMMAND "${Python_EXECUTABLE}" -c
    "import pinocchio, pathlib; p = pathlib.Path(pinocchio.__file__).resolve(); print(next((str(a) for a in p.parents if a.name == 'cmeel.prefix'), ''))"
  OUTPUT_VARIABLE PIN_PREFIX OUTPUT_STRIP_TRAILING_WHITESPACE)
if(PIN_PREFIX)
  list(PREPEND CMAKE_PREFIX_PATH "${PIN_PREFIX}")
endif()
execute_process(COMMAND "${Python_EXECUTABLE}" -m nanobind --cmake_dir
                OUTPUT_VARIABLE nanobind_ROOT OUTPUT_STRIP_TRAILING_WHITESPACE)
find_package(nanobind CONFIG REQUIRED)
find_package(pinocchio REQUIRED)

# the kernels (ROS-free), linked into both modules
add_library(biped_kernels STATIC src/wbos_kernel.cpp src/kalman.cpp src/estimator_kernel.cpp
            src/planner_kernel.cpp)
# the planner's arithmetic as Python's to the bit: no fused multiply-add
set_source_files_properties(src/planner_kernel.cpp PROPERTIES COMPILE_OPTIONS -ffp-contract=off)
set_target_properties(biped_kernels PROPERTIES POSITION_INDEPENDENT_CODE ON)
target_link_libraries(biped_kernels PUBLIC pinocchio::pinocchio)
target_compile_options(biped_kernels PRIVATE -O2)

# _wbos: the kernels for biped_core (the controller's and the estimator's compiled backends)
nanobind_add_module(_wbos NB_STATIC src/bindings.cpp)
target_link_libraries(_wbos PRIVATE biped_kernels)
target_compile_options(_wbos PRIVATE -O2)

# _paths: the nodes' message paths (CDR in, kernel, CDR out) for biped_ros; no ROS headers
nanobind_add_module(_paths NB_STATIC src/paths_bindings.cpp src/messages.cpp
                    src/controller_path.cpp src/estimator_path.cpp src/planner_path.cpp
                    src/driver_path.cpp src/core_cycle.cpp)
target_link_libraries(_paths PRIVATE biped_kernels)
target_compile_options(_paths PRIVATE -O2)

# _sim: the simulator's sensing (biped_sim), against the MuJoCo headers of the `mujoco`
# Python module (its wheel ships them): it reads that module's mjModel and mjData
execute_process(
  COMMAND "${Python_EXECUTABLE}" -c
    "import mujoco, pathlib; print(pathlib.Path(mujoco.__file__).parent / 'include')"
  OUTPUT_VARIABLE MUJOCO_INCLUDE_DIR OUTPUT_STRIP_TRAILING_WHITESPACE)
if(NOT EXISTS "${MUJOCO_INCLUDE_DIR}/mujoco/mjdata.h")
  message(FATAL_ERROR "no MuJoCo headers at '${MUJOCO_INCLUDE_DIR}' (the mujoco Python "
                      "package ships them; pip install -r requirements.txt)")
endif()
nanobind_add_module(_sim NB_STATIC src/sim_sensing.cpp src/sim_period.cpp src/sim_driver.cpp)
target_include_directories(_sim PRIVATE "${MUJOCO_INCLUDE_DIR}")
# the physics period calls the loaded libmujoco's functions (dlopen of it, dlsym)
target_link_libraries(_sim PRIVATE ${CMAKE_DL_LIBS})
# the reference's arithmetic to the bit: no fused multiply-add
target_compile_options(_sim PRIVATE -O2 -ffp-contract=off)

# _rcl: a take that names the message's publisher (rclpy's does not), against the rcl of
# the ROS 2 the Python in use runs: the venv's wheels, or a sourced install
execute_process(
  COMMAND "${Python_EXECUTABLE}" -c
    "import os, sys, pathlib; c = [sys.prefix] + os.environ.get('AMENT_PREFIX_PATH', '').split(os.pathsep); print(next((p for p in c if p and pathlib.Path(p, 'include/rcl/rcl/subscription.h').is_file()), ''))"
  OUTPUT_VARIABLE ROS_PREFIX OUTPUT_STRIP_TRAILING_WHITESPACE)
set(NATIVE_TARGETS _wbos _paths _sim)
if(ROS_PREFIX)
  find_library(RCL_LIBRARY rcl PATHS "${ROS_PREFIX}/lib" NO_DEFAULT_PATH REQUIRED)
  find_library(RMW_LIBRARY rmw PATHS "${ROS_PREFIX}/lib" NO_DEFAULT_PATH REQUIRED)
  find_library(RCUTILS_LIBRARY rcutils PATHS "${ROS_PREFIX}/lib" NO_DEFAULT_PATH REQUIRED)
  file(GLOB ROS_INCLUDE_DIRS LIST_DIRECTORIES true "${ROS_PREFIX}/include/*")
  nanobind_add_module(_rcl NB_STATIC src/rcl_take.cpp src/rcl_requests.cpp)
  target_include_directories(_rcl PRIVATE ${ROS_INCLUDE_DIRS})
  target_link_libraries(_rcl PRIVATE ${RCL_LIBRARY} ${RMW_LIBRARY} ${RCUTILS_LIBRARY})
  set_target_properties(_rcl PROPERTIES INSTALL_RPATH "${ROS_PREFIX}/lib")
  list(APPEND NATIVE_TARGETS _rcl)
  message(STATUS "biped_native._rcl against the rcl of ${ROS_PREFIX}")
else()
  message(WARNING "no rcl headers found (sys.prefix, AMENT_PREFIX_PATH): biped_native._rcl "
                  "is not built; the nodes then cannot tell two publishers of a stream apart")
endif()

if(SKBUILD)
  install(TARGETS ${NATIVE_TARGETS} LIBRARY DESTINATION biped_native)
else()
  set(SITE "lib/python${Python_VERSION_MAJOR}.${Python_VERSION_MINOR}/site-packages")
  install(TARGETS ${NATIVE_TARGETS} LIBRARY DESTINATION "${SITE}/biped_native")
  install(FILES biped_native/__init__.py DESTINATION "${SITE}/biped_native")
  install(FILES package.xml DESTINATION share/biped_native)
  install(FILES resource/biped_native DESTINATION share/ament_index/resource_index/packages)
endif()
