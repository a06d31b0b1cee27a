#include "ampc/studies/cli.h"

int main(int argc, char** argv) { return ampc::RunAmpc(argc, argv); }
