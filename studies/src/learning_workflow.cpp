#include "ilc/studies/learning_workflow.h"

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>
#include <stdexcept>
#include <system_error>

#include "design_config.h"
#include "ilc/core/errors.h"
#include "ilc/core/lti.h"
#include "ilc/io/output_folder.h"
#include "ilc/core/transfer_function.h"
#include "ilc/design/learning_filter.h"

namespace ilc::studies {

using namespace ::ilc::design;
namespace {

namespace fs = std::filesystem;

double Rms(const Eigen::Ref<const Eigen::VectorXd>& x) {
  return std::sqrt(x.squaredNorm() / static_cast<double>(x.size()));
}

// The trial log's samples, sampling and error columns against the design.
// @throws ilc::InputError naming the log and what differs.
void CheckTrialLog(const LearningDesign& design, const Log& trial_log) {
  LogLayout expected;
  expected.samples = design.samples;
  expected.sample_time = design.sample_time;
  for (const LearningChannelSpec& c : design.channels) expected.columns.push_back(c.error_column);
  LogCompatibilityOptions options;
  options.sample_time_tolerance = design.sampling_tolerance;
  options.exact_columns = false;
  options.check_units = false;
  if (trial_log.NumSamples() < 2) {
    throw InputError(
        {trial_log.source(), 0, ""},
        internal::Concat(trial_log.NumSamples(), " samples, expected ", design.samples));
  }
  CheckCompatible(expected, trial_log, options);
}

}  // namespace

Eigen::MatrixXd ExtractErrors(const LearningDesign& design, const Log& trial_log) {
  CheckTrialLog(design, trial_log);
  std::vector<std::string> columns;
  for (const LearningChannelSpec& c : design.channels) columns.push_back(c.error_column);
  Eigen::MatrixXd errors = trial_log.Gather(columns);
  for (std::size_t i = 0; i < design.channels.size(); ++i) {
    const auto col = static_cast<Eigen::Index>(i);
    if (!errors.col(col).allFinite()) {
      throw InputError({trial_log.source(), 0, design.channels[i].error_column},
                       "holds NaN or Inf");
    }
    errors.col(col) *= design.channels[i].error_sign;
  }
  return errors;
}

std::string UpdateSummary::BriefReport() const {
  std::ostringstream out;
  out.precision(4);
  for (std::size_t i = 0; i < channels.size(); ++i) {
    const auto k = static_cast<Eigen::Index>(i);
    out << "trial " << trial << " " << channels[i] << ": error rms " << error_rms(k)
        << ", peak-to-peak " << error_peak_to_peak(k) << "; next correction max |r| "
        << correction_max_abs(k) << ", change rms " << correction_change_rms(k) << "\n";
  }
  return out.str();
}

LearningState UpdateLearningState(const LearningDesign& design, const LearningState& previous,
                                  const Log& trial_log, UpdateSummary* summary) {
  const std::string mismatch = DescribeMismatch(design.Key(), previous.design);
  if (!mismatch.empty()) {
    throw InputError({"learning state", 0, "design"}, "belongs to another design: " + mismatch);
  }
  std::string why;
  if (!previous.IsValid(&why)) throw InputError({"learning state", 0, ""}, why);
  const Eigen::MatrixXd errors = ExtractErrors(design, trial_log);
  LearningState next;
  next.iteration = previous.iteration + 1;
  next.design = design.Key();
  next.corrections = design.law->Update(previous.corrections, errors);
  next.history = previous.history;
  LearningRecord record;
  record.iteration = previous.iteration;
  record.log = trial_log.source();
  record.warnings = design.warnings;
  UpdateSummary s;
  s.warnings = design.warnings;
  s.trial = previous.iteration;
  const auto c = static_cast<Eigen::Index>(design.channels.size());
  s.error_rms.resize(c);
  s.error_peak_to_peak.resize(c);
  s.correction_max_abs.resize(c);
  s.correction_change_rms.resize(c);
  for (Eigen::Index i = 0; i < c; ++i) {
    const std::string& name = design.channels[static_cast<std::size_t>(i)].name;
    s.channels.push_back(name);
    s.error_rms(i) = Rms(errors.col(i));
    s.error_peak_to_peak(i) = errors.col(i).maxCoeff() - errors.col(i).minCoeff();
    s.correction_max_abs(i) = next.corrections.col(i).cwiseAbs().maxCoeff();
    s.correction_change_rms(i) = Rms(next.corrections.col(i) - previous.corrections.col(i));
    record.error_rms[name] = s.error_rms(i);
    record.error_peak_to_peak[name] = s.error_peak_to_peak(i);
  }
  next.history.push_back(std::move(record));
  if (summary != nullptr) *summary = std::move(s);
  return next;
}

Log CorrectionsLog(const LearningDesign& design, const LearningState& state) {
  Log log = Log::WithUniformTime(design.samples, design.sample_time, 0.0, design.time_column);
  for (std::size_t i = 0; i < design.channels.size(); ++i) {
    log.AddColumn(design.channels[i].corrects, design.channels[i].unit,
                  state.corrections.col(static_cast<Eigen::Index>(i)));
  }
  return log;
}

LearningStateLaw::LearningStateLaw(const LearningDesign& design)
    : design_(design), state_(LearningState::Initial(design.Key())) {}

void LearningStateLaw::SetTrialLog(Log trial_log) { log_ = std::move(trial_log); }

design::LearningLawSummary LearningStateLaw::DoUpdate(
    const Eigen::Ref<const Eigen::MatrixXd>& /*u_j*/,
    const Eigen::Ref<const Eigen::MatrixXd>& /*e_j*/,
    const Eigen::Ref<const Eigen::MatrixXd>& /*y_j*/, Eigen::MatrixXd* u_next) {
  ILC_CHECK_ARGUMENT(log_.has_value(), "the `ilc update` law: no trial log given for trial ",
                     state_.iteration);
  state_ = UpdateLearningState(design_, state_, *log_);
  log_.reset();
  const Log corrections = CorrectionsLog(design_, state_);
  u_next->resize(design_.samples, inputs());
  for (std::size_t i = 0; i < design_.channels.size(); ++i) {
    u_next->col(static_cast<Eigen::Index>(i)) = corrections.Column(design_.channels[i].corrects);
  }
  design::LearningLawSummary s;
  s.status = design::LearningLawSummary::Status::kUpdated;
  return s;
}

UpdateSummary RunUpdate(const UpdateFiles& files) {
  std::error_code ec;
  // The corrections and the state of trial j+1 appear together or not at
  // all, and an --out folder that holds an input is refused.
  OutputFolder out(files.out, {files.design, files.log, files.state}, "--out");
  const LearningDesign design = LoadLearningDesign(files.design);
  LogReadOptions read;
  read.time_column = design.time_column;
  const Log trial_log = ReadLog(files.log, read);
  // The log is checked against the design (samples, sampling, columns)
  // before anything of the design's size is allocated.
  CheckTrialLog(design, trial_log);
  LearningState previous;
  if (files.state.empty() || !fs::exists(files.state, ec)) {
    previous = LearningState::Initial(design.Key());
  } else {
    previous = ReadLearningState(files.state);
    const std::string mismatch = DescribeMismatch(design.Key(), previous.design);
    if (!mismatch.empty()) {
      throw InputError({files.state.string(), 0, "design"},
                       "belongs to another design than " + files.design.string() + ": " + mismatch);
    }
  }
  UpdateSummary summary;
  const LearningState next = UpdateLearningState(design, previous, trial_log, &summary);
  WriteLog(out.Path("corrections.csv"), CorrectionsLog(design, next));
  WriteLearningState(out.Path("state.json"), next);
  out.Commit();
  return summary;
}

}  // namespace ilc::studies
