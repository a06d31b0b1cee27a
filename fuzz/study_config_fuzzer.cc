// libFuzzer target: the study configuration YAML (`study --config`, `autotune
// --config`), its scenario, controller sections and tuning: section included.

#include <cstddef>
#include <cstdint>

#include "ampc/common/input_error.h"
#include "ampc/studies/engine/study_config.h"
#include "fuzz_util.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  return ampc::fuzz::Exercise([&] {
    const ampc::StudyConfig config =
        ampc::ParseStudyConfig(ampc::fuzz::Text(data, size), "fuzz.yaml");
    // What loads also writes back and reloads (the tuned files autotune writes).
    (void)ampc::ParseStudyConfig(ampc::StudyConfigYaml(config), "written.yaml");
  });
}
