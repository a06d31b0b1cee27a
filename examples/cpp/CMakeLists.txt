# The C++ examples of docs/ (built with the tests, each run as a CTest test).
foreach(example custom_controller custom_qp_backend own_plant)
  add_executable(${example} ${example}.cc)
  target_link_libraries(${example} PRIVATE ampc::studies)
  ampc_target_warnings(${example})
  add_test(NAME example_${example} COMMAND ${example})
  set_tests_properties(example_${example} PROPERTIES TIMEOUT 300 LABELS examples)
endforeach()
