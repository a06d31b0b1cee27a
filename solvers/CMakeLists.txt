ampc_add_module(solvers
  SOURCES
    qp_problem.cc
    qp_solver.cc
    qp_registry.cc
  PUBLIC_DEPS Eigen3::Eigen
  PRIVATE_DEPS
    SuiteSparse::ldl SuiteSparse::amd SuiteSparse::cholmod SuiteSparse::suitesparseconfig
    PkgConfig::IPOPT PkgConfig::MATIO)
