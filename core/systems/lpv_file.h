#pragma once

/// @file
/// The LPV model file of docs/file-formats.md, "LPV model file" (written by `ampc
/// linearize` and `ampc identify`, read by the controllers): YAML with the scheduling
/// parameter's name and grid, the sample time, and per grid point the continuous and
/// discrete matrices A, B, C, D (as lists of rows), the operating point and, where
/// identified, fit figures. A point holds the continuous model, the discrete one, or both
/// (an identified model is discrete, its continuous form exists only where the matrix
/// logarithm does).
///
///     format: ampc-lpv-model
///     version: 2                             # 1 reads too (both models required)
///     parameter: rho
///     grid: [0.2, 0.3, 0.4]
///     ts: 0.01
///     source: "linearize --plant full"      # free text, optional
///     states: [x, theta0, ...]               # optional names
///     inputs: [tau_w]
///     outputs: [x, theta_cog]
///     points:
///       - rho: 0.2
///         x_op: [...]
///         u_op: [...]
///         continuous: {A: [[...], ...], B: [[...]], C: [[...]], D: [[...]]}
///         discrete: {A: ..., B: ..., C: ..., D: ...}   # either or both
///         innovation_gain: [[...]]           # optional, nx × ny (identified models)
///         note: "..."                        # optional free text
///         fit: {nrmse_x: 0.01}               # optional, any name → number
///
/// Numbers are written with the shortest decimal that reads back as the same double.
///
/// The files `ampc identify` wrote before this format (a `scheduling:` map instead of
/// `parameter:`, `operating_point: {x, u}`, nested fit records) are read too: their
/// models, operating points, innovation gains and per-output fit figures are kept.

#include <map>
#include <optional>
#include <ostream>
#include <string>
#include <vector>

#include <Eigen/Dense>

#include "ampc/core/systems/lpv_model.h"
#include "ampc/core/systems/state_space.h"

namespace ampc {

/// The version of the format WriteLpvFile writes (version 1 files read too).
inline constexpr int kLpvFileVersion = 2;

/// One grid point of an LPV model file.
struct LpvFilePoint {
  double rho = 0.0;                      ///< Scheduling parameter value.
  std::optional<StateSpace> continuous;  ///< Continuous-time model (ts = 0), if any.
  std::optional<StateSpace> discrete;    ///< Discrete model at the file's ts, if any.
  Eigen::VectorXd x_op;                  ///< Operating-point state (nx, may be empty).
  Eigen::VectorXd u_op;                  ///< Operating-point input (nu, may be empty).
  Eigen::MatrixXd innovation_gain;       ///< nx × ny predictor gain K, or empty.
  std::string note;                      ///< Free text (e.g. "interpolated"), or empty.
  std::map<std::string, double> fit;     ///< Fit figures by name (identified models).

  /// The model that is present (the discrete one when both are): for sizes.
  const StateSpace& any() const { return discrete ? *discrete : *continuous; }
};

/// The content of an LPV model file.
struct LpvFile {
  std::string parameter = "rho";     ///< Name of the scheduling parameter.
  double ts = 0.01;                  ///< Sample time of the discrete models, s, > 0.
  std::string source;                ///< Free-text provenance (may be empty).
  std::vector<std::string> states;   ///< State names (empty or nx).
  std::vector<std::string> inputs;   ///< Input names (empty or nu).
  std::vector<std::string> outputs;  ///< Output names (empty or ny).
  std::vector<LpvFilePoint> points;  ///< At least one, strictly increasing in rho.

  /// The discrete models as an LpvModel; a point with only a continuous model is
  /// discretized at ts (zero-order hold).
  LpvModel Discrete() const;
  /// The continuous models as an LpvModel.
  /// @throws std::invalid_argument naming the first point without a continuous model.
  LpvModel Continuous() const;
  /// True when every point has a continuous model.
  bool HasContinuous() const;
  /// True when every point has a discrete model.
  bool HasDiscrete() const;
  /// nx, nu, ny of the models (all points alike once Validate passed); 0 when empty.
  int nx() const { return points.empty() ? 0 : points.front().any().nx(); }
  /// Inputs of the models (0 when empty).
  int nu() const { return points.empty() ? 0 : points.front().any().nu(); }
  /// Outputs of the models (0 when empty).
  int ny() const { return points.empty() ? 0 : points.front().any().ny(); }
  /// Checks sizes (all points alike, names matching), the grid order, ts, the sample
  /// times of the models, and that every point has at least one model.
  /// @throws std::invalid_argument reading "FIELD: PROBLEM".
  void Validate() const;
};

/// Writes `file` as YAML to `out` (callers writing a file use
/// studies/engine/output_file.h's WriteFileAtomically around it).
/// @throws std::invalid_argument when file.Validate() fails.
void WriteLpvFile(std::ostream& out, const LpvFile& file);

/// The YAML text WriteLpvFile writes (numbers in the shortest form that reads back
/// exactly).
/// @throws std::invalid_argument when file.Validate() fails.
std::string LpvFileToYaml(const LpvFile& file);

/// Reads an LPV model file.
/// @throws InputError(path, field, problem) when it cannot be read, is not valid YAML,
///         misses a field, has a value of the wrong type or fails Validate().
LpvFile ReadLpvFile(const std::string& path);

/// Parses the YAML text of an LPV model file; `source` names it in errors.
/// @throws InputError(source, field, problem) as ReadLpvFile.
LpvFile ParseLpvFile(const std::string& yaml_text,
                     const std::string& source = "<string>");

}  // namespace ampc
