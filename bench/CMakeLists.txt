# Google Benchmark programs: every performance figure quoted in an issue comes from here.
function(ampc_add_benchmark name)
  cmake_parse_arguments(ARG "" "" "SOURCES;DEPS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_DEPS} benchmark::benchmark benchmark::benchmark_main)
  # The fixtures they share with the tests: "support/NAME.h" (tests/support/).
  target_include_directories(${name} PRIVATE "${PROJECT_SOURCE_DIR}/tests")
  ampc_target_warnings(${name})
endfunction()

ampc_add_benchmark(bench_core SOURCES core_bench.cc DEPS ampc::core)
ampc_add_benchmark(bench_models SOURCES models_bench.cc DEPS ampc::models)

ampc_add_benchmark(bench_active_set SOURCES active_set_bench.cc alloc_counter.cc
  DEPS ampc::solvers PkgConfig::MATIO nlohmann_json::nlohmann_json)
target_compile_definitions(bench_active_set PRIVATE
  AMPC_BENCH_DATA_DIR="${PROJECT_SOURCE_DIR}/data")

ampc_add_benchmark(bench_mpc SOURCES mpc_bench.cc DEPS ampc::core)
ampc_add_benchmark(bench_riccati SOURCES riccati_bench.cc DEPS ampc::core)
ampc_add_benchmark(bench_ipm_engines SOURCES ipm_engines_bench.cc alloc_counter.cc
  DEPS ampc::studies)

if(TARGET PkgConfig::MATIO AND TARGET nlohmann_json::nlohmann_json)
  # The admm backend over the benchmark .mat files (one solve per problem, a summary).
  add_executable(admm_suite admm_suite.cc)
  target_link_libraries(admm_suite PRIVATE ampc::solvers PkgConfig::MATIO
    nlohmann_json::nlohmann_json)
  ampc_target_warnings(admm_suite)
endif()

if(TARGET PkgConfig::MATIO)
  ampc_add_benchmark(bench_admm SOURCES admm_bench.cc DEPS ampc::solvers PkgConfig::MATIO)
  target_compile_definitions(bench_admm PRIVATE
    AMPC_BENCH_DATA_DIR="${PROJECT_SOURCE_DIR}/data")
endif()
ampc_add_benchmark(bench_identification SOURCES identification_bench.cc DEPS ampc::identification)
ampc_add_benchmark(bench_study SOURCES study_bench.cc DEPS ampc::studies)
ampc_add_benchmark(bench_autotune SOURCES autotune_bench.cc DEPS ampc::studies TBB::tbb)
ampc_add_benchmark(bench_sweep SOURCES sweep_bench.cc)
target_compile_definitions(bench_sweep PRIVATE AMPC_EXE="$<TARGET_FILE:ampc>")
add_dependencies(bench_sweep ampc)
# The C++ side of the Python bindings' overhead (bench/mpc_loop.py is the Python side).
ampc_add_benchmark(bench_mpc_loop SOURCES mpc_loop_bench.cc DEPS ampc::core)
# nmpc_lqg: per-step solve time of the converged NMPC (Ipopt) and its real-time iteration.
ampc_add_benchmark(bench_nmpc SOURCES nmpc_bench.cc DEPS ampc::studies)
# The generic controllers on the cart-pole: one ampc step (active_set, condensed) and one
# lqg step.
ampc_add_benchmark(bench_generic SOURCES generic_bench.cc DEPS ampc::studies)
# The exported C controllers (ampc export) beside the toolkit's: one step, mean, median, max.
ampc_add_benchmark(bench_export SOURCES export_bench.cc DEPS ampc::studies)
# nmpc_lqg's real-time iteration: the stage-wise QP on each backend (ipm's engines each,
# Riccati included) beside the sparse QP of the NLP's Jacobian, at N = 20 and 40.
ampc_add_benchmark(bench_nmpc_rti SOURCES nmpc_rti_bench.cc alloc_counter.cc
  DEPS ampc::studies)
