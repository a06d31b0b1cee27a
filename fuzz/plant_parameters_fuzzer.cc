// libFuzzer target: the plant parameter YAML (`--params`).

#include <cstddef>
#include <cstdint>

#include "ampc/common/input_error.h"
#include "ampc/models/plant_parameters.h"
#include "fuzz_util.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  return ampc::fuzz::Exercise([&] {
    const ampc::PlantParameters p =
        ampc::ParsePlantParameters(ampc::fuzz::Text(data, size), "fuzz.yaml");
    (void)ampc::ParsePlantParameters(ampc::PlantParametersYaml(p), "written.yaml");
  });
}
