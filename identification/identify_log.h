#pragma once

/// @file
/// Identification of a logged experiment as `ampc identify` does it, in memory: the
/// excitation check, the hold-out split, the black- or grey-box LPV model from the
/// fitted part, its validation on the held-out part (the figures written into the
/// model's fit maps) and, for the black box, a scan over the model orders. Writing the
/// model file, the CSVs and the report is left to the caller.

#include <functional>
#include <iosfwd>
#include <optional>
#include <vector>

#include "ampc/core/systems/lpv_file.h"
#include "ampc/identification/detrend.h"
#include "ampc/identification/greybox_model.h"
#include "ampc/identification/log_data.h"
#include "ampc/identification/lpv_identification.h"
#include "ampc/identification/validation.h"

namespace ampc {

/// The model structure IdentifyLog fits.
enum class IdentifiedModelKind {
  kBlackBox,  ///< ARMAX per output (IdentifyLpvModel).
  kGreyBox,   ///< The virtual pendulum's physical parameters (IdentifyGreyBoxLpv).
};

/// Options of IdentifyLog.
struct IdentifyLogOptions {
  IdentifiedModelKind model = IdentifiedModelKind::kBlackBox;  ///< What is fitted.
  /// The black-box fit, the grid and the segmentation (rho_tolerance and
  /// min_segment_samples also split the log for the grey box).
  LpvIdentificationSettings settings;
  /// The grey-box fit (its known wheel radius and gravity, friction, iterations).
  GreyBoxSettings greybox;
  double validation_fraction = 0.3;  ///< Last part of every segment held out, [0, 0.9].
  int k_steps = 20;    ///< Horizon of the k-step validation, samples, ≥ 1.
  int burn_in = 100;   ///< Held-out samples not scored at the start, ≥ 0.
  int order_scan = 0;  ///< Black box: also fit orders 1..order_scan (0: no scan).
  /// Remove every input's and output's mean over each segment of constant ρ before
  /// fitting (RemoveSegmentMeans): for a log around an operating point away from zero.
  /// The means go into the identified points' fit maps as "operating_point.NAME".
  bool detrend = false;
  /// Called before each order of the scan (e.g. to stop on a signal by throwing).
  std::function<void()> checkpoint;
};

/// The validation figures of one output at one grid point, over its held-out runs.
struct OutputValidationSummary {
  double one_step_fit = 0.0;         ///< Sample-weighted mean one-step fit, %.
  double k_step_fit = 0.0;           ///< Sample-weighted mean k-step fit, %.
  double max_autocorrelation = 0.0;  ///< Sample-weighted mean of max |r_τ|.
  double residual_rms = 0.0;         ///< Sample-weighted mean one-step residual RMS.
  double bound = 0.0;                ///< The whiteness bound of the last run.
  int lags_outside = 0;              ///< Lags outside the bound, summed over the runs.
  bool white = true;                 ///< Every run passed the whiteness test.
};

/// The validation of one identified grid point on the held-out data at its ρ.
struct PointValidation {
  double rho = 0.0;                              ///< Grid value, kg.
  std::vector<ValidationResult> runs;            ///< One per held-out segment at ρ.
  std::vector<OutputValidationSummary> outputs;  ///< One per output, over the runs.
};

/// One black-box order of the order scan: the fit and held-out figures, means over
/// the identified points and outputs (held-out ones weighted by samples).
struct OrderScanRow {
  int order = 0;                   ///< Model order per output.
  int parameters = 0;              ///< Parameters per output.
  double fit = 0.0;                ///< One-step fit % on the fitted data.
  double residual = 0.0;           ///< RMS of the one-step residuals on the fitted data.
  double one_step = 0.0;           ///< Held-out one-step fit %.
  double k_step = 0.0;             ///< Held-out k-step fit %.
  double held_out_residual = 0.0;  ///< Held-out one-step residual RMS.
  int lags_outside = 0;  ///< Held-out residual autocorrelation lags outside the bound.
};

/// What IdentifyLog found.
struct LogIdentification {
  LogSplit split;  ///< The fitted part of the log and the held-out segments.
  /// The model file: the fit and validation figures in its points' fit maps, the
  /// samples fitted and held out in its source.
  LpvFile file;
  std::optional<LpvIdentificationResult> blackbox;  ///< The black-box fit, if fitted.
  std::optional<GreyBoxLpvResult> greybox;          ///< The grey-box fit, if fitted.
  std::vector<PointValidation> validation;  ///< Identified points with held-out data.
  int identified_points = 0;             ///< Grid points identified (not interpolated).
  std::vector<OrderScanRow> order_scan;  ///< Orders 1..order_scan (black box).
  double rho_tolerance = 0.0;  ///< ρ values closer than this are one value, kg (as used).
  std::vector<SegmentMeans> means;  ///< The means removed (options.detrend), else empty.
};

/// Checks that every input moves on every segment that is fitted (a constant input
/// identifies nothing).
/// @throws InputError(log.file, input column, "is constant on t = [...] ...").
void CheckExcitation(const LogData& log, double tolerance, int min_segment);

/// Validates every identified point of `file` (discrete, with an innovation gain) on
/// the held-out segments of `split` within `tolerance` of its ρ, and writes the
/// figures into the point's fit map ("validation.samples", "validation.k_steps",
/// "NAME.validation.one_step_fit", "….k_step_fit", "….max_autocorrelation",
/// "….white"). Points without held-out data are left out of the result.
std::vector<PointValidation> ValidateLpvFile(LpvFile* file, const LogSplit& split,
                                             double tolerance, int k_steps,
                                             int burn_in = 100);

/// Fits black-box orders 1..max_order on the fitted part of `split` (the grid of the
/// log, `base` otherwise) and validates each on the held-out part.
std::vector<OrderScanRow> ScanOrders(const LogSplit& split,
                                     const LpvIdentificationSettings& base, int max_order,
                                     int k_steps, int burn_in = 100,
                                     const std::function<void()>& checkpoint = {});

/// Identifies `log` (see the file comment); a grey box needs a log of one input (the
/// wheel torque) and two outputs (position, lean angle).
/// @throws InputError(log.file, …) for an input that does not move, a grey-box point
///         whose parameters are not identifiable or more than 20 % uncertain, and
///         what IdentifyLpvModel and IdentifyGreyBoxLpv throw.
/// @throws std::invalid_argument for invalid options.
LogIdentification IdentifyLog(const LogData& log, const IdentifyLogOptions& options);

/// Writes the held-out predictions as CSV (rho, output, k, y, one_step, k_step), one
/// row per sample of each held-out segment and output.
void WriteValidationCsv(std::ostream& os, const LogIdentification& result);

/// Writes the order scan as CSV (for scripts/plot_order_scan.py).
void WriteOrderScanCsv(std::ostream& os, const std::vector<OrderScanRow>& rows,
                       int k_steps);

}  // namespace ampc
