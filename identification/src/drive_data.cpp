#include "ilc/identification/drive_data.h"

#include <cmath>

#include "ilc/core/errors.h"

namespace ilc::identification {

void ValidateDriveData(const DriveData& data, int num_outputs, int min_samples) {
  const std::string who =
      data.name.empty() ? std::string("data") : ::ilc::internal::Concat("data '", data.name, "'");
  ILC_CHECK_ARGUMENT(data.sample_time > 0.0 && std::isfinite(data.sample_time), who,
                     ": sample time must be finite and > 0 s, got ", data.sample_time);
  const Eigen::Index n = data.input.size();
  ILC_CHECK_ARGUMENT(data.outputs.rows() == n && data.outputs.cols() == num_outputs, who,
                     ": outputs must be ", n, " x ", num_outputs, " (samples x model outputs), got ",
                     data.outputs.rows(), " x ", data.outputs.cols());
  ILC_CHECK_ARGUMENT(n >= min_samples, who, ": too short, ", n, " samples; at least ",
                     min_samples, " are needed");
  for (Eigen::Index k = 0; k < n; ++k) {
    ILC_CHECK_ARGUMENT(std::isfinite(data.input[k]), who, ": input sample ", k, " is not finite (",
                       data.input[k], ")");
    for (Eigen::Index c = 0; c < num_outputs; ++c) {
      ILC_CHECK_ARGUMENT(std::isfinite(data.outputs(k, c)), who, ": output ", c, " sample ", k,
                         " is not finite (", data.outputs(k, c), ")");
    }
  }
  const double range = data.input.maxCoeff() - data.input.minCoeff();
  ILC_CHECK_ARGUMENT(range > 0.0, who, ": the input is constant (", data.input[0],
                     " in all ", n, " samples); the experiment must excite the drive");
}

std::vector<ChannelFit> ComputeFit(const Eigen::Ref<const Eigen::MatrixXd>& measured,
                                   const Eigen::Ref<const Eigen::MatrixXd>& simulated,
                                   const std::vector<std::string>& names) {
  ILC_CHECK_ARGUMENT(measured.rows() == simulated.rows() && measured.cols() == simulated.cols(),
                     "ComputeFit: measured is ", measured.rows(), " x ", measured.cols(),
                     " but simulated is ", simulated.rows(), " x ", simulated.cols());
  ILC_CHECK_ARGUMENT(names.empty() || static_cast<Eigen::Index>(names.size()) == measured.cols(),
                     "ComputeFit: ", names.size(), " names for ", measured.cols(), " channels");
  ILC_CHECK_ARGUMENT(measured.rows() > 0, "ComputeFit: no samples");
  std::vector<ChannelFit> out;
  for (Eigen::Index c = 0; c < measured.cols(); ++c) {
    ChannelFit f;
    f.channel = names.empty() ? ::ilc::internal::Concat("y", c) : names[static_cast<std::size_t>(c)];
    const double err = (measured.col(c) - simulated.col(c)).norm();
    const double spread = (measured.col(c).array() - measured.col(c).mean()).matrix().norm();
    const double size = measured.col(c).norm();
    f.rms_error = err / std::sqrt(static_cast<double>(measured.rows()));
    f.nrmse = spread > 0.0 ? err / spread : (err > 0.0 ? INFINITY : 0.0);
    f.relative_error_percent = size > 0.0 ? 100.0 * err / size : (err > 0.0 ? INFINITY : 0.0);
    out.push_back(f);
  }
  return out;
}

}  // namespace ilc::identification
