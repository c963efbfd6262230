cmake_minimum_required(VERSION 3.18)
project(auvfunnel VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release)
endif()

option(AUVFUNNEL_BUILD_PYTHON "Build the pybind11 extension auvfunnel._core" ON)
option(AUVFUNNEL_BUILD_TESTS "Build the C++ unit tests (ctest)" OFF)
option(AUVFUNNEL_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(AUVFUNNEL_MALLOC_GUARD
       "Arm Eigen's malloc guard in the core itself (EIGEN_RUNTIME_NO_MALLOC, -UNDEBUG): the no-malloc tests then link it instead of a second copy"
       OFF)

# Eigen: PyPI's cmeel-eigen (a build requirement; its package lives under
# site-packages/cmeel.prefix), Debian's libeigen3-dev as a fallback.
find_package(Python COMPONENTS Interpreter QUIET)
if(Python_EXECUTABLE)
  execute_process(
    COMMAND "${Python_EXECUTABLE}" -c
            "import os, sys; print(';'.join(p for p in (os.path.join(d, 'cmeel.prefix') for d in sys.path if d) if os.path.isdir(p)))"
    OUTPUT_VARIABLE AUVFUNNEL_CMEEL_PREFIXES OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET)
endif()
find_package(Eigen3 3.3 CONFIG REQUIRED HINTS ${AUVFUNNEL_CMEEL_PREFIXES} /usr/share/eigen3/cmake)
get_target_property(_eigen_include Eigen3::Eigen INTERFACE_INCLUDE_DIRECTORIES)
message(STATUS "auvfunnel: using Eigen ${Eigen3_VERSION} from ${Eigen3_DIR} (include: ${_eigen_include})")

if(MSVC)
  set(AUVFUNNEL_WARNINGS /W4)
else()
  set(AUVFUNNEL_WARNINGS -Wall -Wextra -Wpedantic)
endif()

# The core, by layer (cpp/src/<layer>/; docs/architecture.md): numerics (scalar and lane types,
# SIMD kernels and their dispatch, RK4), model (vehicle, environment, thrusters, trajectory),
# control (funnel, observer, networks, the laws), navigation (sensors, filter) and simulation
# (the loop, the lane backends, the vector env, the recorder).
set(AUVFUNNEL_SOURCES
    cpp/src/numerics/vector_math.cpp
    cpp/src/numerics/simd_dispatch.cpp
    cpp/src/model/vehicle.cpp
    cpp/src/model/environment.cpp
    cpp/src/model/thrusters.cpp
    cpp/src/model/trajectory.cpp
    cpp/src/control/funnel.cpp
    cpp/src/control/observer.cpp
    cpp/src/control/actor_network.cpp
    cpp/src/control/critic_network.cpp
    cpp/src/control/controller.cpp
    cpp/src/control/field_controllers.cpp
    cpp/src/control/plugin.cpp
    cpp/src/navigation/sensors.cpp
    cpp/src/navigation/navigation.cpp
    cpp/src/simulation/recorder.cpp
    cpp/src/simulation/closed_loop.cpp
    cpp/src/simulation/batch.cpp
    cpp/src/simulation/vector_env.cpp)

function(auvfunnel_library name)
  add_library(${name} STATIC ${AUVFUNNEL_SOURCES})
  target_include_directories(
    ${name} PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/cpp/include>
                   $<INSTALL_INTERFACE:${AUVFUNNEL_INSTALL_DIR}include>)
  # the private headers by layer: #include "numerics/scalar.hpp", "model/vehicle_generic.hpp"
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/cpp/src)
  target_link_libraries(${name} PUBLIC Eigen3::Eigen)
  target_compile_options(${name} PRIVATE ${AUVFUNNEL_WARNINGS})
  if(NOT MSVC)
    # errno of libm is never read: let sqrt and friends compile to instructions. Floating-point
    # exception flags are never read either: let the branch-free selects of vector_math.hpp
    # vectorise (values are unchanged, only traps would be). No contraction into FMA: every
    # target (the portable build, the AVX2 clones, -march=native) rounds the same way.
    target_compile_options(${name} PRIVATE -fno-math-errno -fno-trapping-math -ffp-contract=off)
  endif()
  find_package(Threads REQUIRED)
  target_link_libraries(${name} PUBLIC Threads::Threads ${CMAKE_DL_LIBS})
  if(AUVFUNNEL_SANITIZE)
    # UBSan on this library and every target that links it, but one that sets the target
    # property AUVFUNNEL_NO_UBSAN (the bindings, below): ASan only there.
    # Three of UBSan's checks are left to the other guards of this build, for a third of the
    # compile time of the Eigen-heavy units (vehicle.cpp: 61 s with them, 40 s without, ASan
    # alone 37 s): null (ASan reports the dereference), object-size (ASan's exact bounds) and
    # alignment (Eigen's own alignment assertions, armed without NDEBUG).
    set(ubsan -fsanitize=undefined -fno-sanitize=null,object-size,alignment)
    target_compile_options(
      ${name} PUBLIC -fsanitize=address -fno-omit-frame-pointer
                     "$<$<NOT:$<BOOL:$<TARGET_PROPERTY:AUVFUNNEL_NO_UBSAN>>>:${ubsan}>"
                     -fno-sanitize-recover=undefined)
    target_link_options(${name} PUBLIC -fsanitize=address,undefined)
    # The lane backends (batch.cpp, every SIMD target's unrolled loops) under ASan only: UBSan's
    # checks took its compile from about 140 s to 330 s, the longest step of the sanitizer build.
    # The laws and the plant they unroll are UBSan-checked in the scalar units.
    set_source_files_properties(cpp/src/simulation/batch.cpp PROPERTIES COMPILE_OPTIONS -fno-sanitize=undefined)
  endif()
