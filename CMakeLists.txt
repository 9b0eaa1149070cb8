cmake_minimum_required(VERSION 3.18)

# scikit-build-core passes the name and version from pyproject.toml; a plain CMake
# build (C++ tests, bench, sanitizers) falls back to these.
if(NOT DEFINED SKBUILD_PROJECT_NAME)
  set(SKBUILD_PROJECT_NAME hpso_cpp)
  set(SKBUILD_PROJECT_VERSION 0.1.0)
endif()
project(${SKBUILD_PROJECT_NAME} VERSION ${SKBUILD_PROJECT_VERSION} LANGUAGES CXX)

if(SKBUILD)
  set(_hpso_python_default ON)
else()
  set(_hpso_python_default OFF)
endif()
option(HPSO_BUILD_PYTHON "Build the pybind11 module hpso_cpp._core" ${_hpso_python_default})
option(HPSO_BUILD_TESTS "Build the C++ unit tests (doctest, run by ctest)" OFF)
option(HPSO_BUILD_BENCH "Build the standalone benchmark binary" ON)
option(HPSO_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(HPSO_WERROR "Treat compiler warnings as errors" OFF)
# x86-64-v2 (SSE4.2, 2009 on) turns floor/ceil into single instructions in the fitness.
if(CMAKE_SYSTEM_PROCESSOR MATCHES "x86_64|AMD64")
  set(_hpso_v2_default ON)
else()
  set(_hpso_v2_default OFF)
endif()
option(HPSO_X86_64_V2 "Compile for x86-64-v2 (SSE4.2)" ${_hpso_v2_default})

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release)
endif()
list(APPEND CMAKE_MODULE_PATH "${CMAKE_CURRENT_SOURCE_DIR}/cpp/cmake")

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(OpenCV QUIET CONFIG COMPONENTS core imgproc)
if(NOT OpenCV_FOUND)
  find_package(OpenCVModules REQUIRED)
endif()
find_package(Threads REQUIRED)
find_package(nlohmann_json 3 REQUIRED)

# The field JSON shipped in the package; the bench and the C++ tests fall back to it.
set(HPSO_DEFAULT_FIELD_JSON "${CMAKE_CURRENT_SOURCE_DIR}/python/hpso_cpp/data/default_field.json")

# Options every target of ours shares.
add_library(hpso_options INTERFACE)
target_compile_options(hpso_options INTERFACE -Wall -Wextra -Wconversion)
# errno is never read; lets lround and sqrt compile to single instructions.
target_compile_options(hpso_options INTERFACE -fno-math-errno)
if(HPSO_X86_64_V2)
  target_compile_options(hpso_options INTERFACE -march=x86-64-v2)
endif()
if(HPSO_WERROR)
  target_compile_options(hpso_options INTERFACE -Werror)
endif()
if(HPSO_SANITIZE)
  target_compile_options(hpso_options INTERFACE -fsanitize=address,undefined
                                                -fno-omit-frame-pointer -fno-sanitize-recover=all)
  target_link_options(hpso_options INTERFACE -fsanitize=address,undefined)
endif()

# The core: map analysis, segmentation, potential field, fitness.
add_library(hpso_core STATIC
  cpp/src/map.cpp
  cpp/src/segmentation.cpp
  cpp/src/potential_field.cpp
  cpp/src/fitness.cpp
  cpp/src/problem.cpp
  cpp/src/fuzzy.cpp
  cpp/src/planner.cpp
  cpp/src/swarm.cpp
  cpp/src/free_route.cpp
  cpp/src/pso.cpp
  cpp/src/round_helper.cpp
  cpp/src/gsa.cpp
  cpp/src/ga.cpp
  cpp/src/field_spec.cpp
  cpp/src/optimal.cpp
  cpp/src/reachability.cpp
  cpp/src/refine.cpp
  cpp/src/corridor.cpp
  cpp/src/describe.cpp
  cpp/src/interrupt.cpp
  cpp/src/memory.cpp
)
add_library(hpso::core ALIAS hpso_core)
target_include_directories(hpso_core PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/cpp/include>)
target_link_libraries(hpso_core
  PUBLIC Eigen3::Eigen Threads::Threads
  PRIVATE opencv_core opencv_imgproc nlohmann_json::nlohmann_json hpso_options)
set_target_properties(hpso_core PROPERTIES POSITION_INDEPENDENT_CODE ON)

if(HPSO_BUILD_PYTHON)
  set(PYBIND11_FINDPYTHON ON)
  find_package(pybind11 2.12 CONFIG REQUIRED)
  pybind11_add_module(_core
    cpp/bindings/module.cpp
    cpp/bindings/bind_map.cpp
    cpp/bindings/bind_field.cpp
    cpp/bindings/bind_fitness.cpp
    cpp/bindings/bind_fuzzy.cpp
    cpp/bindings/bind_refine.cpp
    cpp/bindings/bind_corridor.cpp
    cpp/bindings/bind_planner.cpp
    cpp/bindings/bind_field_spec.cpp
    cpp/bindings/bind_optimal.cpp
  )
  target_link_libraries(_core PRIVATE hpso::core hpso_options)
  install(TARGETS _core LIBRARY DESTINATION hpso_cpp)
