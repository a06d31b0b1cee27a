# Google Benchmark programs: every performance figure quoted in an issue comes from here.
function(ampc_add_benchmark name)
  cmake_parse_arguments(ARG "" "" "SOURCES;DEPS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_DEPS} benchmark::benchmark benchmark::benchmark_main)
  ampc_target_warnings(${name})
endfunction()

ampc_add_benchmark(bench_core SOURCES core_bench.cc DEPS ampc::core)
ampc_add_benchmark(bench_identification SOURCES identification_bench.cc DEPS ampc::identification)
