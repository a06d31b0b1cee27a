# The user guide's examples and the API reference, as tests.
if(NOT AMPC_BUILD_TESTS)
  return()
endif()

# Every runnable block of docs/*.md (scripts/run-doc-examples), with the build tree's
# `ampc` command and Python module.
if(TARGET ampc_python)
  add_test(NAME docs_examples
    COMMAND "${Python_EXECUTABLE}" "${PROJECT_SOURCE_DIR}/scripts/run-doc-examples"
            "${PROJECT_BINARY_DIR}" "${Python_EXECUTABLE}")
  set_tests_properties(docs_examples PROPERTIES TIMEOUT 1200 LABELS docs)
else()
  message(STATUS "ampc: docs_examples needs the Python module: not added")
endif()

# The API reference from the public headers (Doxyfile); any warning, an undocumented
# public declaration among them, fails it.
find_program(AMPC_DOXYGEN doxygen)
if(AMPC_DOXYGEN)
  add_test(NAME doxygen_api_reference
    COMMAND ${CMAKE_COMMAND} -E env "AMPC_DOXYGEN_OUT=${CMAKE_CURRENT_BINARY_DIR}/api"
            "${AMPC_DOXYGEN}" Doxyfile
    WORKING_DIRECTORY "${PROJECT_SOURCE_DIR}")
  set_tests_properties(doxygen_api_reference PROPERTIES TIMEOUT 300 LABELS docs)
else()
  message(STATUS "ampc: doxygen not found (Debian: doxygen): no API reference test")
endif()
