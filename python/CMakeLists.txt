# The Python module `ampc` (pybind11): built when pybind11 (Debian pybind11-dev) and a
# Python 3 interpreter with its development files are found, skipped (saying so)
# otherwise. The build tree's package is build/PRESET/python/ampc: use it with
#   PYTHONPATH=build/release/python /usr/bin/python3 -c "import ampc; print(ampc.solvers())"
# `cmake --install` puts it into the interpreter's site-packages layout under the prefix
# (AMPC_PYTHON_INSTALL_DIR, by default lib/python3.X/site-packages).

if(AMPC_SANITIZE OR NOT BUILD_SHARED_LIBS)
  # An ASan-instrumented extension does not load into an uninstrumented interpreter, and
  # the static libraries are not position independent.
  message(STATUS "ampc: no Python module with AMPC_SANITIZE or static libraries")
  return()
endif()

# Debian's interpreter carries python3-numpy, -scipy, -pytest and -matplotlib; another one
# on PATH (pyenv, a virtualenv) may not, so /usr/bin/python3 is preferred when present.
# Pass -DPython_EXECUTABLE=... to choose another.
if(NOT DEFINED Python_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(Python_EXECUTABLE /usr/bin/python3 CACHE FILEPATH "The Python the ampc module is built for")
endif()
find_package(Python 3.8 QUIET COMPONENTS Interpreter Development.Module)
if(NOT Python_FOUND)
  message(STATUS "ampc: Python 3 development files not found (Debian: python3-dev): no Python module")
  return()
endif()
find_package(pybind11 CONFIG QUIET)
if(NOT pybind11_FOUND)
  message(STATUS "ampc: pybind11 not found (Debian: pybind11-dev): no Python module")
  return()
endif()
message(STATUS "ampc: Python module for ${Python_EXECUTABLE} (${Python_VERSION}), pybind11 ${pybind11_VERSION}")

set(AMPC_PYTHON_DIR "${CMAKE_CURRENT_BINARY_DIR}" CACHE INTERNAL "PYTHONPATH of the build tree's ampc package")
set(package_dir "${CMAKE_CURRENT_BINARY_DIR}/ampc")

pybind11_add_module(ampc_python MODULE
  bind_module.cc bind_qp.cc bind_core.cc bind_models.cc bind_studies.cc
  bind_systems.cc bind_export.cc python_systems.cc array_args.cc)
target_link_libraries(ampc_python PRIVATE ampc::studies ampc::identification)
set_target_properties(ampc_python PROPERTIES
  OUTPUT_NAME _ampc
  LIBRARY_OUTPUT_DIRECTORY "${package_dir}")
ampc_target_warnings(ampc_python)

# The pure-Python part of the package, copied beside the extension.
set(package_sources __init__.py)
foreach(f ${package_sources})
  configure_file(ampc/${f} "${package_dir}/${f}" COPYONLY)
endforeach()

execute_process(
  COMMAND "${Python_EXECUTABLE}" -c
    "import sysconfig; print(sysconfig.get_path('platlib', 'posix_prefix', vars={'base': '', 'platbase': ''}).lstrip('/'))"
  OUTPUT_VARIABLE _ampc_site OUTPUT_STRIP_TRAILING_WHITESPACE)
set(AMPC_PYTHON_INSTALL_DIR "${_ampc_site}" CACHE STRING
  "Where cmake --install puts the ampc Python package, relative to the prefix")
file(RELATIVE_PATH _ampc_rpath "/prefix/${AMPC_PYTHON_INSTALL_DIR}/ampc" "/prefix/${CMAKE_INSTALL_LIBDIR}")
set_target_properties(ampc_python PROPERTIES INSTALL_RPATH "$ORIGIN/${_ampc_rpath}")
install(TARGETS ampc_python LIBRARY DESTINATION "${AMPC_PYTHON_INSTALL_DIR}/ampc")
install(FILES ampc/__init__.py DESTINATION "${AMPC_PYTHON_INSTALL_DIR}/ampc")

if(AMPC_BUILD_TESTS)
  # The pytest suite, the Python examples and the installed package, with Debian's
  # interpreter; they need the `ampc` command beside the module (the CLI comparisons).
  set(_ampc_py_env
    "PYTHONPATH=${CMAKE_CURRENT_BINARY_DIR}"
    "AMPC_EXE=$<TARGET_FILE:ampc>"
    "AMPC_SOURCE_DIR=${PROJECT_SOURCE_DIR}"
    "MPLBACKEND=Agg")
  add_test(NAME python_pytest
    COMMAND "${Python_EXECUTABLE}" -m pytest -q -p no:cacheprovider
            "${CMAKE_CURRENT_SOURCE_DIR}/tests"
    WORKING_DIRECTORY "${CMAKE_CURRENT_BINARY_DIR}")
  set_tests_properties(python_pytest PROPERTIES
    ENVIRONMENT "${_ampc_py_env}" TIMEOUT 900 LABELS python)
  add_dependencies(ampc_python ampc)
endif()

if(AMPC_BUILD_TESTS)
  # examples/python/: each script run as the docs show it, in a scratch folder.
  set(_ampc_examples "${PROJECT_SOURCE_DIR}/examples/python")
  set(_ampc_example_dir "${CMAKE_CURRENT_BINARY_DIR}/examples_work")
  file(MAKE_DIRECTORY "${_ampc_example_dir}")
  add_test(NAME python_example_compare_qp_backends
    COMMAND "${Python_EXECUTABLE}" "${_ampc_examples}/compare_qp_backends.py")
  add_test(NAME python_example_compare_qp_backends_random
    COMMAND "${Python_EXECUTABLE}" "${_ampc_examples}/compare_qp_backends.py" --random 200)
  add_test(NAME python_example_paper_study
    COMMAND "${Python_EXECUTABLE}" "${_ampc_examples}/paper_study.py" --duration 30
            --out "${_ampc_example_dir}/paper_study.png")
  add_test(NAME python_example_identify_from_log
    COMMAND "${Python_EXECUTABLE}" "${_ampc_examples}/identify_from_log.py"
            --out "${_ampc_example_dir}/identified_lpv.yaml")
  add_test(NAME python_example_bring_your_own_plant
    COMMAND "${Python_EXECUTABLE}" "${_ampc_examples}/bring_your_own_plant.py")
  add_test(NAME python_example_bring_your_own_controller
    COMMAND "${Python_EXECUTABLE}" "${_ampc_examples}/bring_your_own_controller.py")
  add_test(NAME python_bench_mpc_loop_runs
    COMMAND "${Python_EXECUTABLE}" "${PROJECT_SOURCE_DIR}/bench/mpc_loop.py" --repeat 1)
  set_tests_properties(python_example_compare_qp_backends
    python_example_compare_qp_backends_random python_example_paper_study
    python_example_identify_from_log python_example_bring_your_own_plant
    python_example_bring_your_own_controller python_bench_mpc_loop_runs PROPERTIES
    ENVIRONMENT "${_ampc_py_env}" WORKING_DIRECTORY "${_ampc_example_dir}" TIMEOUT 600
    LABELS python)

  # The installed package: cmake --install into a scratch prefix, then import it from
  # there alone (the documented PYTHONPATH of an installed tree).
  set(_ampc_py_prefix "${CMAKE_CURRENT_BINARY_DIR}/install_check")
  add_test(NAME python_installed_package
    COMMAND ${CMAKE_COMMAND} -E env --unset=PYTHONPATH
      ${CMAKE_COMMAND} -DBINARY_DIR=${PROJECT_BINARY_DIR} -DPREFIX=${_ampc_py_prefix}
        -DPYTHON=${Python_EXECUTABLE} -DSITE=${AMPC_PYTHON_INSTALL_DIR}
        -P "${CMAKE_CURRENT_SOURCE_DIR}/check_install.cmake")
  set_tests_properties(python_installed_package PROPERTIES TIMEOUT 300 LABELS "python;install")
endif()
