ampc_add_module(core
  NO_UNITY mpc/mpc_sparse.cc
  PUBLIC_DEPS ampc::solvers Eigen3::Eigen
  PRIVATE_DEPS yaml-cpp)
