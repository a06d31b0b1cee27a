set(_ampc_studies_mpi)
if(MPI_CXX_FOUND)
  set(_ampc_studies_mpi MPI::MPI_CXX)
endif()
ampc_add_module(studies
  NO_UNITY report/report.cc report/claims.cc sweeps/job_runner.cc
  EXCLUDE cli/ampc_main.cc
  PUBLIC_DEPS ampc::codegen ampc::identification ampc::models ampc::core ampc::solvers Eigen3::Eigen
  PRIVATE_DEPS ${CMAKE_DL_LIBS} CLI11::CLI11 yaml-cpp nlohmann_json::nlohmann_json NLopt::nlopt TBB::tbb
               ${_ampc_studies_mpi})
if(MPI_CXX_FOUND)
  set_source_files_properties(sweeps/job_runner.cc PROPERTIES COMPILE_DEFINITIONS AMPC_HAVE_MPI=1)
endif()

add_executable(ampc cli/ampc_main.cc)
target_link_libraries(ampc PRIVATE ampc::studies)
ampc_target_warnings(ampc)
install(TARGETS ampc EXPORT ampcTargets RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})

# The figure scripts that the study, sweep and identified-study outputs run: installed to
# PREFIX/share/ampc/scripts, and found by a running ampc relative to its library (PREFIX/lib)
# or its executable (PREFIX/bin), so that a prefix copied elsewhere still draws them. The
# build tree mirrors that layout: the scripts are copied to build/share/ampc/scripts, which
# studies/ampc, studies/libampc_studies.so and the test programs reach by the same path.
set(AMPC_FIGURE_SCRIPTS plot_study.py plot_sweep.py plot_validation.py plot_order_scan.py
                        plot_fair.py plot_system.py)
set(_ampc_scripts_dir "${CMAKE_INSTALL_DATADIR}/ampc/scripts")
file(RELATIVE_PATH _ampc_scripts_from_bin "/prefix/${CMAKE_INSTALL_BINDIR}" "/prefix/${_ampc_scripts_dir}")
file(RELATIVE_PATH _ampc_scripts_from_lib "/prefix/${CMAKE_INSTALL_LIBDIR}" "/prefix/${_ampc_scripts_dir}")
cmake_path(ABSOLUTE_PATH _ampc_scripts_from_bin BASE_DIRECTORY "${CMAKE_CURRENT_BINARY_DIR}"
           NORMALIZE OUTPUT_VARIABLE _ampc_build_scripts_dir)
foreach(script IN LISTS AMPC_FIGURE_SCRIPTS)
  configure_file("${PROJECT_SOURCE_DIR}/scripts/${script}" "${_ampc_build_scripts_dir}/${script}"
                 COPYONLY)
  install(PROGRAMS "${PROJECT_SOURCE_DIR}/scripts/${script}" DESTINATION "${_ampc_scripts_dir}")
endforeach()
target_compile_definitions(ampc_studies PRIVATE
  AMPC_SCRIPTS_FROM_BINDIR="${_ampc_scripts_from_bin}"
  AMPC_SCRIPTS_FROM_LIBDIR="${_ampc_scripts_from_lib}")