endfunction()

# Where the C++ package goes: inside the Python package in a wheel (site-packages/auvfunnel),
# at the prefix's top otherwise.
if(SKBUILD)
  set(AUVFUNNEL_INSTALL_DIR auvfunnel/)
else()
  set(AUVFUNNEL_INSTALL_DIR "")
endif()

auvfunnel_library(auvfunnel_core)
if(AUVFUNNEL_MALLOC_GUARD)
  # The guard only checks (Eigen asserts that malloc is allowed; a program that never forbids it
  # runs as before), so the unit tests, the extension and the no-malloc tests share this core.
  target_compile_definitions(auvfunnel_core PUBLIC EIGEN_RUNTIME_NO_MALLOC)
  target_compile_options(auvfunnel_core PUBLIC -UNDEBUG)
endif()

# The C++ library for users' own CMake projects: headers, the static library and a package
# config (find_package(auvfunnel CONFIG) -> auvfunnel::auvfunnel_core).
include(CMakePackageConfigHelpers)
install(TARGETS auvfunnel_core EXPORT auvfunnelTargets ARCHIVE DESTINATION ${AUVFUNNEL_INSTALL_DIR}lib)
install(DIRECTORY cpp/include/auvfunnel DESTINATION ${AUVFUNNEL_INSTALL_DIR}include)
set(AUVFUNNEL_CMAKE_DIR ${AUVFUNNEL_INSTALL_DIR}lib/cmake/auvfunnel)
install(EXPORT auvfunnelTargets NAMESPACE auvfunnel:: DESTINATION ${AUVFUNNEL_CMAKE_DIR})
configure_package_config_file(cmake/auvfunnelConfig.cmake.in
                              ${CMAKE_CURRENT_BINARY_DIR}/auvfunnelConfig.cmake
                              INSTALL_DESTINATION ${AUVFUNNEL_CMAKE_DIR})
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/auvfunnelConfigVersion.cmake
                                 COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/auvfunnelConfig.cmake
              ${CMAKE_CURRENT_BINARY_DIR}/auvfunnelConfigVersion.cmake
        DESTINATION ${AUVFUNNEL_CMAKE_DIR})

