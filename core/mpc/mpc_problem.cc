#include "ampc/core/mpc/mpc_problem.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <sstream>
#include <stdexcept>
#include <string>
#include <utility>

#include "ampc/core/mpc/mpc_condensed.h"
#include "ampc/core/mpc/mpc_layout.h"
#include "ampc/core/mpc/mpc_sparse.h"
#include "ampc/core/mpc/mpc_stagewise.h"

namespace ampc {

namespace {

[[noreturn]] void Fail(const std::string& where, const std::string& what) {
  throw std::invalid_argument(where + ": " + what);
}

std::string Size(Eigen::Index rows, Eigen::Index cols) {
  std::ostringstream s;
  s << rows << "×" << cols;
  return s.str();
}

// `index` ≥ 0 names models[index]; the message is built only on failure (Update
// validates every step and must not allocate).
template <typename Derived>
void CheckMatrix(int index, const char* name, const Eigen::MatrixBase<Derived>& m,
                 Eigen::Index rows, Eigen::Index cols) {
  const auto where = [index] {
    return index < 0 ? std::string("MpcStepData")
                     : "MpcStepData: models[" + std::to_string(index) + "]";
  };
  if (m.rows() != rows || m.cols() != cols) {
    Fail(where(), std::string(name) + " is " + Size(m.rows(), m.cols()) + ", expected " +
                      Size(rows, cols));
  }
  if (!m.allFinite()) Fail(where(), std::string(name) + " has a NaN or infinite entry");
}

// A weight: empty, or rows × 1, or rows × p, all entries finite and ≥ 0.
void CheckWeight(const char* name, const Eigen::MatrixXd& w, int rows, int p) {
  if (w.size() == 0) return;
  if (w.rows() != rows || (w.cols() != 1 && w.cols() != p)) {
    Fail("MpcProblem", std::string(name) + " is " + Size(w.rows(), w.cols()) +
                           ", expected " + Size(rows, 1) + " or " + Size(rows, p));
  }
  if (!w.allFinite() || (w.array() < 0.0).any()) {
    Fail("MpcProblem", std::string(name) + " must be finite and >= 0");
  }
}

void CheckBounds(const char* lo_name, const Eigen::VectorXd& lo, const char* hi_name,
                 const Eigen::VectorXd& hi, int n) {
  for (const auto& [name, v] : {std::pair{lo_name, &lo}, std::pair{hi_name, &hi}}) {
    if (v->size() != 0 && v->size() != n) {
      Fail("MpcProblem", std::string(name) + " has size " + std::to_string(v->size()) +
                             ", expected " + std::to_string(n) + " or 0");
    }
    if (v->hasNaN()) Fail("MpcProblem", std::string(name) + " has a NaN entry");
  }
  if (lo.size() == n && hi.size() == n) {
    for (int j = 0; j < n; ++j) {
      if (lo(j) > hi(j)) {
        Fail("MpcProblem", std::string(lo_name) + "(" + std::to_string(j) + ") > " +
                               hi_name + "(" + std::to_string(j) + ")");
      }
    }
  }
}

// Stage matrix: rows × 1 or rows × cols_full (or empty when allowed).
void CheckStageMatrix(const char* name, const Eigen::MatrixXd& m, int rows, int cols_full,
                      bool may_be_empty) {
  if (may_be_empty && m.size() == 0) return;
  if (m.rows() != rows || (m.cols() != 1 && m.cols() != cols_full)) {
    Fail("MpcStepData", std::string(name) + " is " + Size(m.rows(), m.cols()) +
                            ", expected " + Size(rows, 1) + " or " +
                            Size(rows, cols_full));
  }
  if (!m.allFinite()) Fail("MpcStepData", std::string(name) + " has a NaN or Inf entry");
}

double Lower(const Eigen::VectorXd& v, int j) {
  if (v.size() == 0 || v(j) <= -kQpInfinity)
    return -std::numeric_limits<double>::infinity();
  return v(j);
}

double Upper(const Eigen::VectorXd& v, int j) {
  if (v.size() == 0 || v(j) >= kQpInfinity)
    return std::numeric_limits<double>::infinity();
  return v(j);
}

}  // namespace

std::vector<int> MpcProblem::Blocks() const {
  if (!move_blocks.empty()) return move_blocks;
  const int p = prediction_horizon;
  const int m = std::clamp(control_horizon, 1, std::max(p, 1));
  std::vector<int> blocks(m, 1);
  blocks.back() = p - m + 1;
  return blocks;
}

void MpcProblem::Validate() const {
  if (nx < 1) Fail("MpcProblem", "nx must be >= 1");
  if (nu < 1) Fail("MpcProblem", "nu must be >= 1");
  if (nv < 0) Fail("MpcProblem", "nv must be >= 0");
  if (ny < 1) Fail("MpcProblem", "ny must be >= 1");
  const int p = prediction_horizon;
  if (p < 1) Fail("MpcProblem", "prediction_horizon must be >= 1");
  if (move_blocks.empty()) {
    if (control_horizon < 1 || control_horizon > p) {
      Fail("MpcProblem", "control_horizon " + std::to_string(control_horizon) +
                             " must be in [1, prediction_horizon = " + std::to_string(p) +
                             "]");
    }
  } else {
    int sum = 0;
    for (int b : move_blocks) {
      if (b < 1) Fail("MpcProblem", "move_blocks entries must be >= 1");
      sum += b;
    }
    if (sum != p) {
      Fail("MpcProblem", "move_blocks sum to " + std::to_string(sum) +
                             ", expected prediction_horizon = " + std::to_string(p));
    }
  }
  CheckWeight("output_weight", output_weight, ny, p);
  CheckWeight("input_weight", input_weight, nu, p);
  CheckWeight("input_rate_weight", input_rate_weight, nu, p);
  CheckBounds("u_min", u_min, "u_max", u_max, nu);
  CheckBounds("du_min", du_min, "du_max", du_max, nu);
  CheckBounds("y_min", y_min, "y_max", y_max, ny);
  for (const auto& [name, flags] :
       {std::pair{"y_min_soft", &y_min_soft}, std::pair{"y_max_soft", &y_max_soft}}) {
    if (!flags->empty() && static_cast<int>(flags->size()) != ny) {
      Fail("MpcProblem", std::string(name) + " has size " +
                             std::to_string(flags->size()) + ", expected " +
                             std::to_string(ny) + " or 0");
    }
  }
  if (!(slack_weight > 0.0) || !std::isfinite(slack_weight)) {
    Fail("MpcProblem", "slack_weight must be finite and > 0");
  }
  if (!(slack_linear_weight >= 0.0) || !std::isfinite(slack_linear_weight)) {
    Fail("MpcProblem", "slack_linear_weight must be finite and >= 0");
  }
}

bool MpcStageModel::operator==(const MpcStageModel& o) const {
  const auto same = [](const Eigen::MatrixXd& a, const Eigen::MatrixXd& b) {
    return a.rows() == b.rows() && a.cols() == b.cols() && a == b;
  };
  return same(A, o.A) && same(Bu, o.Bu) && same(Bv, o.Bv) && same(C, o.C) &&
         same(Dv, o.Dv);
}

void MpcStepData::Validate(const MpcProblem& pr) const {
  const int p = pr.prediction_horizon;
  if (models.size() != 1 && static_cast<int>(models.size()) != p) {
    Fail("MpcStepData", "has " + std::to_string(models.size()) +
                            " stage models, expected 1 or p = " + std::to_string(p));
  }
  for (std::size_t i = 0; i < models.size(); ++i) {
    const MpcStageModel& s = models[i];
    const int k = static_cast<int>(i);
    CheckMatrix(k, "A", s.A, pr.nx, pr.nx);
    CheckMatrix(k, "Bu", s.Bu, pr.nx, pr.nu);
    CheckMatrix(k, "Bv", s.Bv, pr.nx, pr.nv);
    CheckMatrix(k, "C", s.C, pr.ny, pr.nx);
    CheckMatrix(k, "Dv", s.Dv, pr.ny, pr.nv);
  }
  CheckMatrix(-1, "x0", x0, pr.nx, 1);
  CheckMatrix(-1, "u_prev", u_prev, pr.nu, 1);
  CheckStageMatrix("y_ref", y_ref, pr.ny, p, false);
  CheckStageMatrix("u_ref", u_ref, pr.nu, p, true);
  if (pr.nv > 0) {
    CheckStageMatrix("v", v, pr.nv, p + 1, false);
  } else if (v.size() != 0) {
    Fail("MpcStepData", "v must be empty when nv = 0");
  }
}

std::string_view to_string(MpcFormulation formulation) {
  switch (formulation) {
    case MpcFormulation::kCondensed:
      return "condensed";
    case MpcFormulation::kSparse:
      return "sparse";
    case MpcFormulation::kStagewise:
      return "stagewise";
  }
  return "condensed";
}

bool ParseMpcFormulation(std::string_view name, MpcFormulation* formulation) {
  for (MpcFormulation f : {MpcFormulation::kCondensed, MpcFormulation::kSparse,
                           MpcFormulation::kStagewise}) {
    if (name == to_string(f)) {
      *formulation = f;
      return true;
    }
  }
  return false;
}

std::unique_ptr<MpcQpBuilder> MakeMpcQpBuilder(MpcFormulation formulation) {
  if (formulation == MpcFormulation::kSparse) return std::make_unique<SparseMpcBuilder>();
  if (formulation == MpcFormulation::kStagewise) {
    return std::make_unique<StagewiseMpcBuilder>();
  }
  return std::make_unique<CondensedMpcBuilder>();
}

namespace mpc_internal {

MpcLayout MakeLayout(const MpcProblem& pr) {
  MpcLayout L;
  L.p = pr.prediction_horizon;
  L.nx = pr.nx;
  L.nu = pr.nu;
  L.nv = pr.nv;
  L.ny = pr.ny;
  const std::vector<int> blocks = pr.Blocks();
  L.nb = static_cast<int>(blocks.size());
  int start = 0;
  for (int b = 0; b < L.nb; ++b) {
    L.block_start.push_back(start);
    for (int k = 0; k < blocks[b]; ++k) L.block_of_stage.push_back(b);
    start += blocks[b];
  }
  L.u_lo.resize(pr.nu);
  L.u_hi.resize(pr.nu);
  L.du_lo.resize(pr.nu);
  L.du_hi.resize(pr.nu);
  for (int j = 0; j < pr.nu; ++j) {
    L.u_lo(j) = Lower(pr.u_min, j);
    L.u_hi(j) = Upper(pr.u_max, j);
    L.du_lo(j) = Lower(pr.du_min, j);
    L.du_hi(j) = Upper(pr.du_max, j);
  }
  L.y_lo.resize(pr.ny);
  L.y_hi.resize(pr.ny);
  for (int j = 0; j < pr.ny; ++j) {
    L.y_lo(j) = Lower(pr.y_min, j);
    L.y_hi(j) = Upper(pr.y_max, j);
  }
  for (int b = 0; b < L.nb; ++b) {
    for (int j = 0; j < pr.nu; ++j) {
      if (std::isfinite(L.u_lo(j)) || std::isfinite(L.u_hi(j)))
        L.u_rows.push_back({b, j});
    }
  }
  for (int b = 0; b < L.nb; ++b) {
    for (int j = 0; j < pr.nu; ++j) {
      if (std::isfinite(L.du_lo(j)) || std::isfinite(L.du_hi(j))) {
        L.du_rows.push_back({b, j});
      }
    }
  }
  const auto soft = [](const std::vector<bool>& flags, int j) {
    return !flags.empty() && flags[j];
  };
  std::map<std::pair<int, int>, int> slack_of;  // (stage or −1, output or −1) → index
  const auto slack_for = [&](int stage, int output) {
    std::pair<int, int> key{-1, -1};
    if (pr.slack_mode == MpcSlackMode::kPerConstraint) key = {stage, output};
    if (pr.slack_mode == MpcSlackMode::kPerOutput) key = {-1, output};
    auto [it, inserted] = slack_of.emplace(key, L.ns);
    if (inserted) {
      ++L.ns;
      L.slack_stage.push_back(key.first);
    }
    return it->second;
  };
  for (int i = 0; i < L.p; ++i) {
    for (int j = 0; j < pr.ny; ++j) {
      if (std::isfinite(L.y_lo(j))) {
        L.y_rows.push_back({i, j, false, soft(pr.y_min_soft, j) ? slack_for(i, j) : -1});
      }
      if (std::isfinite(L.y_hi(j))) {
        L.y_rows.push_back({i, j, true, soft(pr.y_max_soft, j) ? slack_for(i, j) : -1});
      }
    }
  }
  L.slack_shift.resize(L.ns);
  for (int s = 0; s < L.ns; ++s) L.slack_shift[s] = s;
  if (pr.slack_mode == MpcSlackMode::kPerConstraint) {
    for (const auto& [key, s] : slack_of) {
      auto next = slack_of.find({key.first + 1, key.second});
      if (next != slack_of.end()) L.slack_shift[s] = next->second;
    }
  }
  return L;
}

int SparseSlot(const SparseMatrixd& m, int row, int col) {
  const int* inner = m.innerIndexPtr();
  const int begin = m.outerIndexPtr()[col];
  const int end = m.outerIndexPtr()[col + 1];
  const int* it = std::lower_bound(inner + begin, inner + end, row);
  if (it == inner + end || *it != row) {
    throw std::logic_error("SparseSlot: entry (" + std::to_string(row) + ", " +
                           std::to_string(col) + ") is not stored");
  }
  return static_cast<int>(it - inner);
}

std::vector<int> ShiftMap(const std::vector<std::array<int, 4>>& keys) {
  std::map<std::array<int, 4>, int> index;
  for (std::size_t k = 0; k < keys.size(); ++k)
    index.emplace(keys[k], static_cast<int>(k));
  std::vector<int> shift(keys.size());
  for (std::size_t k = 0; k < keys.size(); ++k) {
    std::array<int, 4> next = keys[k];
    ++next[1];
    auto it = index.find(next);
    shift[k] = it != index.end() ? it->second : static_cast<int>(k);
  }
  return shift;
}

std::vector<int> RowShiftMap(const MpcLayout& layout,
                             std::vector<std::array<int, 4>> keys, int slack_row) {
  for (const auto& row : layout.u_rows) keys.push_back({1, row.block, row.channel, 0});
  for (const auto& row : layout.du_rows) keys.push_back({2, row.block, row.channel, 0});
  for (const auto& row : layout.y_rows) {
    keys.push_back({3, row.stage, row.output, row.upper});
  }
  std::vector<int> shift = ShiftMap(keys);
  for (int s = 0; s < layout.ns; ++s) shift.push_back(slack_row + layout.slack_shift[s]);
  return shift;
}

bool SameModels(const std::vector<MpcStageModel>& models, const MpcStepData& data) {
  if (models.size() != data.models.size()) return false;
  for (std::size_t i = 0; i < models.size(); ++i) {
    if (!(models[i] == data.models[i])) return false;
  }
  return true;
}

void CopyModels(const MpcStepData& data, std::vector<MpcStageModel>* models) {
  for (std::size_t i = 0; i < models->size(); ++i) {
    (*models)[i].A = data.models[i].A;
    (*models)[i].Bu = data.models[i].Bu;
    (*models)[i].Bv = data.models[i].Bv;
    (*models)[i].C = data.models[i].C;
    (*models)[i].Dv = data.models[i].Dv;
  }
}

void CheckStepData(const char* builder, bool is_setup, const MpcProblem& problem,
                   const MpcStepData& data, std::size_t setup_models) {
  if (!is_setup)
    throw std::invalid_argument(std::string(builder) + ": Update before Setup");
  data.Validate(problem);
  if (data.models.size() != setup_models) {
    throw std::invalid_argument(
        std::string(builder) + ": " + std::to_string(data.models.size()) +
        " stage models, set up with " + std::to_string(setup_models));
  }
}

bool RefreshModels(const MpcStepData& data, std::vector<MpcStageModel>* models) {
  if (SameModels(*models, data)) return false;
  CopyModels(data, models);
  return true;
}

void MpcBuilderBase::Setup(const MpcProblem& problem, const MpcStepData& data) {
  problem.Validate();
  data.Validate(problem);
  problem_ = problem;
  layout_ = MakeLayout(problem);
  models_ = data.models;
  u_prev_ = data.u_prev;
  Build();
  is_setup_ = true;
  UpdateModelParts();
  UpdateVectorParts(data);
}

bool MpcBuilderBase::Update(const MpcStepData& data) {
  CheckStepData(name_, is_setup_, problem_, data, models_.size());
  const bool changed = RefreshModels(data, &models_);
  if (changed) UpdateModelParts();
  u_prev_ = data.u_prev;
  UpdateVectorParts(data);
  return changed;
}

void MpcBuilderBase::ExtractPlan(const Eigen::VectorXd& z, MpcPlan* plan) const {
  const MpcLayout& L = layout_;
  if (z.size() != qp_.n()) {
    throw std::invalid_argument(std::string(name_) + "::ExtractPlan: z has size " +
                                std::to_string(z.size()) + ", expected " +
                                std::to_string(qp_.n()));
  }
  plan->u.resize(L.nu, L.p);
  plan->du.resize(L.nu, L.p);
  plan->y.resize(L.ny, L.p);
  plan->slack.resize(L.ns);
  plan->du.setZero();
  ReadPlan(z, plan);
  for (int s = 0; s < L.ns; ++s) plan->slack(s) = z(slack_off_[s]);
  plan->max_slack = L.ns > 0 ? std::max(0.0, plan->slack.maxCoeff()) : 0.0;
  if (qp_.P.is_dense()) {
    pz_.noalias() = qp_.P.dense() * z;
  } else {
    pz_.noalias() = qp_.P.sparse() * z;
  }
  plan->cost = 0.5 * z.dot(pz_) + qp_.q.dot(z) + qp_.r;
}

void MpcBuilderBase::ShiftSolution(const Eigen::VectorXd& z, const Eigen::VectorXd& y,
                                   Eigen::VectorXd* z_next,
                                   Eigen::VectorXd* y_next) const {
  ShiftByMaps(qp_.n(), qp_.m(), var_shift_, row_shift_, z, y, z_next, y_next);
}

int MpcBuilderBase::SetRowOffsets(int first_bound_row) {
  row_u_ = first_bound_row;
  row_du_ = row_u_ + static_cast<int>(layout_.u_rows.size());
  row_y_ = row_du_ + static_cast<int>(layout_.du_rows.size());
  row_s_ = row_y_ + static_cast<int>(layout_.y_rows.size());
  return row_s_ + layout_.ns;
}

void MpcBuilderBase::StartQp(QpMatrix P, QpMatrix A) {
  qp_ = QpProblem{};
  qp_.name = "mpc_" + std::string(to_string(formulation()));
  qp_.q.setZero(A.cols());
  qp_.l.setZero(A.rows());
  qp_.u.setZero(A.rows());
  pz_.setZero(A.cols());
  qp_.P = std::move(P);
  qp_.A = std::move(A);
  for (int s = 0; s < layout_.ns; ++s) {
    qp_.l(row_s_ + s) = 0.0;
    qp_.u(row_s_ + s) = std::numeric_limits<double>::infinity();
  }
}

void MpcBuilderBase::SetShiftMaps(int n, bool repeat_last_move,
                                  std::vector<std::array<int, 4>> keys) {
  var_shift_.assign(n, -1);
  ShiftRuns(move_off_, layout_.nu, repeat_last_move);
  for (int s = 0; s < layout_.ns; ++s) {
    var_shift_[slack_off_[s]] = slack_off_[layout_.slack_shift[s]];
  }
  row_shift_ = RowShiftMap(layout_, std::move(keys), row_s_);
}

void MpcBuilderBase::ShiftRuns(const std::vector<int>& offsets, int width,
                               bool repeat_last) {
  const int runs = static_cast<int>(offsets.size());
  for (int k = 0; k < runs; ++k) {
    const int from = k + 1 < runs ? offsets[k + 1] : (repeat_last ? offsets[k] : -1);
    for (int j = 0; j < width; ++j) {
      var_shift_[offsets[k] + j] = from >= 0 ? from + j : -1;
    }
  }
}

}  // namespace mpc_internal

}  // namespace ampc
