ampc_add_module(core
  SOURCES
    state_space.cc
    lpv_model.cc
  PUBLIC_DEPS ampc::solvers Eigen3::Eigen)
