include(GoogleTest)


# ampc_add_test_suite(MODULE DEPS ...): one GoogleTest program per module, ampc_MODULE_tests,
# from every tests/MODULE/**/*_test.cc (the folders mirror the module's); the helpers they
# share sit in tests/support/, included as "support/NAME.h".
function(ampc_add_test_suite module)
  cmake_parse_arguments(ARG "" "" "DEPS" ${ARGN})
  set(name ampc_${module}_tests)
  file(GLOB_RECURSE sources CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/${module}/*_test.cc")
  if(NOT sources)
    return()
  endif()
  add_executable(${name} ${sources})
  target_link_libraries(${name} PRIVATE ${ARG_DEPS} GTest::gtest GTest::gmock GTest::gtest_main)
  target_include_directories(${name} PRIVATE "${CMAKE_CURRENT_SOURCE_DIR}")
  target_compile_definitions(${name} PRIVATE
    AMPC_TEST_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}"
    AMPC_DATA_DIR="${PROJECT_SOURCE_DIR}/data")
  ampc_target_warnings(${name})
  ampc_target_unity(${name})
  gtest_discover_tests(${name} DISCOVERY_MODE PRE_TEST DISCOVERY_TIMEOUT 60)
endfunction()

ampc_add_test_suite(common
  DEPS ampc::common yaml-cpp)

ampc_add_test_suite(solvers
  DEPS ampc::solvers)
# qp_mat_scipy_test.cc writes its files with scipy (python3-scipy, scripts/bootstrap);
# Debian's interpreter carries it, one on PATH may not.
if(EXISTS /usr/bin/python3)
  set(ampc_test_python /usr/bin/python3)
else()
  find_program(ampc_test_python python3 REQUIRED)
endif()
target_compile_definitions(ampc_solvers_tests PRIVATE AMPC_TEST_PYTHON="${ampc_test_python}")

ampc_add_test_suite(core
  DEPS ampc::core)
# It interposes malloc: on its own, so that the other tests' code is not compiled (and
# warned about by GCC's -Wuse-after-free) beside the interposed allocator.
set_source_files_properties(core/mpc/mpc_alloc_test.cc PROPERTIES
  SKIP_UNITY_BUILD_INCLUSION ON)

ampc_add_test_suite(models
  DEPS ampc::models)
# The plant-table tests compile on their own, so that the models batches stay as they
# were (GCC's -Wmaybe-uninitialized misfires on serial_chain.h when the chain tests
# share a batch).
file(GLOB_RECURSE ampc_plant_tests CONFIGURE_DEPENDS
  "${CMAKE_CURRENT_SOURCE_DIR}/models/plants/*_test.cc")
set_source_files_properties(${ampc_plant_tests} PROPERTIES SKIP_UNITY_BUILD_INCLUSION ON)

ampc_add_test_suite(identification
  DEPS ampc::identification yaml-cpp)
# It uses ampc::Plant (the plant table), which lpv_identification_test.cc's helper
# function Plant would hide in one unity file.
set_source_files_properties(identification/quadruple_tank_identify_test.cc PROPERTIES
  SKIP_UNITY_BUILD_INCLUSION ON)

ampc_add_test_suite(studies
  DEPS ampc::studies yaml-cpp)
target_compile_definitions(ampc_studies_tests PRIVATE AMPC_EXE="$<TARGET_FILE:ampc>")
set_source_files_properties(studies/cli/identify_plant_cli_test.cc PROPERTIES
  SKIP_UNITY_BUILD_INCLUSION ON)
add_dependencies(ampc_studies_tests ampc)

# The C export (codegen/, studies/export/, the `exported` controller) end to end, in a
# program of its own so that it builds without the studies suite.
ampc_add_test_suite(codegen
  DEPS ampc::studies)
target_compile_definitions(ampc_codegen_tests PRIVATE AMPC_EXE="$<TARGET_FILE:ampc>")
add_dependencies(ampc_codegen_tests ampc)
# The exports on the ARM targets (sizes, symbols) and under qemu-aarch64 (scripts/bootstrap
# installs the toolchains; skipped without them).
add_test(NAME export_targets
         COMMAND "${PROJECT_SOURCE_DIR}/scripts/export-targets" --ampc $<TARGET_FILE:ampc>)
set_tests_properties(export_targets PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 300)

if(AMPC_TEST_DOWNSTREAM)
  # Installs this build into a scratch prefix and builds tests/downstream against it with
  # nothing but find_package(ampc): the package works and every public header compiles
  # on its own.
  add_test(NAME downstream_find_package
    COMMAND ${CMAKE_COMMAND}
      -DAMPC_BINARY_DIR=${PROJECT_BINARY_DIR}
      -DDOWNSTREAM_SOURCE_DIR=${CMAKE_CURRENT_SOURCE_DIR}/downstream
      -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/downstream_work
      -DGENERATOR=${CMAKE_GENERATOR}
      -P ${CMAKE_CURRENT_SOURCE_DIR}/downstream/run_downstream.cmake)
  set_tests_properties(downstream_find_package PROPERTIES TIMEOUT 900 LABELS install)

  # Installs this build, moves the prefix to another path and runs its `ampc study paper`
  # with figures: the installed command draws them from the prefix, not from this source
  # tree (which no installed program or library names).
  add_test(NAME relocated_install_study
    COMMAND ${CMAKE_COMMAND}
      -DAMPC_BINARY_DIR=${PROJECT_BINARY_DIR}
      -DSOURCE_DIR=${PROJECT_SOURCE_DIR}
      -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/relocated_work
      -P ${CMAKE_CURRENT_SOURCE_DIR}/install/relocated_study.cmake)
  set_tests_properties(relocated_install_study PROPERTIES TIMEOUT 600 LABELS install)
endif()
target_compile_definitions(ampc_studies_tests PRIVATE AMPC_SOURCE_DIR_FOR_TESTS="${PROJECT_SOURCE_DIR}")

# Every bad input of scripts/bad-inputs (each file kind, each subcommand, unwritable
# outputs): exit 2, one line on standard error, nothing left behind.
add_test(NAME bad_inputs
  COMMAND ${PROJECT_SOURCE_DIR}/scripts/bad-inputs $<TARGET_FILE:ampc>)
set_tests_properties(bad_inputs PROPERTIES TIMEOUT 600 LABELS cli)

# Every file option of every command given a FIFO, /dev/zero, a device node, a socket or a
# folder (scripts/special-files): refused at once, nothing left, nothing replaced.
add_test(NAME special_files
  COMMAND ${PROJECT_SOURCE_DIR}/scripts/special-files $<TARGET_FILE:ampc>)
set_tests_properties(special_files PROPERTIES TIMEOUT 120 LABELS cli)

# The exported adaptive MPC's C runtime (codegen/runtime/ampc_mpc.c, ampc_qp_dense.c),
# compiled as strict C99 for the sizes of a test configuration header: ampc_lqg's
# (tests/codegen/paper) in double and with AMPC_REAL=float, mpc_lqg's
# (tests/codegen/paper_fixed) in double, and a MIMO problem's (tests/codegen/mimo).
# ampc_codegen_tests holds every *_test.cc of tests/codegen (ampc_lqg, double); the float
# and the fixed-model builds run the MPC comparison (mpc_runtime_test.cc) again.
enable_language(C)
function(ampc_add_mpc_runtime name config)
  add_library(${name} STATIC
    "${PROJECT_SOURCE_DIR}/codegen/runtime/ampc_mpc.c"
    "${PROJECT_SOURCE_DIR}/codegen/runtime/ampc_qp_dense.c")
  target_include_directories(${name} PUBLIC
    "${PROJECT_SOURCE_DIR}/codegen/runtime" "${CMAKE_CURRENT_SOURCE_DIR}/codegen/${config}")
  set_target_properties(${name} PROPERTIES
    C_STANDARD 99 C_STANDARD_REQUIRED ON C_EXTENSIONS OFF)
  target_compile_options(${name} PRIVATE -Wall -Wextra -Werror -pedantic)
  target_link_libraries(${name} PUBLIC m)
endfunction()
function(ampc_add_mpc_runtime_test name runtime source)
  add_executable(${name} ${source})
  target_link_libraries(${name} PRIVATE
    ampc::studies ${runtime} ${CMAKE_DL_LIBS} GTest::gtest GTest::gtest_main)
  target_include_directories(${name} PRIVATE "${CMAKE_CURRENT_SOURCE_DIR}")
  target_compile_definitions(${name} PRIVATE AMPC_TEST_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}")
  ampc_target_warnings(${name})
  gtest_discover_tests(${name} DISCOVERY_MODE PRE_TEST DISCOVERY_TIMEOUT 60
    TEST_PREFIX "${name}.")
endfunction()
ampc_add_mpc_runtime(ampc_mpc_runtime_double paper)
ampc_add_mpc_runtime(ampc_mpc_runtime_float paper)
target_compile_definitions(ampc_mpc_runtime_float PUBLIC AMPC_REAL=float AMPC_RUNTIME_FLOAT=1)
ampc_add_mpc_runtime(ampc_mpc_runtime_fixed paper_fixed)
ampc_add_mpc_runtime(ampc_mpc_runtime_mimo mimo)

# The codegen suite may be declared above already (the export's tests): then the
# runtime's tests, in the same folder, join it with what they link.
if(NOT TARGET ampc_codegen_tests)
  ampc_add_test_suite(codegen DEPS ampc::studies)
endif()
target_link_libraries(ampc_codegen_tests PRIVATE
  yaml-cpp ampc_mpc_runtime_double ${CMAKE_DL_LIBS})
ampc_add_mpc_runtime_test(ampc_codegen_float_tests ampc_mpc_runtime_float
  codegen/mpc_runtime_test.cc)
ampc_add_mpc_runtime_test(ampc_codegen_fixed_tests ampc_mpc_runtime_fixed
  codegen/mpc_runtime_test.cc)
# Two inputs, two outputs, Δu bounds, move blocks, per-stage weights, kPerOutput slacks:
# the problem features the cascades leave unused (not a *_test.cc: its own sizes).
ampc_add_mpc_runtime_test(ampc_codegen_mimo_tests ampc_mpc_runtime_mimo
  codegen/mimo/mimo_runtime_check.cc)