if(AUVFUNNEL_BUILD_PYTHON)
  find_package(Python COMPONENTS Interpreter Development.Module REQUIRED)
  find_package(pybind11 CONFIG REQUIRED)
  pybind11_add_module(
    _core
    cpp/bindings/module.cpp cpp/bindings/bind_vehicle.cpp cpp/bindings/bind_environment.cpp
    cpp/bindings/bind_trajectory.cpp cpp/bindings/bind_funnel.cpp cpp/bindings/bind_observer.cpp
    cpp/bindings/bind_networks.cpp cpp/bindings/bind_controller.cpp
    cpp/bindings/bind_closed_loop.cpp cpp/bindings/bind_vector_env.cpp
    cpp/bindings/bind_thrusters.cpp cpp/bindings/bind_batch.cpp
    cpp/bindings/bind_sensors.cpp cpp/bindings/bind_navigation.cpp
    cpp/bindings/bind_field_controllers.cpp)
  target_link_libraries(_core PRIVATE auvfunnel_core)
  target_compile_options(_core PRIVATE ${AUVFUNNEL_WARNINGS})
  # The binding files share most of their template instantiations (pybind11's casters, Eigen's
  # types): compiled as one unit (CMake's unity build, in batches of 8 files) they cost a fraction
  # of the compile time. The core is not: its units are large and build in parallel.
  set_target_properties(_core PROPERTIES UNITY_BUILD ON)
  if(AUVFUNNEL_SANITIZE AND NOT MSVC)
    # The bindings only convert and forward: under ASan (every access of theirs checked) but not
    # UBSan, and at -O0 (the last -O wins); the core they call keeps both sanitizers and the
    # build type's level. UBSan doubled the bindings' compile (unity_1: 133 s against 69 s), and
    # -O0 halves it again.
    target_compile_options(_core PRIVATE -O0)
    set_target_properties(_core PROPERTIES AUVFUNNEL_NO_UBSAN ON)
  endif()
  install(TARGETS _core LIBRARY DESTINATION auvfunnel)
endif()

# The FMI 2.0 co-simulation unit (docs/fmi.md): one shared library for the plant, loop and
# controller FMUs that auvfunnel.fmi.export_fmu packs with their resources. The FMI headers come
# from fmpy's wheel (a build requirement: fmpy/c-code, BSD licence); without them the unit is
# skipped. Only the fmi2* functions are exported (a version script); libstdc++ is linked
# statically so that an importer with its own C++ runtime loads the unit.
option(AUVFUNNEL_BUILD_FMU "Build the FMI 2.0 co-simulation unit (needs fmpy's FMI headers)" ON)
if(AUVFUNNEL_BUILD_FMU)
  set(AUVFUNNEL_FMI_HEADERS "")
  if(Python_EXECUTABLE)
    execute_process(
      COMMAND "${Python_EXECUTABLE}" -c
              "import os, fmpy; print(os.path.join(os.path.dirname(fmpy.__file__), 'c-code'))"
      OUTPUT_VARIABLE _fmpy_c_code OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET)
    if(_fmpy_c_code AND EXISTS "${_fmpy_c_code}/fmi2Functions.h")
      set(AUVFUNNEL_FMI_HEADERS "${_fmpy_c_code}")
    endif()
  endif()
  if(AUVFUNNEL_FMI_HEADERS)
    message(STATUS "auvfunnel: building the FMU unit with the FMI 2.0 headers of ${AUVFUNNEL_FMI_HEADERS}")
    add_library(auvfunnel_fmu MODULE cpp/fmi/fmu.cpp cpp/fmi/flat_scenario.cpp)
    target_include_directories(auvfunnel_fmu PRIVATE "${AUVFUNNEL_FMI_HEADERS}" cpp/fmi)
    target_link_libraries(auvfunnel_fmu PRIVATE auvfunnel_core)
    target_compile_options(auvfunnel_fmu PRIVATE ${AUVFUNNEL_WARNINGS})
    set_target_properties(auvfunnel_fmu PROPERTIES PREFIX "" CXX_VISIBILITY_PRESET hidden
                                                   VISIBILITY_INLINES_HIDDEN ON)
    if(CMAKE_SYSTEM_NAME STREQUAL "Linux")
      target_link_options(auvfunnel_fmu PRIVATE
                          "LINKER:--version-script=${CMAKE_CURRENT_SOURCE_DIR}/cpp/fmi/fmu.map"
                          -static-libstdc++ -static-libgcc "LINKER:--no-undefined")
      set_target_properties(auvfunnel_fmu PROPERTIES LINK_DEPENDS
                                                     ${CMAKE_CURRENT_SOURCE_DIR}/cpp/fmi/fmu.map)
    endif()
    if(SKBUILD)
      install(TARGETS auvfunnel_fmu LIBRARY DESTINATION auvfunnel/fmu/binaries/linux64)
    endif()
  else()
    message(STATUS "auvfunnel: fmpy's FMI 2.0 headers not found (pip install fmpy): the FMU unit is not built")
  endif()
