set(_ampc_studies_mpi)
if(MPI_CXX_FOUND)
  set(_ampc_studies_mpi MPI::MPI_CXX)
endif()
ampc_add_module(studies
  NO_UNITY report/report.cc sweeps/job_runner.cc
  EXCLUDE cli/ampc_main.cc
  PUBLIC_DEPS ampc::identification ampc::models ampc::core ampc::solvers Eigen3::Eigen
  PRIVATE_DEPS CLI11::CLI11 yaml-cpp nlohmann_json::nlohmann_json NLopt::nlopt TBB::tbb
               ${_ampc_studies_mpi})
if(MPI_CXX_FOUND)
  set_source_files_properties(sweeps/job_runner.cc PROPERTIES COMPILE_DEFINITIONS AMPC_HAVE_MPI=1)
endif()

add_executable(ampc cli/ampc_main.cc)
target_link_libraries(ampc PRIVATE ampc::studies)
ampc_target_warnings(ampc)
install(TARGETS ampc EXPORT ampcTargets RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
target_compile_definitions(ampc_studies PRIVATE AMPC_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
