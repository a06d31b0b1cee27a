ampc_add_module(core
  PUBLIC_DEPS ampc::solvers Eigen3::Eigen
  PRIVATE_DEPS yaml-cpp)