endif()

if(HPSO_BUILD_BENCH)
  add_executable(hpso_bench cpp/bench/bench_main.cpp)
  target_link_libraries(hpso_bench PRIVATE hpso::core hpso_options)
  # PNG input for the bench only (the core reads no image files).
  find_package(PNG QUIET)
  if(PNG_FOUND)
    target_link_libraries(hpso_bench PRIVATE PNG::PNG)
    target_compile_definitions(hpso_bench PRIVATE HPSO_BENCH_PNG)
  endif()
  target_compile_definitions(hpso_bench PRIVATE
    HPSO_DEFAULT_FIELD_JSON="${HPSO_DEFAULT_FIELD_JSON}" HPSO_VERSION="${PROJECT_VERSION}")
  if(SKBUILD)
    # Shipped inside the package so `python -m hpso_cpp bench` can find it.
    install(TARGETS hpso_bench RUNTIME DESTINATION hpso_cpp/bin)
  else()
    install(TARGETS hpso_bench RUNTIME DESTINATION bin)
  endif()
endif()

if(HPSO_BUILD_TESTS)
  enable_testing()
  find_package(doctest REQUIRED)
  add_executable(hpso_cpp_tests
    tests/cpp/main.cpp
    tests/cpp/test_map.cpp
    tests/cpp/test_potential_field.cpp
    tests/cpp/test_fitness.cpp
    tests/cpp/test_fuzzy.cpp
    tests/cpp/test_planner.cpp
    tests/cpp/test_field_spec.cpp
    tests/cpp/test_optimal.cpp
    tests/cpp/test_reachability.cpp
    tests/cpp/test_refine.cpp
    tests/cpp/test_corridor.cpp
    tests/cpp/test_describe.cpp
    tests/cpp/test_interrupt.cpp
    tests/cpp/test_free_route.cpp
    tests/cpp/test_swarm_threads.cpp
  )
  target_link_libraries(hpso_cpp_tests PRIVATE hpso::core doctest::doctest hpso_options)
  # The internal headers of cpp/src, for the tests of detail:: functions.
  target_include_directories(hpso_cpp_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/cpp/src)
  target_compile_definitions(hpso_cpp_tests PRIVATE
    HPSO_DEFAULT_FIELD_JSON="${HPSO_DEFAULT_FIELD_JSON}")
  include(doctest)
  doctest_discover_tests(hpso_cpp_tests)
  if(HPSO_BUILD_BENCH)
    # The bench binary end to end: every method plans on the default field.
    foreach(method h-pso pso-pfn pso-native h-gsa gsa-pfn gsa-native ga-native)
      add_test(NAME bench_plan_${method}
               COMMAND hpso_bench plan --method ${method} --runs 3 --iterations 40 --json)
      set_tests_properties(bench_plan_${method} PROPERTIES
        PASS_REGULAR_EXPRESSION "\"field\": \"fira-adult-default\".*\"success_rate\"")
    endforeach()
    # The corridor search seeding a swarm spread around it, then the refinement stage.
    add_test(NAME bench_plan_corridor_spread
             COMMAND hpso_bench plan --runs 3 --refine --stall 10 --corridor 5 --spread 5 --json)
    set_tests_properties(bench_plan_corridor_spread PROPERTIES
      PASS_REGULAR_EXPRESSION "\"success_rate\": 1.0000.*\"corridor_spread\": 5,")
    # A robot wider than the field: the reachability check answers, or with it off the swarm
    # searches in vain.
    add_test(NAME bench_plan_no_way COMMAND hpso_bench plan --runs 2 --width 400)
    set_tests_properties(bench_plan_no_way PROPERTIES
      PASS_REGULAR_EXPRESSION "no way \\(the reachability check proved it\\): 2 plans")
    add_test(NAME bench_plan_no_reachability
             COMMAND hpso_bench plan --runs 2 --width 400 --iterations 5 --restarts 0
                     --no-reachability)
    set_tests_properties(bench_plan_no_reachability PROPERTIES
      PASS_REGULAR_EXPRESSION "success 0.0 %" FAIL_REGULAR_EXPRESSION "no way")
    add_test(NAME bench_version COMMAND hpso_bench --version)
    set_tests_properties(bench_version PROPERTIES
      PASS_REGULAR_EXPRESSION "^hpso_bench ${PROJECT_VERSION}")
    add_test(NAME bench_help COMMAND hpso_bench --help)
    set_tests_properties(bench_help PROPERTIES PASS_REGULAR_EXPRESSION "usage: hpso_bench")
    add_test(NAME bench_optimal COMMAND hpso_bench optimal --repeats 3 --json)
    set_tests_properties(bench_optimal PROPERTIES PASS_REGULAR_EXPRESSION "\"feasible\": true")
  endif()
endif()
