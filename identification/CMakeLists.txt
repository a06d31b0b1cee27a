ampc_add_module(identification
  NO_UNITY lpv_identification.cc greybox_model.cc
  PUBLIC_DEPS ampc::models ampc::core Eigen3::Eigen
  PRIVATE_DEPS Ceres::ceres yaml-cpp)
