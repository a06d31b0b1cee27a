ampc_add_module(models
  PUBLIC_DEPS ampc::core Eigen3::Eigen
  PRIVATE_DEPS yaml-cpp)
