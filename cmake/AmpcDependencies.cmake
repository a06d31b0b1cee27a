# Finds every third-party library ampc uses, all from Debian 12. A missing one stops the
# configuration with a single line naming the Debian package that provides it.
find_package(PkgConfig QUIET)

macro(ampc_require found what package)
  if(NOT ${found})
    message(FATAL_ERROR "ampc: ${what} not found; install the Debian package '${package}' (or run scripts/bootstrap)")
  endif()
endmacro()

find_package(Eigen3 3.4 QUIET NO_MODULE)
ampc_require(Eigen3_FOUND "Eigen 3.4" libeigen3-dev)

find_package(Threads REQUIRED)

# SuiteSparse 5.x on Debian ships no CMake package: find the pieces by hand.
find_path(SUITESPARSE_INCLUDE_DIR NAMES cholmod.h ldl.h amd.h PATH_SUFFIXES suitesparse)
foreach(lib cholmod ldl amd suitesparseconfig)
  string(TOUPPER ${lib} LIB)
  find_library(SUITESPARSE_${LIB}_LIBRARY NAMES ${lib})
  if(SUITESPARSE_INCLUDE_DIR AND SUITESPARSE_${LIB}_LIBRARY)
    set(_ampc_ss_${lib} TRUE)
  else()
    set(_ampc_ss_${lib} FALSE)
  endif()
  ampc_require(_ampc_ss_${lib} "SuiteSparse (${lib})" libsuitesparse-dev)
  if(NOT TARGET SuiteSparse::${lib})
    add_library(SuiteSparse::${lib} UNKNOWN IMPORTED)
    set_target_properties(SuiteSparse::${lib} PROPERTIES
      IMPORTED_LOCATION "${SUITESPARSE_${LIB}_LIBRARY}"
      INTERFACE_INCLUDE_DIRECTORIES "${SUITESPARSE_INCLUDE_DIR}")
  endif()
endforeach()

set(_ampc_pkgconfig_found ${PKG_CONFIG_FOUND})
ampc_require(_ampc_pkgconfig_found "pkg-config" pkg-config)
pkg_check_modules(IPOPT QUIET IMPORTED_TARGET ipopt)
ampc_require(IPOPT_FOUND "Ipopt" coinor-libipopt-dev)
pkg_check_modules(MATIO QUIET IMPORTED_TARGET matio)
ampc_require(MATIO_FOUND "libmatio" libmatio-dev)
find_package(ZLIB QUIET)  # the .mat reader inflates compressed headers to check them
ampc_require(ZLIB_FOUND "zlib" zlib1g-dev)

find_package(NLopt QUIET)
ampc_require(NLopt_FOUND "NLopt" libnlopt-cxx-dev)
find_package(TBB QUIET)
ampc_require(TBB_FOUND "oneTBB" libtbb-dev)
find_package(Ceres QUIET)
ampc_require(Ceres_FOUND "Ceres Solver" libceres-dev)
find_package(yaml-cpp QUIET)
ampc_require(yaml-cpp_FOUND "yaml-cpp" libyaml-cpp-dev)
find_package(nlohmann_json 3 QUIET)
ampc_require(nlohmann_json_FOUND "nlohmann-json" nlohmann-json3-dev)
find_package(CLI11 QUIET)
ampc_require(CLI11_FOUND "CLI11" libcli11-dev)

if(AMPC_BUILD_TESTS)
  find_package(GTest QUIET)
  ampc_require(GTest_FOUND "GoogleTest" "libgtest-dev libgmock-dev")
endif()
if(AMPC_BUILD_BENCHMARKS)
  find_package(benchmark QUIET)
  ampc_require(benchmark_FOUND "Google Benchmark" libbenchmark-dev)
endif()

# MPI is optional: with it, `ampc sweep` (and autotune) distribute their runs over MPI
# ranks; without it they run on threads and say that --mpi is unavailable.
option(AMPC_WITH_MPI "Build the MPI job distribution when MPI is found" ON)
if(AMPC_WITH_MPI)
  set(MPI_CXX_SKIP_MPICXX ON)
  find_package(MPI QUIET COMPONENTS CXX)
  if(NOT MPI_CXX_FOUND)
    message(STATUS "MPI not found (Debian: libopenmpi-dev openmpi-bin): sweeps run on threads only")
  endif()
endif()