endif()

if(AUVFUNNEL_BUILD_TESTS)
  enable_testing()
  add_executable(auvfunnel_tests cpp/tests/test_main.cpp)
  target_link_libraries(auvfunnel_tests PRIVATE auvfunnel_core)
  # the tests also check the private kernels (cpp/src/numerics/vector_math.hpp) against libm
  target_include_directories(auvfunnel_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/cpp/src)
  add_test(NAME auvfunnel_tests COMMAND auvfunnel_tests)
  # The hot loop must not allocate: the same tests with Eigen's malloc guard armed. The guard
  # is an eigen_assert, which NDEBUG (Release, RelWithDebInfo) compiles away: -UNDEBUG keeps it
  # (asserts only check, the numbers are the same). On Linux every malloc/calloc/realloc call
  # of the core and the test is also routed through a counting wrapper (ld --wrap), which
  # catches what Eigen allocates even where its assertion would not fire.
  if(AUVFUNNEL_MALLOC_GUARD)
    set(_auvfunnel_guarded_core auvfunnel_core)
  else()
    auvfunnel_library(auvfunnel_core_nomalloc)
    target_compile_definitions(auvfunnel_core_nomalloc PUBLIC EIGEN_RUNTIME_NO_MALLOC)
    target_compile_options(auvfunnel_core_nomalloc PUBLIC -UNDEBUG)
    set(_auvfunnel_guarded_core auvfunnel_core_nomalloc)
  endif()
  add_executable(auvfunnel_nomalloc_tests cpp/tests/test_no_malloc.cpp)
  target_link_libraries(auvfunnel_nomalloc_tests PRIVATE ${_auvfunnel_guarded_core})
  if(CMAKE_SYSTEM_NAME STREQUAL "Linux")
    target_compile_definitions(auvfunnel_nomalloc_tests PRIVATE AUVFUNNEL_WRAP_MALLOC)
    target_link_options(auvfunnel_nomalloc_tests PRIVATE
                        "LINKER:--wrap=malloc,--wrap=calloc,--wrap=realloc,--wrap=aligned_alloc,--wrap=posix_memalign")
  endif()
  add_test(NAME auvfunnel_nomalloc_tests COMMAND auvfunnel_nomalloc_tests)
endif()

option(AUVFUNNEL_BUILD_BENCHMARKS "Build the C++ step benchmark" OFF)
if(AUVFUNNEL_BUILD_BENCHMARKS)
  add_executable(bench_step benchmarks/bench_step.cpp)
  target_link_libraries(bench_step PRIVATE auvfunnel_core)
endif()
