// libFuzzer target: the experiment log CSV (`identify --log`), with the default columns
// (t, u, theta_cog, payload), or a two-input, two-output set scheduled on rho when the
// input starts with the line "#2".

#include <cstddef>
#include <cstdint>
#include <sstream>
#include <string>

#include "ampc/common/input_error.h"
#include "ampc/identification/log_data.h"
#include "fuzz_util.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  return ampc::fuzz::Exercise([&] {
    ampc::LogColumns columns;
    std::string text = ampc::fuzz::Text(data, size);
    if (text.rfind("#2\n", 0) == 0) {
      text.erase(0, 3);
      columns.inputs = {"u", "x_ref"};
      columns.outputs = {"x", "theta_cog"};
      columns.schedule = "rho";
      columns.rho_offset = 0.0;
    }
    std::istringstream in(text);
    (void)ampc::ParseLogCsv(in, "fuzz.csv", columns);
  });
}
