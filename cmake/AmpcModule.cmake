# ampc_add_module(NAME [PUBLIC_DEPS ...] [PRIVATE_DEPS ...] [EXCLUDE file.cc ...]
#                 [NO_UNITY file.cc ...] [UNINSTALLED_DIRS folder ...])
# One library per top-level folder, exported as ampc::NAME, built from every .cc of the
# folder and its sub-folders (but EXCLUDE, paths relative to the folder), with its headers installed under include/ampc/NAME. NO_UNITY
# files are compiled on their own in a unity build (file-local names that would clash).
# UNINSTALLED_DIRS: sub-folders whose headers are not C++ headers of the module (the C
# runtime that `ampc export` copies), left out of the installed include tree.
function(ampc_add_module name)
  cmake_parse_arguments(ARG "" "" "PUBLIC_DEPS;PRIVATE_DEPS;EXCLUDE;NO_UNITY;UNINSTALLED_DIRS" ${ARGN})
  set(_uninstalled)
  foreach(d ${ARG_UNINSTALLED_DIRS})
    list(APPEND _uninstalled PATTERN "${d}" EXCLUDE)
  endforeach()
  file(GLOB_RECURSE ARG_SOURCES CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/*.cc")
  foreach(x ${ARG_EXCLUDE})
    list(REMOVE_ITEM ARG_SOURCES "${CMAKE_CURRENT_SOURCE_DIR}/${x}")
  endforeach()
  set(target ampc_${name})
  if(NOT ARG_SOURCES)
    # A module with no compiled sources yet is header-only.
    add_library(${target} INTERFACE)
    target_include_directories(${target} INTERFACE
      $<BUILD_INTERFACE:${AMPC_BUILD_INCLUDE_DIR}>
      $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
    target_link_libraries(${target} INTERFACE ${ARG_PUBLIC_DEPS})
    add_library(ampc::${name} ALIAS ${target})
    set_target_properties(${target} PROPERTIES EXPORT_NAME ${name})
    install(TARGETS ${target} EXPORT ampcTargets)
    install(DIRECTORY "${CMAKE_CURRENT_SOURCE_DIR}/"
      DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/ampc/${name} FILES_MATCHING PATTERN "*.h" PATTERN "*_internal.h" EXCLUDE)
    return()
  endif()
  add_library(${target} ${ARG_SOURCES})
  add_library(ampc::${name} ALIAS ${target})
  set_target_properties(${target} PROPERTIES
    EXPORT_NAME ${name}
    OUTPUT_NAME ampc_${name}
    VERSION ${PROJECT_VERSION}
    SOVERSION ${PROJECT_VERSION_MAJOR}.${PROJECT_VERSION_MINOR})
  target_include_directories(${target} PUBLIC
    $<BUILD_INTERFACE:${AMPC_BUILD_INCLUDE_DIR}>
    $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
  target_link_libraries(${target} PUBLIC ${ARG_PUBLIC_DEPS} PRIVATE ${ARG_PRIVATE_DEPS})
  ampc_target_warnings(${target})
  ampc_target_unity(${target})
  foreach(x ${ARG_NO_UNITY})
    set_source_files_properties("${CMAKE_CURRENT_SOURCE_DIR}/${x}" PROPERTIES
      SKIP_UNITY_BUILD_INCLUSION ON)
  endforeach()
  install(TARGETS ${target} EXPORT ampcTargets
    LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
    ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
    RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
  install(DIRECTORY "${CMAKE_CURRENT_SOURCE_DIR}/"
    DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/ampc/${name}
    FILES_MATCHING PATTERN "*.h" PATTERN "*_internal.h" EXCLUDE ${_uninstalled})
endfunction()

function(ampc_target_warnings target)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic)
  if(AMPC_WERROR)
    target_compile_options(${target} PRIVATE -Werror)
  endif()
endfunction()

# Batches a target's sources into a few translation units: the Eigen, Ceres and GoogleTest
# templates they share are then parsed and instantiated once per batch, not once per file.
function(ampc_target_unity target)
  if(AMPC_UNITY_BUILD)
    set_target_properties(${target} PROPERTIES
      UNITY_BUILD ON
      UNITY_BUILD_BATCH_SIZE ${AMPC_UNITY_BATCH_SIZE})
  endif()
endfunction()
