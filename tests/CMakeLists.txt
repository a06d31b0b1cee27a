include(GoogleTest)

# ampc_add_test_suite(NAME SOURCES ... DEPS ...): one GoogleTest program per module.
function(ampc_add_test_suite name)
  cmake_parse_arguments(ARG "" "" "SOURCES;DEPS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_DEPS} GTest::gtest GTest::gmock GTest::gtest_main)
  target_compile_definitions(${name} PRIVATE
    AMPC_TEST_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}"
    AMPC_SHARED_DIR="${PROJECT_SOURCE_DIR}/../shared")
  ampc_target_warnings(${name})
  gtest_discover_tests(${name} DISCOVERY_MODE PRE_TEST DISCOVERY_TIMEOUT 60)
endfunction()

ampc_add_test_suite(ampc_solvers_tests
  SOURCES
    solvers/qp_problem_test.cc
  DEPS ampc::solvers)

ampc_add_test_suite(ampc_core_tests
  SOURCES
    core/state_space_test.cc
    core/lpv_model_test.cc
    core/linearize_test.cc
  DEPS ampc::core)

ampc_add_test_suite(ampc_studies_tests
  SOURCES
    studies/cli_test.cc
  DEPS ampc::studies)
target_compile_definitions(ampc_studies_tests PRIVATE AMPC_EXE="$<TARGET_FILE:ampc>")
add_dependencies(ampc_studies_tests ampc)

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
endif()
