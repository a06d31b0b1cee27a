#pragma once

// Writing an identified LPV model as the LPV model file (interfaces.md, "LPV model
// file"). Private to ampc: a stand-in until the project's common LPV file writer
// (core/lpv_file.h, branch models) is merged; the lead is to unify the two.

#include <ostream>
#include <string>

#include "ampc/identification/lpv_identification.h"

namespace ampc::internal {

/// Writes `result` as YAML: scheduling name, unit and grid, sample time, input and
/// output names, and per grid point the discrete A, B, C, D, the continuous A, B, C, D
/// (or null with the reason), the innovation gain K, the operating point and the fit
/// figures. Matrices are lists of rows; numbers with 17 significant digits.
void WriteIdentifiedLpvYaml(std::ostream& out, const LpvIdentificationResult& result,
                            const LogData& log);

}  // namespace ampc::internal
