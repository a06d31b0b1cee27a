#pragma once

// The layout shared by the MPC builders (blocks, constraint rows, slacks), small helpers
// and the condensed and sparse builders' common base (the stage-wise builder uses the
// layout and the helpers only), in namespace mpc_internal: an implementation
// detail of the builders, installed only because their classes derive from it. Not an
// API to program against.

#include <array>
#include <limits>
#include <vector>

#include <Eigen/Dense>

#include "ampc/core/mpc/mpc_problem.h"
#include "ampc/solvers/qp/qp_problem.h"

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

/// The shifted warm start of MpcQpBuilder::ShiftSolution by index maps: z_next(k) =
/// z(var_shift[k]) (0 where var_shift[k] < 0), y_next(k) = y(row_shift[k]); an output
/// is emptied when its input does not have n (m) entries.
inline void ShiftByMaps(Eigen::Index n, Eigen::Index m, const std::vector<int>& var_shift,
                        const std::vector<int>& row_shift, const Eigen::VectorXd& z,
                        const Eigen::VectorXd& y, Eigen::VectorXd* z_next,
                        Eigen::VectorXd* y_next) {
  if (z.size() == n) {
    z_next->resize(z.size());
    for (Eigen::Index k = 0; k < z.size(); ++k) {
      const int from = var_shift[static_cast<std::size_t>(k)];
      (*z_next)(k) = from >= 0 ? z(from) : 0.0;
    }
  } else {
    z_next->resize(0);
  }
  if (y.size() == m) {
    y_next->resize(y.size());
    for (Eigen::Index k = 0; k < y.size(); ++k) {
      (*y_next)(k) = y(row_shift[static_cast<std::size_t>(k)]);
    }
  } else {
    y_next->resize(0);
  }
}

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
inline const MpcStageModel& StageModel(const std::vector<MpcStageModel>& models, int i) {
  return models.size() == 1 ? models.front() : models[i];
}
inline const MpcStageModel& StageModel(const MpcStepData& data, int i) {
  return StageModel(data.models, i);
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

/// What the condensed and the sparse builder share: the problem and its layout, the QP,
/// the stage models and u_{−1} of the last update, the constraint rows (the formulation's
/// own rows, then the u, Δu and output bound rows, then ε ≥ 0), where the moves and the
/// slacks sit in z, and the warm-start shift maps. Setup, Update, ExtractPlan and
/// ShiftSolution are implemented here once; a formulation supplies the hooks below.
class MpcBuilderBase : public MpcQpBuilder {
 public:
  MpcFormulation formulation() const final { return formulation_; }
  void Setup(const MpcProblem& problem, const MpcStepData& data) final;
  bool Update(const MpcStepData& data) final;
  const QpProblem& qp() const final { return qp_; }
  void ExtractPlan(const Eigen::VectorXd& z, MpcPlan* plan) const final;
  void ShiftSolution(const Eigen::VectorXd& z, const Eigen::VectorXd& y,
                     Eigen::VectorXd* z_next, Eigen::VectorXd* y_next) const final;
  int num_slacks() const final { return layout_.ns; }

 protected:
  /// The builder of `formulation`; `name`, its class name, starts its error messages.
  MpcBuilderBase(MpcFormulation formulation, const char* name)
      : formulation_(formulation), name_(name) {}

  /// Builds the QP of problem_ and layout_ (both set): the variable offsets (move_off_,
  /// slack_off_), the rows (SetRowOffsets), qp_ (StartQp) and the shift maps
  /// (SetShiftMaps), and sizes the formulation's own workspace.
  virtual void Build() = 0;
  /// Rewrites the model-dependent values of P and A from models_.
  virtual void UpdateModelParts() = 0;
  /// Rewrites q, r, l and u for `data` (models_ and u_prev_ already taken from it).
  virtual void UpdateVectorParts(const MpcStepData& data) = 0;
  /// Reads the inputs, moves and outputs of a plan from z (of the QP's size). The plan
  /// is sized and its moves are zero; the slacks, the cost and max_slack are done after.
  virtual void ReadPlan(const Eigen::VectorXd& z, MpcPlan* plan) const = 0;

  /// Places the u, Δu and output bound rows from `first_bound_row` on, then the ns slack
  /// rows.
  /// @return the number of rows.
  int SetRowOffsets(int first_bound_row);

  /// Starts qp_ (named "mpc_" and the formulation) with P and A, zero vectors and the
  /// slack rows 0 ≤ ε ≤ ∞.
  void StartQp(QpMatrix P, QpMatrix A);

  /// Calls put(row, column, value) for the slack entries of A: −1 (upper) or +1 (lower)
  /// in the soft output rows, 1 in the rows ε ≥ 0.
  template <typename Put>
  void ForEachSlackEntry(Put put) const;

  /// Sets the warm-start shift maps. Of the n variables, block b's move takes block
  /// b + 1's (the last block its own when `repeat_last_move`, else zero), slack s takes
  /// slack slack_shift[s], and any other variable is zero unless ShiftRuns sets it
  /// afterwards. The rows shift as RowShiftMap, `keys` naming the formulation's own rows.
  void SetShiftMaps(int n, bool repeat_last_move, std::vector<std::array<int, 4>> keys);

  /// Shifts runs of `width` variables at `offsets` (in stage order): run k takes run
  /// k + 1, the last run itself when `repeat_last`, else zero.
  void ShiftRuns(const std::vector<int>& offsets, int width, bool repeat_last);

  /// Writes l and u of the u and Δu bound rows: the layout's bounds minus u_offset(row)
  /// and du_offset(row), the part of the bounded quantity the row does not hold (moved
  /// to the right-hand side).
  template <typename UOffset, typename DuOffset>
  void SetInputBounds(UOffset u_offset, DuOffset du_offset);

  /// Writes l and u of the output bound rows: y_max − offset(row) on upper rows,
  /// y_min − offset(row) on lower ones, the other side infinite.
  template <typename Offset>
  void SetOutputBounds(Offset offset);

  /// The model of stage i as of the last update.
  const MpcStageModel& model(int i) const { return StageModel(models_, i); }

  MpcProblem problem_;
  MpcLayout layout_;
  QpProblem qp_;
  std::vector<MpcStageModel> models_;
  Eigen::VectorXd u_prev_;
  int row_u_ = 0, row_du_ = 0, row_y_ = 0, row_s_ = 0;  ///< First rows of each kind.
  std::vector<int> move_off_;   ///< nb: offset of block b's move in z.
  std::vector<int> slack_off_;  ///< ns: offset of slack s in z.

 private:
  MpcFormulation formulation_;
  const char* name_;
  bool is_setup_ = false;
  std::vector<int> var_shift_;  // the variable to take the warm start from; −1: zero
  std::vector<int> row_shift_;
  mutable Eigen::VectorXd pz_;  // P z
};

template <typename Put>
void MpcBuilderBase::ForEachSlackEntry(Put put) const {
  for (std::size_t k = 0; k < layout_.y_rows.size(); ++k) {
    const OutputBoundRow& row = layout_.y_rows[k];
    if (row.slack >= 0) {
      put(row_y_ + static_cast<int>(k), slack_off_[row.slack], row.upper ? -1.0 : 1.0);
    }
  }
  for (int s = 0; s < layout_.ns; ++s) put(row_s_ + s, slack_off_[s], 1.0);
}

template <typename UOffset, typename DuOffset>
void MpcBuilderBase::SetInputBounds(UOffset u_offset, DuOffset du_offset) {
  const MpcLayout& L = layout_;
  for (std::size_t k = 0; k < L.u_rows.size(); ++k) {
    const int j = L.u_rows[k].channel;
    const double offset = u_offset(L.u_rows[k]);
    qp_.l(row_u_ + k) = L.u_lo(j) - offset;
    qp_.u(row_u_ + k) = L.u_hi(j) - offset;
  }
  for (std::size_t k = 0; k < L.du_rows.size(); ++k) {
    const int j = L.du_rows[k].channel;
    const double offset = du_offset(L.du_rows[k]);
    qp_.l(row_du_ + k) = L.du_lo(j) - offset;
    qp_.u(row_du_ + k) = L.du_hi(j) - offset;
  }
}

template <typename Offset>
void MpcBuilderBase::SetOutputBounds(Offset offset) {
  constexpr double kInf = std::numeric_limits<double>::infinity();
  const MpcLayout& L = layout_;
  for (std::size_t k = 0; k < L.y_rows.size(); ++k) {
    const OutputBoundRow& row = L.y_rows[k];
    const double o = offset(row);
    if (row.upper) {
      qp_.l(row_y_ + k) = -kInf;
      qp_.u(row_y_ + k) = L.y_hi(row.output) - o;
    } else {
      qp_.l(row_y_ + k) = L.y_lo(row.output) - o;
      qp_.u(row_y_ + k) = kInf;
    }
  }
}

}  // namespace ampc::mpc_internal
