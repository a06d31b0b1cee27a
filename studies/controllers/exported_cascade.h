#pragma once

/// @file
/// The controller `exported`: the C code `ampc export` wrote, compiled on the host and
/// run in the toolkit's closed loop (`exported: {controller: NAME, source: DIR}`), so a
/// study, sweep or report runs the exported artifact itself.

#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "ampc/studies/controllers/cascade.h"

namespace ampc {

/// An export folder compiled into a shared library (cc from PATH, `-std=c99 -O2 -fPIC
/// -shared`, in a private temporary folder removed after loading) and loaded.
class ExportedCode {
 public:
  /// Compiles and loads `source` (every *.c in it); one library per folder contents in
  /// a process (a second Load of unchanged sources returns the same one).
  /// @throws InputError(source, "", why) when the folder holds no export or its sources
  ///         do not compile (the compiler's first error lines) or load.
  static std::shared_ptr<const ExportedCode> Load(const std::filesystem::path& source);
  ~ExportedCode();
  ExportedCode(const ExportedCode&) = delete;
  ExportedCode& operator=(const ExportedCode&) = delete;

  const std::string& controller() const { return controller_; }  ///< Toolkit's name.
  int real_size() const { return real_size_; }            ///< sizeof(ampc_real): 8 or 4.
  int kind() const { return kind_; }                      ///< AMPC_CONTROLLER_KIND.
  double ts() const { return ts_; }                       ///< Sample time, s.
  double torque_limit() const { return torque_limit_; }   ///< N·m.
  std::size_t state_size() const { return state_size_; }  ///< sizeof(ampc_controller).

  /// The library's functions (ampc_controller.h), untyped: the caller casts them to the
  /// signatures of its precision.
  ///@{
  void* init = nullptr;
  void* reset = nullptr;
  void* step = nullptr;
  void* diagnostics = nullptr;
  ///@}

 private:
  ExportedCode() = default;
  void* handle_ = nullptr;
  std::string controller_;
  int real_size_ = 0;
  int kind_ = 0;
  double ts_ = 0.0;
  double torque_limit_ = 0.0;
  std::size_t state_size_ = 0;
};

/// A cascade controller that runs an ExportedCode: measurement (x, θ), reference x_ref
/// and scheduling ρ in, torque out, θ_ref and the QP diagnostics from its diagnostics
/// struct; in the export's precision (float rounds the signals to float).
class ExportedController final : public CascadeController {
 public:
  /// @throws std::invalid_argument for a code whose ampc_real is neither 4 nor 8 bytes.
  explicit ExportedController(std::shared_ptr<const ExportedCode> code);

  std::string_view name() const override { return "exported"; }
  CascadeOutput Step(const CascadeMeasurement& measurement) override;
  void Reset() override;

  const ExportedCode& code() const { return *code_; }  ///< What it runs.

 private:
  template <typename Real>
  CascadeOutput StepAs(const CascadeMeasurement& measurement);

  std::shared_ptr<const ExportedCode> code_;
  std::vector<std::max_align_t> state_;  // the caller-owned ampc_controller
};

}  // namespace ampc
