// libFuzzer target: the LPV model file (`linearize`/`identify` output, read by the
// model-based cascades through `lpv_file:`).

#include <cstddef>
#include <cstdint>

#include "ampc/common/input_error.h"
#include "ampc/core/systems/lpv_file.h"
#include "fuzz_util.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  return ampc::fuzz::Exercise([&] {
    const ampc::LpvFile file =
        ampc::ParseLpvFile(ampc::fuzz::Text(data, size), "fuzz.yaml");
    (void)file.Discrete();
    (void)ampc::ParseLpvFile(ampc::LpvFileToYaml(file), "written.yaml");
  });
}
