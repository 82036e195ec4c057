#include <cmath>
#include <string>
#include <vector>

#include "ilc/core/errors.h"
#include "ilc/core/filter.h"
#include "ilc/io/log.h"
#include "log_internal.h"

namespace ilc {

bool LogDecimationOptions::IsValid(std::string* why) const {
  auto fail = [why](const std::string& text) {
    if (why != nullptr) *why = text;
    return false;
  };
  if (filter_order < 1) {
    return fail("filter_order = " + std::to_string(filter_order) + " must be >= 1");
  }
  if (!(cutoff_fraction > 0.0 && cutoff_fraction < 1.0)) {
    return fail("cutoff_fraction = " + std::to_string(cutoff_fraction) + " must be in (0, 1)");
  }
  std::string filtfilt_why;
  if (!filtfilt.IsValid(&filtfilt_why)) return fail("filtfilt: " + filtfilt_why);
  return true;
}

Log DecimateLog(const Log& log, int factor, const LogDecimationOptions& options) {
  std::string why;
  ILC_CHECK_ARGUMENT(options.IsValid(&why), "DecimateLog: ", why);
  ILC_CHECK_ARGUMENT(factor >= 1, "DecimateLog: factor = ", factor, " must be >= 1");
  const std::string source = log.source().empty() ? std::string("(in memory)") : log.source();
  const Eigen::Index n = log.NumSamples();
  ILC_CHECK_ARGUMENT(n >= 2, "DecimateLog: log ", source, " has ", n,
                     " samples; at least 2 are needed");
  std::vector<bool> filtered(static_cast<std::size_t>(log.NumColumns()), true);
  filtered[static_cast<std::size_t>(log.ColumnIndex(log.time_column()))] = false;
  for (const std::string& name : options.unfiltered_columns) {
    ILC_CHECK_ARGUMENT(log.Has(name), "DecimateLog: unfiltered column '", name, "' is not in log ",
                       source, "; available: ", log_internal::JoinNames(log.names()));
    filtered[static_cast<std::size_t>(log.ColumnIndex(name))] = false;
  }
  if (factor == 1) return log;

  const double sample_rate = 1.0 / log.SampleTime();
  const double cutoff = options.cutoff_fraction * sample_rate / (2.0 * factor);
  const SosFilter filter = ButterworthLowPass(options.filter_order, cutoff, sample_rate);
  const int pad =
      options.filtfilt.pad_length >= 0 ? options.filtfilt.pad_length : filter.DefaultPadLength();
  ILC_CHECK_ARGUMENT(options.filtfilt.pad_type == PadType::kNone || n > pad, "DecimateLog: log ",
                     source, " has ", n, " samples; the order-", options.filter_order,
                     " anti-alias filter pads ", pad,
                     " samples at each end and needs more (use a lower filter_order)");

  std::vector<Eigen::Index> columns;
  for (Eigen::Index j = 0; j < log.NumColumns(); ++j) {
    if (filtered[static_cast<std::size_t>(j)]) columns.push_back(j);
  }
  // All filtered columns in one call: the filter runs column by column.
  const Eigen::MatrixXd smooth =
      columns.empty() ? Eigen::MatrixXd()
                      : filter.FiltFilt(log.data()(Eigen::all, columns), options.filtfilt);

  const Eigen::Index m = (n + factor - 1) / factor;
  const auto rows = Eigen::seqN(0, m, factor);
  Eigen::MatrixXd data(m, log.NumColumns());
  for (Eigen::Index j = 0, k = 0; j < log.NumColumns(); ++j) {
    if (filtered[static_cast<std::size_t>(j)]) {
      data.col(j) = smooth(rows, k++);
    } else {
      data.col(j) = log.data()(rows, j);
    }
  }
  Log result(log.names(), log.units(), std::move(data), log.time_column());
  result.set_source(log.source());
  return result;
}

}  // namespace ilc
