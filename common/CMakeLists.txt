# What every module shares and nothing else provides: the error for bad user input,
# number text, CSV reading and writing, YAML field reading.
ampc_add_module(common
  PRIVATE_DEPS yaml-cpp)
