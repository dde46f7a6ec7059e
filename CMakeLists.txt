# Mimic: native core (C++17, Eigen), pybind11 module for the Blender add-on, GoogleTest suites.
cmake_minimum_required(VERSION 3.18)
project(mimic LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()

option(MIMIC_BUILD_TESTS "Build GoogleTest suites and the in-Blender CTest entry" ON)
option(MIMIC_BUILD_PYTHON "Build the pybind11 module into addon/" ON)
option(MIMIC_BUILD_BENCHMARKS "Build Google Benchmark suites (not run by tests)" ON)
option(MIMIC_SANITIZE "Build with AddressSanitizer and UBSan" OFF)
option(MIMIC_FUZZ "Build the libFuzzer targets in tests/fuzz (needs clang)" OFF)

if(MIMIC_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

find_package(Eigen3 3.3 REQUIRED NO_MODULE)

# The core: one .cc per header in native/include/mimic; pure C++ on Eigen, no Python types.
file(GLOB MIMIC_CORE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/native/src/*.cc)
add_library(mimic_core STATIC ${MIMIC_CORE_SOURCES})
target_include_directories(mimic_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/native/include)
target_link_libraries(mimic_core PUBLIC Eigen3::Eigen)
target_compile_options(mimic_core PRIVATE -Wall -Wextra)

if(MIMIC_BUILD_PYTHON)
  # Debian's Python 3.11 is the one Debian's Blender embeds, so the module imports in both.
  set(Python_EXECUTABLE /usr/bin/python3 CACHE FILEPATH "Python the module is built for")
  find_package(Python 3.11 EXACT REQUIRED COMPONENTS Interpreter Development.Module)
  find_package(pybind11 CONFIG REQUIRED)
  file(GLOB MIMIC_BINDING_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/native/python/*.cc)
  pybind11_add_module(_mimic_native ${MIMIC_BINDING_SOURCES})
  target_link_libraries(_mimic_native PRIVATE mimic_core)
  # The add-on loads the module from its own folder (addon/ is the "mimic" package).
  set_target_properties(_mimic_native PROPERTIES
    LIBRARY_OUTPUT_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/addon)
endif()

if(MIMIC_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  include(GoogleTest)
  # One executable per area: tests/<area>_test.cc.
  file(GLOB MIMIC_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/tests/*_test.cc)
  file(GLOB MIMIC_TEST_SUPPORT CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/tests/support/*.cc)
  if(MIMIC_TEST_SUPPORT)
    add_library(mimic_test_support STATIC ${MIMIC_TEST_SUPPORT})
    target_link_libraries(mimic_test_support PUBLIC mimic_core GTest::gtest)
    target_include_directories(mimic_test_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/tests)
  endif()
  foreach(src ${MIMIC_TEST_SOURCES})
    get_filename_component(name ${src} NAME_WE)
    add_executable(${name} ${src})
    target_link_libraries(${name} PRIVATE mimic_core GTest::gtest_main)
    if(MIMIC_TEST_SUPPORT)
      target_link_libraries(${name} PRIVATE mimic_test_support)
    endif()
    target_compile_definitions(${name} PRIVATE
      MIMIC_SHARED_DATA="${CMAKE_CURRENT_SOURCE_DIR}/../shared/data"
      MIMIC_SOURCE_DIR="${CMAKE_CURRENT_SOURCE_DIR}")
    gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES LABELS cpp)
  endforeach()

  if(MIMIC_BUILD_PYTHON)
    # Python tests of the bindings (plain python3, no bpy) and the in-Blender tests.
    add_test(NAME python_bindings
      COMMAND /usr/bin/python3 -m pytest -q ${CMAKE_CURRENT_SOURCE_DIR}/tests/python)
    set_tests_properties(python_bindings PROPERTIES LABELS python)
    add_test(NAME blender_tests
      COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/blender_tests/run.sh)
    set_tests_properties(blender_tests PROPERTIES LABELS blender TIMEOUT 2400)
    # Blender's real window under Xvfb, driven by xdotool (issue 19); screenshots in the build dir.
    add_test(NAME blender_real_clicks
      COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/blender_tests/gui/real_clicks.py
              --out ${CMAKE_BINARY_DIR}/real_clicks)
    set_tests_properties(blender_real_clicks PROPERTIES LABELS blender TIMEOUT 600 RUN_SERIAL TRUE)
    # dist/mimic-<version>.zip installed into a fresh user-scripts folder, the demo run through it.
    add_test(NAME package COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/tools/package_test.sh)
    set_tests_properties(package PROPERTIES LABELS blender TIMEOUT 300)
  endif()
endif()

if(MIMIC_BUILD_BENCHMARKS)
  find_package(benchmark QUIET)
  if(benchmark_FOUND)
    file(GLOB MIMIC_BENCH_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/native/bench/*_bench.cc)
    foreach(src ${MIMIC_BENCH_SOURCES})
      get_filename_component(name ${src} NAME_WE)
      add_executable(${name} ${src})
      target_link_libraries(${name} PRIVATE mimic_core benchmark::benchmark_main)
      target_compile_definitions(${name} PRIVATE
        MIMIC_SHARED_DATA="${CMAKE_CURRENT_SOURCE_DIR}/../shared/data")
    endforeach()
  endif()
endif()

if(MIMIC_FUZZ)
  # libFuzzer + ASan + UBSan; run by tools/fuzz.sh with a bounded time.
  file(GLOB MIMIC_FUZZ_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/tests/fuzz/*_fuzz.cc)
  foreach(src ${MIMIC_FUZZ_SOURCES})
    get_filename_component(name ${src} NAME_WE)
    add_executable(${name} ${src})
    target_link_libraries(${name} PRIVATE mimic_core)
    target_compile_options(${name} PRIVATE -fsanitize=fuzzer,address,undefined)
    target_link_options(${name} PRIVATE -fsanitize=fuzzer,address,undefined)
  endforeach()
endif()
