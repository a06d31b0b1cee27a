# libFuzzer targets for every file the toolkit reads (clang only; see scripts/fuzz).
# The libraries they link are built with -fsanitize=fuzzer-no-link (the top-level
# CMakeLists.txt) so that the fuzzer sees their coverage.
function(ampc_add_fuzzer name)
  cmake_parse_arguments(ARG "" "" "DEPS" ${ARGN})
  add_executable(${name} ${name}.cc)
  target_link_libraries(${name} PRIVATE ${ARG_DEPS})
  target_compile_options(${name} PRIVATE -fsanitize=fuzzer)
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
  ampc_target_warnings(${name})
endfunction()

ampc_add_fuzzer(study_config_fuzzer DEPS ampc::studies)
ampc_add_fuzzer(plant_parameters_fuzzer DEPS ampc::models)
ampc_add_fuzzer(lpv_file_fuzzer DEPS ampc::core)
ampc_add_fuzzer(log_csv_fuzzer DEPS ampc::identification)
ampc_add_fuzzer(qp_mat_fuzzer DEPS ampc::solvers)
add_custom_target(ampc_fuzzers DEPENDS study_config_fuzzer plant_parameters_fuzzer
  lpv_file_fuzzer log_csv_fuzzer qp_mat_fuzzer)
