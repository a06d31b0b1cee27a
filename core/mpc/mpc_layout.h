#pragma once

// The layout shared by the two MPC builders (blocks, constraint rows, slacks) and small
// helpers, in namespace mpc_internal: an implementation detail of the builders, installed
// only because their classes hold it. Not an API to program against.

#include <array>
#include <vector>

#include <Eigen/Dense>

#include "ampc/core/mpc/mpc_problem.h"
#include "ampc/solvers/qp_problem.h"

namespace ampc::mpc_internal {

/// One output-bound row: y_{stage+1, output} ≤ y_max (+ε) or ≥ y_min (−ε).
struct OutputBoundRow {
  int stage = 0;
  int output = 0;
  bool upper = false;
  int slack = -1;  ///< Slack index, or −1 for a hard bound.
};

/// One input (or input-rate) bound row on the move of `block`, channel `channel`.
struct InputBoundRow {
  int block = 0;
  int channel = 0;
};

/// Everything about the problem that does not depend on the models.
struct MpcLayout {
  int p = 0, nb = 0, nx = 0, nu = 0, nv = 0, ny = 0;
  std::vector<int> block_start;     ///< nb stage indices.
  std::vector<int> block_of_stage;  ///< p block indices.
  std::vector<InputBoundRow> u_rows;
  std::vector<InputBoundRow> du_rows;
  std::vector<OutputBoundRow> y_rows;
  int ns = 0;                    ///< Number of slacks.
  std::vector<int> slack_stage;  ///< ns: stage of a per-constraint slack, else −1.
  std::vector<int> slack_shift;  ///< ns: slack to take the warm start from.
  Eigen::VectorXd u_lo, u_hi, du_lo, du_hi, y_lo, y_hi;  ///< Bounds, ±∞ filled in.
};

/// Builds the layout of a validated problem.
MpcLayout MakeLayout(const MpcProblem& problem);

/// w(channel, stage), broadcasting a single column; 0 for an empty weight.
inline double Weight(const Eigen::MatrixXd& w, int channel, int stage) {
  if (w.size() == 0) return 0.0;
  return w(channel, w.cols() == 1 ? 0 : stage);
}

/// Column `i` of a per-stage matrix, broadcasting a single column.
inline Eigen::MatrixXd::ConstColXpr StageColumn(const Eigen::MatrixXd& m, int i) {
  return m.col(m.cols() == 1 ? 0 : i);
}

/// r(channel, stage) of an optional reference matrix (0 when empty).
inline double Ref(const Eigen::MatrixXd& m, int channel, int stage) {
  if (m.size() == 0) return 0.0;
  return m(channel, m.cols() == 1 ? 0 : stage);
}

/// The model of stage i (one model broadcast to all stages).
inline const MpcStageModel& StageModel(const MpcStepData& data, int i) {
  return data.models.size() == 1 ? data.models.front() : data.models[i];
}

/// Mutable views of a QpMatrix owned by a builder. QpMatrix has only const accessors;
/// the builders own their (non-const) QpProblem and rewrite values in place so that
/// the per-step path does not allocate, which is legal on a non-const object.
inline Eigen::MatrixXd& MutableDense(QpMatrix& m) {
  return const_cast<Eigen::MatrixXd&>(m.dense());
}
inline SparseMatrixd& MutableSparse(QpMatrix& m) {
  return const_cast<SparseMatrixd&>(m.sparse());
}

/// Index of entry (row, col) in the value array of a compressed sparse matrix.
/// @pre the entry is stored.
int SparseSlot(const SparseMatrixd& m, int row, int col);

/// For keys (group, stage, channel, side): the index of the key with stage + 1, or the
/// key's own index when there is none (the last stage repeated).
std::vector<int> ShiftMap(const std::vector<std::array<int, 4>>& keys);

/// The warm-start shift of a builder's constraint rows: its own rows, given by `keys`
/// (group 0), then the bound rows of `layout` (u, Δu, y), then the ns slack rows from
/// `slack_row` on; each maps to its row one stage later (ShiftMap).
std::vector<int> RowShiftMap(const MpcLayout& layout,
                             std::vector<std::array<int, 4>> keys, int slack_row);

/// Whether the stage models of `data` equal `models` (same count, same values).
bool SameModels(const std::vector<MpcStageModel>& models, const MpcStepData& data);

/// Copies the models of `data` into `models` (sizes already equal: no allocation).
void CopyModels(const MpcStepData& data, std::vector<MpcStageModel>* models);

/// A builder's check of one step's data: set up, valid for `problem`, and as many stage
/// models as at set-up.
/// @throws std::invalid_argument starting with `builder` (the class name).
void CheckStepData(const char* builder, bool is_setup, const MpcProblem& problem,
                   const MpcStepData& data, std::size_t setup_models);

/// Copies the models of `data` into `models` when they differ.
/// @return whether they differed (the model-dependent parts must be rebuilt).
bool RefreshModels(const MpcStepData& data, std::vector<MpcStageModel>* models);

}  // namespace ampc::mpc_internal
