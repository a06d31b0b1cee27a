cmake_minimum_required(VERSION 3.25)
project(ampc VERSION 0.1.0 DESCRIPTION "Adaptive MPC research toolkit" LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(BUILD_SHARED_LIBS "Build the ampc libraries as shared libraries" ON)
option(AMPC_BUILD_TESTS "Build the unit tests" ON)
option(AMPC_BUILD_BENCHMARKS "Build the Google Benchmark programs in bench/" ON)
option(AMPC_WERROR "Treat compiler warnings as errors" OFF)
option(AMPC_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(AMPC_UNITY_BUILD "Compile each library and test program in batches of sources (faster full builds)" ON)
set(AMPC_UNITY_BATCH_SIZE 8 CACHE STRING "Sources per batch when AMPC_UNITY_BUILD is ON")
option(AMPC_BUILD_FUZZERS "Build the libFuzzer targets in fuzz/ (clang only; the libraries get coverage instrumentation)" OFF)
option(AMPC_BUILD_PYTHON "Build the Python module ampc when pybind11 and Python are found" ON)
option(AMPC_TEST_DOWNSTREAM "Add a test that installs ampc and builds tests/downstream against it" ON)

list(APPEND CMAKE_MODULE_PATH "${CMAKE_CURRENT_SOURCE_DIR}/cmake")
include(GNUInstallDirs)
include(AmpcDependencies)
include(AmpcModule)

set(CMAKE_INSTALL_RPATH "$ORIGIN/../${CMAKE_INSTALL_LIBDIR}")
set(CMAKE_INSTALL_RPATH_USE_LINK_PATH ON)

if(AMPC_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
  # Eigen picks its heap allocator by __SANITIZE_ADDRESS__: instrumented code pads and
  # offsets each block (handmade_aligned_malloc), uninstrumented code takes malloc's
  # pointer as it is. Debian's Ceres is a prebuilt static library linked into
  # ampc_identification, and the linker keeps one copy of each Eigen template both
  # instantiate: a block allocated by our (instrumented) copy was freed by Ceres's
  # (BDCSVD in ceres::Covariance), which ASan reports as a free of a pointer malloc never
  # returned. Both sides on malloc's pointer, as in every non-sanitized build; Eigen
  # asserts (this preset keeps assertions) if malloc returned a block under 16-aligned.
  add_compile_definitions(EIGEN_MALLOC_ALREADY_ALIGNED=1)
endif()

if(AMPC_BUILD_FUZZERS)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "AMPC_BUILD_FUZZERS needs clang (libFuzzer); use the fuzz preset")
  endif()
  add_compile_options(-fsanitize=fuzzer-no-link)
endif()

# Public headers are included as <ampc/MODULE/file.h>; in the build tree this folder of
# links makes that spelling work without moving the sources.
set(AMPC_BUILD_INCLUDE_DIR "${CMAKE_CURRENT_BINARY_DIR}/include")
file(MAKE_DIRECTORY "${AMPC_BUILD_INCLUDE_DIR}/ampc")
foreach(module common solvers core models identification codegen studies)
  if(NOT EXISTS "${AMPC_BUILD_INCLUDE_DIR}/ampc/${module}")
    file(CREATE_LINK "${CMAKE_CURRENT_SOURCE_DIR}/${module}"
         "${AMPC_BUILD_INCLUDE_DIR}/ampc/${module}" SYMBOLIC)
  endif()
endforeach()
configure_file(cmake/version.h.in "${AMPC_BUILD_INCLUDE_DIR}/ampc/version.h" @ONLY)
install(FILES "${AMPC_BUILD_INCLUDE_DIR}/ampc/version.h" DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/ampc)

add_subdirectory(common)
add_subdirectory(solvers)
add_subdirectory(core)
add_subdirectory(models)
add_subdirectory(identification)
add_subdirectory(codegen)
add_subdirectory(studies)

if(AMPC_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
  add_subdirectory(examples/cpp)
endif()
if(AMPC_BUILD_PYTHON)
  add_subdirectory(python)  # after tests/: it adds the pytest suite to CTest
endif()
add_subdirectory(docs)  # the guide's examples and the Doxygen reference, as tests
if(AMPC_BUILD_BENCHMARKS)
  add_subdirectory(bench)
endif()
if(AMPC_BUILD_FUZZERS)
  add_subdirectory(fuzz)
endif()

# --- The CMake package: find_package(ampc) gives ampc::core, ampc::solvers, ... ---
include(CMakePackageConfigHelpers)
set(AMPC_CMAKE_DIR ${CMAKE_INSTALL_LIBDIR}/cmake/ampc)
install(EXPORT ampcTargets NAMESPACE ampc:: DESTINATION ${AMPC_CMAKE_DIR})
configure_package_config_file(cmake/ampcConfig.cmake.in
  "${CMAKE_CURRENT_BINARY_DIR}/ampcConfig.cmake" INSTALL_DESTINATION ${AMPC_CMAKE_DIR})
write_basic_package_version_file("${CMAKE_CURRENT_BINARY_DIR}/ampcConfigVersion.cmake"
  COMPATIBILITY SameMinorVersion)
install(FILES "${CMAKE_CURRENT_BINARY_DIR}/ampcConfig.cmake"
              "${CMAKE_CURRENT_BINARY_DIR}/ampcConfigVersion.cmake"
        DESTINATION ${AMPC_CMAKE_DIR})
