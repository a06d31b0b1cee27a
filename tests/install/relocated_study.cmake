# cmake -P script: installs ampc into WORK_DIR/prefix, moves the prefix to another path,
# and runs the moved `bin/ampc study paper` with figures on a short scenario. The figures
# must appear in the study's figures/ folder and be named by its report, and no installed
# program or library may hold SOURCE_DIR: the moved ampc uses its own scripts.
file(REMOVE_RECURSE "${WORK_DIR}")
set(prefix "${WORK_DIR}/prefix")
set(moved "${WORK_DIR}/moved/elsewhere")
execute_process(COMMAND ${CMAKE_COMMAND} --install "${AMPC_BINARY_DIR}" --prefix "${prefix}"
  RESULT_VARIABLE rc OUTPUT_QUIET)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "cmake --install failed (${rc})")
endif()
file(MAKE_DIRECTORY "${WORK_DIR}/moved")
file(RENAME "${prefix}" "${moved}")
if(EXISTS "${prefix}")
  message(FATAL_ERROR "${prefix} still exists after the move")
endif()

# No installed program or library names the source tree.
set(source_regex "${SOURCE_DIR}")
foreach(c "\\" "." "+" "*" "?" "^" "$" "|" "(" ")" "[" "]")
  string(REPLACE "${c}" "\\${c}" source_regex "${source_regex}")
endforeach()
file(GLOB_RECURSE binaries LIST_DIRECTORIES false "${moved}/bin/*" "${moved}/lib/*.so*")
list(LENGTH binaries count)
if(count LESS 2)
  message(FATAL_ERROR "expected the ampc program and its libraries under ${moved}, found: ${binaries}")
endif()
foreach(f IN LISTS binaries)
  file(STRINGS "${f}" hits REGEX "${source_regex}")
  if(hits)
    list(GET hits 0 first)
    message(FATAL_ERROR "${f} holds the source path ${SOURCE_DIR}: ${first}")
  endif()
endforeach()

set(config "${WORK_DIR}/short.yaml")
file(WRITE "${config}" "scenario: {duration: 5}\n")
set(out "${WORK_DIR}/study")
execute_process(
  COMMAND "${moved}/bin/ampc" study paper --quiet --controllers pid_pid --config "${config}"
          --out "${out}"
  WORKING_DIRECTORY "${WORK_DIR}"
  RESULT_VARIABLE rc OUTPUT_VARIABLE stdout ERROR_VARIABLE stderr)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "the moved ampc study paper failed (${rc}):\n${stdout}\n${stderr}")
endif()
file(GLOB figures RELATIVE "${out}" "${out}/figures/*.png")
if(NOT figures)
  message(FATAL_ERROR "the moved ampc drew no figures in ${out}/figures:\n${stdout}\n${stderr}")
endif()
file(READ "${out}/report.md" report)
foreach(f IN LISTS figures)
  string(FIND "${report}" "${f}" at)
  if(at EQUAL -1)
    message(FATAL_ERROR "report.md does not name the figure ${f}")
  endif()
endforeach()
list(LENGTH figures n)
message(STATUS "moved prefix ${moved}: ${n} figures, all named in report.md")
