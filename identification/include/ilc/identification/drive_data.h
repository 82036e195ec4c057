#pragma once
// One experiment for drive identification, and fit metrics.

#include <Eigen/Core>
#include <string>
#include <vector>

namespace ilc::identification {

/// Measured input and outputs of one experiment, uniformly sampled.
struct DriveData {
  /// Where the data came from (a log file name), used in messages.
  std::string name;

  /// Sample time Ts, s, > 0.
  double sample_time = 0.0;

  /// Measured input, n samples: the drive torque (N m or N) or a controller
  /// output proportional to it (then identify the model's `gain`).
  Eigen::VectorXd input;

  /// Measured outputs, n x NumOutputs(model), in the model's output order
  /// (see OutputNames): positions in rad or m.
  Eigen::MatrixXd outputs;

  Eigen::Index samples() const { return input.size(); }
};

/// Checks that `data` fits a model with `num_outputs` outputs: Ts > 0,
/// outputs n x num_outputs, n >= min_samples, every value finite, and the
/// input not constant (an experiment without excitation identifies
/// nothing).
/// @throws std::invalid_argument naming data.name, the sample or column and
///         what was expected.
void ValidateDriveData(const DriveData& data, int num_outputs, int min_samples);

/// Fit of one output channel, simulated (or predicted) y_hat against
/// measured y over n samples:
///   rms_error = sqrt(mean((y - y_hat)^2)), unit of y;
///   nrmse = ||y - y_hat|| / ||y - mean(y)||, dimensionless (0 is a perfect
///     fit; 1 is no better than the mean; "fit %" = 100 (1 - nrmse));
///   relative_error_percent = 100 ||y - y_hat|| / ||y||.
struct ChannelFit {
  std::string channel;
  double rms_error = 0.0;
  double nrmse = 0.0;
  double relative_error_percent = 0.0;
};

/// ChannelFit of every column of measured vs simulated (both n x p), named by
/// `names` (p entries, or empty for "y0", "y1", ...).
/// @throws std::invalid_argument on size mismatches.
std::vector<ChannelFit> ComputeFit(const Eigen::Ref<const Eigen::MatrixXd>& measured,
                                   const Eigen::Ref<const Eigen::MatrixXd>& simulated,
                                   const std::vector<std::string>& names = {});

}  // namespace ilc::identification
