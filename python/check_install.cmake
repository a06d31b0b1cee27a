# Installs the build BINARY_DIR into PREFIX (cleared first) and imports the ampc module
# from PREFIX/SITE with PYTHON: the package works from the install tree alone.
file(REMOVE_RECURSE "${PREFIX}")
execute_process(COMMAND ${CMAKE_COMMAND} --install "${BINARY_DIR}" --prefix "${PREFIX}"
  OUTPUT_QUIET RESULT_VARIABLE rc)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "cmake --install failed (${rc})")
endif()
if(NOT EXISTS "${PREFIX}/${SITE}/ampc/__init__.py")
  message(FATAL_ERROR "the package is not at ${PREFIX}/${SITE}/ampc")
endif()
execute_process(
  COMMAND ${CMAKE_COMMAND} -E env "PYTHONPATH=${PREFIX}/${SITE}"
    "${PYTHON}" -c "import ampc, sys; print(ampc.__file__); s = ampc.solvers(); print(s); sys.exit(0 if s and ampc.__file__.startswith('${PREFIX}') else 1)"
  WORKING_DIRECTORY "${PREFIX}"  # not beside the build tree's package
  RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
message(STATUS "${out}${err}")
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "import ampc from ${PREFIX}/${SITE} failed")
endif()
