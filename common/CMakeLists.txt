# What every module shares and nothing else provides: the error for bad user input.
ampc_add_module(common)
