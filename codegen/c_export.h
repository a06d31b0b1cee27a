#pragma once

/// @file
/// codegen/: a cascade controller as a self-contained C99 library (`ampc export`).
///
/// The export is a fixed hand-written runtime (codegen/runtime/: the cascade wiring in
/// ampc_cascade.c, one unit per loop kind) plus two generated files: ampc_config.h (the
/// kinds, sizes and precision as macros) and ampc_data.c (the loops' constant data). This
/// header describes a cascade as the runtime needs it and turns it into the files; the
/// studies module builds the description from a study configuration
/// (studies/export/export_controller.h) and writes the folder.

#include <cstddef>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Dense>

#include "ampc/core/loops/lqg_loop.h"
#include "ampc/core/loops/pid.h"
#include "ampc/core/mpc/mpc_controller.h"

namespace ampc {

struct MpcRuntimeTables;

/// The number type of the exported C (the macro AMPC_REAL).
enum class CPrecision {
  kDouble,  ///< double: agrees with the toolkit to rounding.
  kFloat,   ///< float: for single-precision FPUs (Cortex-M4F).
};

/// "double" or "float".
std::string_view to_string(CPrecision precision);

/// The precision named `text` ("double" or "float").
/// @throws InputError("", field, problem) for another word.
CPrecision ParseCPrecision(std::string_view text, const std::string& field);

/// The kind of one loop of an exported cascade (the runtime unit it runs on).
enum class ExportedLoopKind {
  kPid,  ///< ampc_pid.{h,c}: PidController.
  kLqg,  ///< ampc_lqg_loop.{h,c}: LqgLoop.
  kMpc,  ///< ampc_mpc.{h,c} + ampc_qp_dense.{h,c}: AdaptiveMpcController (lean loop).
};

/// The constant data of an LqgLoop as ampc_lqg_loop.c runs it: the discrete model, the
/// Kalman gains M and L, the LQI gain K and the limit.
struct ExportedLqgLoop {
  Eigen::MatrixXd A;   ///< nx × nx discrete state matrix.
  Eigen::VectorXd B;   ///< nx input column.
  Eigen::VectorXd C;   ///< nx output row.
  Eigen::VectorXd M;   ///< nx innovation gain.
  Eigen::VectorXd L;   ///< nx predictor gain.
  Eigen::VectorXd K;   ///< nx + 1 LQI gain (integrator last).
  double ts = 0.0;     ///< Sample time, s.
  double limit = 0.0;  ///< |u| bound (may be +∞).
};

/// The data of `loop`. @throws std::invalid_argument for a loop that is not SISO.
ExportedLqgLoop ExportLqgLoop(const LqgLoop& loop);

/// One loop of an exported cascade.
struct ExportedLoop {
  ExportedLoopKind kind = ExportedLoopKind::kPid;  ///< Which of the two below is used.
  PidSettings pid;      ///< kPid: the settings with the limits and ts in force.
  ExportedLqgLoop lqg;  ///< kLqg: the loop's data.
  std::shared_ptr<const MpcRuntimeTables> mpc;  ///< kMpc: the MPC's tables.
};

/// The MPC lean loop of `controller` (every number of its C runtime).
ExportedLoop ExportMpcLoop(const AdaptiveMpcController& controller);

/// The controller kinds of AMPC_CONTROLLER_KIND (the values of ampc_controller.h).
enum class ExportedCascadeKind {
  kPidPid = 1,   ///< PID position loop, PID lean loop.
  kLqgLqg = 2,   ///< LQG position loop, LQG lean loop.
  kAmpcLqg = 3,  ///< LQG position loop, adaptive (LPV) MPC lean loop.
  kMpcLqg = 4,   ///< LQG position loop, fixed-model MPC lean loop.
};

/// A cascade as the C runtime runs it: θ_ref = outer_output_scale · outer(x_ref, x),
/// torque = inner(θ_ref, θ).
struct ExportedCascade {
  std::string controller;  ///< The toolkit's name ("lqg_lqg").
  ExportedCascadeKind kind = ExportedCascadeKind::kLqgLqg;  ///< AMPC_CONTROLLER_KIND.
  ExportedLoop outer;  ///< Position loop: x_ref, x → θ_ref / outer_output_scale.
  ExportedLoop inner;  ///< Lean loop: θ_ref, θ → torque.
  double outer_output_scale = 1.0;  ///< rad per outer-loop output unit.
  double ts = 0.01;                 ///< Sample time, s.
  /// |torque| bound, N·m: the inner loop's limit, AMPC_TORQUE_LIMIT (the `exported`
  /// controller refuses a scenario with another).
  double torque_limit = 15.0;
  /// Comment lines for the head of ampc_config.h (where the controller came from).
  std::vector<std::string> provenance;
};

/// The RAM budget of an export, bytes (16 KiB, the target for the M4F/M7):
/// a cascade whose loops' constant data and state exceed it is refused.
inline constexpr std::size_t kExportRamBudgetBytes = 16 * 1024;

/// The memory of an exported cascade's loops (estimated from the sizes, to within
/// padding; the MPC's dominate).
struct ExportedMemory {
  std::size_t data = 0;   ///< Constant data, bytes.
  std::size_t state = 0;  ///< State and workspace (sizeof(ampc_controller)), bytes.
};

/// The memory of `cascade` in `precision`.
ExportedMemory ExportMemoryOf(const ExportedCascade& cascade, CPrecision precision);

/// One file of an export: its name in the folder and its contents.
struct ExportedFile {
  std::string name;  ///< File name ("ampc_data.c").
  std::string text;  ///< Contents.
};

/// The files of `cascade` in `precision`: the runtime units it needs, ampc_config.h and
/// ampc_data.c, every number written in shortest round-trip form (so that double agrees
/// with the toolkit bit for bit in the constants).
/// @throws std::invalid_argument for a loop whose data is inconsistent (sizes).
std::vector<ExportedFile> GenerateCSources(const ExportedCascade& cascade,
                                           CPrecision precision);

/// Every file name GenerateCSources may write (for an output folder's check).
std::vector<std::string> ExportFileNames();

}  // namespace ampc
