#pragma once

/// @file
/// Identification of an LPV model (paper eq. 27) from a log: the log is split into
/// segments of constant scheduling value ρ, one local model is fitted per distinct ρ
/// (FitLocalModel, jointly over all segments at that ρ), and the local models are
/// assembled into an LpvModel on a grid sorted by ρ.
///
/// The local models are discrete (the sample time of the log) in observer canonical
/// form, so all grid points share one state basis and the linear interpolation of
/// LpvModel interpolates the ARMAX coefficients. The continuous model of a grid point
/// is given where the ZOH conversion exists (UndiscretizeZoh); a model with an
/// eigenvalue on the closed negative real axis stays discrete only.

#include <optional>
#include <string>
#include <vector>

#include "ampc/core/systems/lpv_file.h"
#include "ampc/core/systems/lpv_model.h"
#include "ampc/identification/fit_local_model.h"
#include "ampc/identification/log_data.h"

namespace ampc {

/// A run of consecutive samples with one scheduling value.
struct ScheduleSegment {
  int begin = 0;                               ///< First sample index.
  int end = 0;                                 ///< One past the last sample index.
  double rho = 0.0;                            ///< Scheduling value ρ on the segment.
  bool used = false;                           ///< Long enough to be fitted.
  int samples() const { return end - begin; }  ///< end − begin.
};

/// Splits ρ (N samples) into maximal runs where |ρ_k − ρ_begin| ≤ tolerance.
/// @throws std::invalid_argument when tolerance < 0 or ρ is empty.
std::vector<ScheduleSegment> SplitBySchedule(const Eigen::VectorXd& rho,
                                             double tolerance);

/// The segments of one scheduling value.
struct ScheduleGroup {
  double rho = 0.0;           ///< ρ of the group (its first segment's).
  std::vector<int> segments;  ///< Indices into the segment list.
};

/// Marks the segments with at least `min_samples` samples as used and groups them by ρ
/// (values within `tolerance` are one), sorted by ρ.
std::vector<ScheduleGroup> GroupBySchedule(std::vector<ScheduleSegment>* segments,
                                           double tolerance, int min_samples);

/// Held-out data of one ρ for validation.
struct HeldOutSegment {
  double rho = 0.0;  ///< Scheduling value.
  IoSegment data;    ///< The last part of a segment of the log.
};

/// A log split into the part that is fitted and the held-out part.
struct LogSplit {
  LogData fit;                           ///< The log without the held-out samples.
  std::vector<HeldOutSegment> held_out;  ///< One per segment long enough to fit.
};

/// Holds out the last `fraction` of every segment of constant ρ with at least
/// `min_samples` samples whose held-out part would have at least `min_held_out` samples
/// (other segments stay whole in the fitted part); fraction 0 holds out nothing.
/// @throws std::invalid_argument when fraction is outside [0, 0.9].
LogSplit HoldOut(const LogData& log, double fraction, double tolerance, int min_samples,
                 int min_held_out = 1);

/// Options of IdentifyLpvModel.
struct LpvIdentificationSettings {
  FitSettings fit;  ///< Local model structure and solver options.
  /// Grid ρ values of the result, kg; empty: the distinct ρ values of the log. Values
  /// between identified ρ are interpolated (LpvModel interpolation of the coefficients);
  /// values outside the identified range are an error.
  std::vector<double> rho_grid;
  double rho_tolerance = 1e-6;   ///< ρ values closer than this are one value, kg, ≥ 0.
  int min_segment_samples = 50;  ///< Shorter segments are not fitted (≥ 2·order + 1).

  /// @throws std::invalid_argument naming the first bad field.
  void Validate() const;
};

/// One grid point of the identified LPV model.
struct IdentifiedPoint {
  double rho = 0.0;  ///< Grid value ρ.
  std::optional<LocalModelFit>
      fit;              ///< The fit, when ρ was identified (not interpolated).
  StateSpace discrete;  ///< The discrete local model (same as in the LpvModel).
  ContinuousConversion continuous;  ///< Its continuous model, where it exists.
  int segments = 0;                 ///< Segments of the log fitted at this ρ.
};

/// The result of IdentifyLpvModel.
struct LpvIdentificationResult {
  LpvModel model;                       ///< Discrete LPV model on the grid, named "rho".
  std::vector<IdentifiedPoint> points;  ///< One per grid point, increasing ρ.
  std::vector<ScheduleSegment> segments;  ///< The split of the log.
  FitSettings fit_settings;               ///< As used.
};

/// Identifies an LPV model from a log (see the file comment).
/// @throws InputError(log.file, …) when no segment is long enough to fit, or a
///         requested grid value lies outside the identified range of ρ.
/// @throws std::invalid_argument when the settings are invalid.
LpvIdentificationResult IdentifyLpvModel(const LogData& log,
                                         const LpvIdentificationSettings& settings = {});

/// The LPV model file (core/systems/lpv_file.h) of an identification: per grid point
/// the discrete model, its continuous model where it exists, the innovation gain K, a
/// zero operating point (the log's deviations are the model's variables) and the fit
/// figures ("samples", "segments", "parameters", and per output column NAME
/// "NAME.fit_percent", "NAME.residual_rms"); interpolated points say so in their note.
/// Input and output names are the log's columns.
LpvFile IdentifiedLpvFile(const LpvIdentificationResult& result, const LogData& log);

}  // namespace ampc
