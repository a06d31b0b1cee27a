# What every module shares and nothing else provides: the error for bad user input,
# number text, CSV reading and writing.
ampc_add_module(common)
