ampc_add_module(solvers
  NO_UNITY admm/admm_solver.cc ipm/ipm_solver.cc ipm/ipm_engine.cc ipm/ipm_kkt_engine.cc
    ipm/ipm_normal_engine.cc ipm/ipm_dense_engine.cc ipm/ipm_riccati_engine.cc
  PUBLIC_DEPS ampc::common Eigen3::Eigen
  PRIVATE_DEPS
    SuiteSparse::ldl SuiteSparse::amd SuiteSparse::cholmod SuiteSparse::suitesparseconfig
    PkgConfig::IPOPT PkgConfig::MATIO ZLIB::ZLIB)
