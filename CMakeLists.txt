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
option(MIMIC_WERROR "Treat compiler warnings as errors (every target)" OFF)
set(MIMIC_SHARED_DATA_DIR "${CMAKE_CURRENT_SOURCE_DIR}/../shared/data" CACHE PATH
    "The real motion capture the tests and benchmarks read (CMU clips; see its README)")

if(MIMIC_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

# Warnings: one interface target that every target links, so they are the same everywhere.
add_library(mimic_warnings INTERFACE)
target_compile_options(mimic_warnings INTERFACE -Wall -Wextra -Wshadow $<$<BOOL:${MIMIC_WERROR}>:-Werror>)

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
# std::thread: the stages that stream a whole clip split it between the cores.
set(THREADS_PREFER_PTHREAD_FLAG ON)
find_package(Threads REQUIRED)

# The core: pure C++ on Eigen, no Python types, in five layers, one static library each,
# linked only to the layers below it (docs/architecture.md). Public headers in
# native/include/mimic/<layer>/, one .cc per header in native/src/<layer>/:
#  base: status, math, rotation, signal, parallel, bounded steps, enum names;
#  rig (on base): skeleton, motion, kinematics, bone maps, rig presets, anthropometry, IK, curves;
#  io (on rig): BVH;
#  abstraction (on rig; paper §3-4, §6): zero-crossings, tags, constraints, gaze, floor contacts;
#  retarget (on abstraction; §5): transfer, interpolation, control rigs, constraint goals and
#    Retarget(), whose stages' headers are private (native/src/retarget/stages/).
# Each layer compiles against an include root that holds only its own and the lower layers'
# headers (links in the build tree): a header included from a higher layer does not compile.
set(MIMIC_LAYER_base_SOURCES rotation signal bounded_steps)
set(MIMIC_LAYER_rig_SOURCES skeleton motion kinematics bone_map rig_presets anthropometry ik curves)
set(MIMIC_LAYER_io_SOURCES bvh)
set(MIMIC_LAYER_abstraction_SOURCES zero_crossings tags constraints gaze foot_contacts abstraction)
set(MIMIC_LAYER_retarget_SOURCES transfer interpolate control_rig constraint_goals retarget
  stages/goal_plan stages/root_goals stages/foot_plant stages/foot_stance stages/foot_swing stages/foot_root_drop
  stages/body_holds stages/limb_solve stages/gaze_solve
  stages/clearance stages/surface_goals stages/retarget_report)
set(MIMIC_LAYER_base_BELOW "")
set(MIMIC_LAYER_rig_BELOW base)
set(MIMIC_LAYER_io_BELOW base rig)
set(MIMIC_LAYER_abstraction_BELOW base rig)
set(MIMIC_LAYER_retarget_BELOW base rig abstraction)
foreach(layer base rig io abstraction retarget)
  set(root ${CMAKE_BINARY_DIR}/layer_include/${layer})
  file(MAKE_DIRECTORY ${root}/mimic)
  foreach(visible ${MIMIC_LAYER_${layer}_BELOW} ${layer})
    file(CREATE_LINK ${CMAKE_CURRENT_SOURCE_DIR}/native/include/mimic/${visible} ${root}/mimic/${visible} SYMBOLIC)
  endforeach()
  list(TRANSFORM MIMIC_LAYER_${layer}_SOURCES PREPEND native/src/${layer}/)
  list(TRANSFORM MIMIC_LAYER_${layer}_SOURCES APPEND .cc)
  add_library(mimic_${layer} STATIC ${MIMIC_LAYER_${layer}_SOURCES})
  target_include_directories(mimic_${layer} PUBLIC ${root})
  list(TRANSFORM MIMIC_LAYER_${layer}_BELOW PREPEND mimic_ OUTPUT_VARIABLE below)
  target_link_libraries(mimic_${layer} PUBLIC ${below} Eigen3::Eigen Threads::Threads PRIVATE mimic_warnings)
endforeach()
target_include_directories(mimic_retarget PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/native/src/retarget)
# Everything public, for the bindings, tests and benchmarks.
add_library(mimic_core INTERFACE)
target_link_libraries(mimic_core INTERFACE mimic_retarget mimic_io)

if(MIMIC_BUILD_PYTHON)
  # The module for Python3_EXECUTABLE (the tests' Python) and for each of MIMIC_EXTRA_PYTHONS
  # (tools/setup.sh: every other Python of tools/blender_versions.tsv), one core for all. They
  # sit side by side in addon/ (the "mimic" package); each Python loads the one with its tag.
  set(MIMIC_EXTRA_PYTHONS "" CACHE STRING "Other Python interpreters to build the native module for")
  find_package(Python3 3.11 REQUIRED COMPONENTS Interpreter Development.Module)
  find_package(pybind11 2.12 CONFIG REQUIRED)
  set(MIMIC_BINDING_SOURCES
    native/python/module.cc native/python/conversions.cc native/python/skeleton_bindings.cc
    native/python/bvh_bindings.cc native/python/abstraction_bindings.cc native/python/mapping_bindings.cc
    native/python/retarget_bindings.cc native/python/control_rig_bindings.cc)
  pybind11_add_module(_mimic_native ${MIMIC_BINDING_SOURCES})
  target_link_libraries(_mimic_native PRIVATE mimic_core mimic_warnings)
  set_target_properties(_mimic_native PROPERTIES LIBRARY_OUTPUT_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/addon)
  add_custom_target(python_modules DEPENDS _mimic_native)
  foreach(python ${MIMIC_EXTRA_PYTHONS})
    execute_process(
      COMMAND ${python} -c "import sysconfig; print(sysconfig.get_paths()['include'] + ';' + sysconfig.get_config_var('EXT_SUFFIX'))"
      OUTPUT_VARIABLE python_info OUTPUT_STRIP_TRAILING_WHITESPACE RESULT_VARIABLE python_rc)
    if(NOT python_rc EQUAL 0)
      message(FATAL_ERROR "MIMIC_EXTRA_PYTHONS: cannot run ${python}")
    endif()
    list(GET python_info 0 python_include)
    list(GET python_info 1 python_suffix)
    string(MAKE_C_IDENTIFIER "${python_suffix}" python_tag)
    add_library(_mimic_native${python_tag} MODULE ${MIMIC_BINDING_SOURCES})
    target_include_directories(_mimic_native${python_tag} PRIVATE ${python_include})
    target_link_libraries(_mimic_native${python_tag} PRIVATE mimic_core mimic_warnings pybind11::headers)
    set_target_properties(_mimic_native${python_tag} PROPERTIES PREFIX "" OUTPUT_NAME _mimic_native
      SUFFIX "${python_suffix}" CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON
      LIBRARY_OUTPUT_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/addon)
    add_dependencies(python_modules _mimic_native${python_tag})
  endforeach()
endif()

if(MIMIC_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  include(GoogleTest)
  add_library(mimic_test_support STATIC tests/support/mapping_fixtures.cc tests/support/synthetic_motion.cc
              tests/support/glance_scenes.cc)
  target_link_libraries(mimic_test_support PUBLIC mimic_core GTest::gtest PRIVATE mimic_warnings)
  target_include_directories(mimic_test_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/tests)
  target_compile_definitions(mimic_test_support PUBLIC
    MIMIC_SHARED_DATA="${MIMIC_SHARED_DATA_DIR}"
    MIMIC_SOURCE_DIR="${CMAKE_CURRENT_SOURCE_DIR}")
  # One executable per area: tests/<area>_test.cc, one per header of the core.
  set(MIMIC_TESTS
    bvh_test kinematics_test rotation_test
    signal_test zero_crossings_test tags_test constraints_test gaze_test gaze_glances_test abstraction_test
    bone_map_test rig_presets_test transfer_test anthropometry_test ik_test interpolate_test constraint_goals_test
    goal_plan_test
    root_goals_test foot_contacts_test bounded_steps_test foot_plant_test body_holds_test limb_solve_test gaze_solve_test clearance_test
    surface_goals_test
    retarget_report_test retarget_test
    curves_test control_rig_test parallel_test)
  foreach(name ${MIMIC_TESTS})
    add_executable(${name} tests/${name}.cc)
    target_link_libraries(${name} PRIVATE mimic_core mimic_test_support GTest::gtest_main mimic_warnings)
    # Test-only: the retarget stages' private headers.
    target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/native/src/retarget)
    gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES LABELS cpp)
  endforeach()

  if(MIMIC_BUILD_PYTHON)
    # Python tests of the bindings (plain python3, no bpy) and the in-Blender tests.
    add_test(NAME python_bindings
      COMMAND ${Python3_EXECUTABLE} -m pytest -q ${CMAKE_CURRENT_SOURCE_DIR}/tests/python)
    set_tests_properties(python_bindings PROPERTIES LABELS python)
    # The in-Blender tests and the package test in every supported Blender, the real clicks in
    # the one with a window (Debian's binary).
    file(STRINGS ${CMAKE_CURRENT_SOURCE_DIR}/tools/blender_versions.tsv version_rows REGEX "^[^#]")
    foreach(row ${version_rows})
      string(REPLACE "\t" ";" fields "${row}")
      list(GET fields 0 version)
      list(GET fields 1 kind)
      add_test(NAME blender_tests_${version}
        COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/blender_tests/run.sh ${version})
      set_tests_properties(blender_tests_${version} PROPERTIES LABELS blender TIMEOUT 2400)
      add_test(NAME package_${version} COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/tools/package_test.sh ${version})
      set_tests_properties(package_${version} PROPERTIES LABELS blender TIMEOUT 300)
      if(kind STREQUAL "debian")
        # Blender's real window under Xvfb, driven by xdotool (issues 19, 30): the walkthrough, then an FBX
        # and glTF scene, one Blender each (629-672 s on two shared cores); screenshots in the build dir.
        add_test(NAME blender_real_clicks
          COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/blender_tests/gui/real_clicks.py
                  --blender ${version} --out ${CMAKE_BINARY_DIR}/real_clicks)
        set_tests_properties(blender_real_clicks PROPERTIES LABELS blender TIMEOUT 1500 RUN_SERIAL TRUE)
      endif()
    endforeach()
  endif()
endif()

if(MIMIC_BUILD_BENCHMARKS)
  find_package(benchmark QUIET)
  if(benchmark_FOUND)
    foreach(name bvh_bench abstraction_bench mapping_bench stages_bench)
      add_executable(${name} native/bench/${name}.cc)
      target_link_libraries(${name} PRIVATE mimic_core benchmark::benchmark_main mimic_warnings)
      target_compile_definitions(${name} PRIVATE MIMIC_SHARED_DATA="${MIMIC_SHARED_DATA_DIR}")
    endforeach()
  endif()
endif()

if(MIMIC_FUZZ)
  # libFuzzer + ASan + UBSan; run by tools/fuzz.sh with a bounded time.
  add_executable(bvh_fuzz tests/fuzz/bvh_fuzz.cc)
  target_link_libraries(bvh_fuzz PRIVATE mimic_core mimic_warnings)
  target_compile_options(bvh_fuzz PRIVATE -fsanitize=fuzzer,address,undefined)
  target_link_options(bvh_fuzz PRIVATE -fsanitize=fuzzer,address,undefined)
endif()
