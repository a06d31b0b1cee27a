#include "ampc/studies/cli/cli.h"

int main(int argc, char** argv) { return ampc::RunAmpc(argc, argv); }
