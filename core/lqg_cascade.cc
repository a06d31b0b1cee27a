#include "ampc/core/lqg_cascade.h"

namespace ampc {

LqgCascade::LqgCascade(const LqgCascadeSettings& settings)
    : inner_(settings.inner_model, settings.ts, settings.inner),
      outer_(settings.outer_model, settings.ts, settings.outer) {}

CascadeOutput LqgCascade::Step(const CascadeMeasurement& m) {
  CascadeOutput out;
  out.theta_ref = outer_.Step(m.x_ref, m.x);
  out.torque = inner_.Step(out.theta_ref, m.theta);
  return out;
}

void LqgCascade::Reset() {
  inner_.Reset();
  outer_.Reset();
}

}  // namespace ampc
