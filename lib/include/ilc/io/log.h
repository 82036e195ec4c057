#pragma once
// Logs: uniformly sampled time series read from and written to files.
//
// A Log is a table of samples x columns (one row per sample instant), each
// column with a name and a unit, one of them designated as the time column
// (seconds, strictly increasing). Trial logs, simulation outputs and
// identification data all travel as Logs; ReadLog and WriteLog are the one
// place where the file formats are read and written.
//
// CSV format (extension .csv, any other extension that is not .mat):
//   # free comment lines are allowed before the header
//   t[s],q_1[rad],tau_1[N m]
//   0,0.1,-3.5
//   0.004,0.1001,-3.4
// - The header line holds the column names, comma separated, optional
//   spaces or tabs around each field. A unit is written in brackets after
//   the name: "q_1[rad]". A name without brackets has an empty unit.
// - Alternatively the units may be given on a second header line directly
//   after the names, starting with '#', with as many comma separated fields
//   as there are columns: "# s, rad, N m". When both are present for a
//   column they must agree. WriteLog always uses the bracket convention.
// - Then one line per sample; every field a decimal number (parsed with
//   std::from_chars, so independent of the locale). Blank lines are
//   skipped; '#' lines after the header block are errors. CR-LF endings are
//   accepted.
// - WriteLog writes the shortest decimal that reads back to the same double
//   (std::to_chars), so a CSV round trip is exact.
//
// MATLAB format (extension .mat, read with matio: v4, v5 and v7.3):
// - a 1x1 struct (e.g. `rec`) whose numeric fields are the columns, or
// - one numeric variable per column, or
// - one numeric matrix (samples x columns) plus a cell array of strings
//   named `names` or `columns` (and optionally `units`) naming its columns.
// Vectors may be rows or columns; a numeric n x k matrix field or variable
// with k > 1 becomes the columns <name>_1 .. <name>_k; 1x1 scalars,
// strings and other non-numeric entries are ignored. Columns come in the
// order the file lists its variables (v5: as written; v7.3/HDF5:
// alphabetically) unless a cell array of strings `ilc_columns` gives the
// order; units are read from a cell array `ilc_units` in the order of
// `ilc_columns`. WriteLog writes MATLAB v5 (MAT_FT_MAT5): one double
// column vector per column, then `ilc_columns` and `ilc_units`.

#include <Eigen/Core>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "ilc/core/filter.h"

namespace ilc {

/// A table of samples x columns with names, units and a time column.
/// Invariants (checked by the constructor and the mutators): names are
/// non-empty and unique, units has one entry per column, the time column
/// is one of the names.
class Log {
 public:
  /// An empty log: no columns, no samples.
  Log() = default;

  /// @param names        column names, size N, unique, non-empty.
  /// @param units        column units (e.g. "s", "rad", "N m"; "" if
  ///                     unknown), size N.
  /// @param data         samples x N values.
  /// @param time_column  name of the time column (seconds).
  /// @throws std::invalid_argument on size mismatch, empty or duplicate
  ///         names, or a time column that is not among the names.
  Log(std::vector<std::string> names, std::vector<std::string> units, Eigen::MatrixXd data,
      std::string time_column = "t");

  /// A log holding only a time column t_k = start + k * sample_time,
  /// k = 0 .. samples-1, unit "s"; add signals with AddColumn.
  /// @throws std::invalid_argument unless samples >= 1 and sample_time > 0.
  static Log WithUniformTime(Eigen::Index samples, double sample_time, double start = 0.0,
                             const std::string& time_column = "t");

  Eigen::Index NumSamples() const { return data_.rows(); }
  Eigen::Index NumColumns() const { return data_.cols(); }
  const std::vector<std::string>& names() const { return names_; }
  const std::vector<std::string>& units() const { return units_; }
  /// samples x columns, column j named names()[j].
  const Eigen::MatrixXd& data() const { return data_; }
  const std::string& time_column() const { return time_column_; }
  /// The file this log was read from ("" if built in memory); used in
  /// error messages.
  const std::string& source() const { return source_; }
  void set_source(std::string source) { source_ = std::move(source); }

  bool Has(const std::string& name) const;
  /// Index of column `name`.
  /// @throws std::invalid_argument "no column 'x' in log <source>;
  ///         available: t, q_1, ..." when absent.
  Eigen::Index ColumnIndex(const std::string& name) const;
  /// The samples of column `name` (a view into data()).
  /// @throws std::invalid_argument as ColumnIndex.
  Eigen::MatrixXd::ConstColXpr Column(const std::string& name) const;
  /// Unit of column `name`. @throws std::invalid_argument as ColumnIndex.
  const std::string& Unit(const std::string& name) const;
  /// The time column, seconds.
  Eigen::MatrixXd::ConstColXpr Time() const;
  /// Samples x names.size() matrix of the named columns, in that order.
  /// @throws std::invalid_argument as ColumnIndex.
  Eigen::MatrixXd Gather(const std::vector<std::string>& names) const;

  /// Sample time h = (t_{N-1} - t_0) / (N - 1), seconds (the mean step; for
  /// a log read by ReadLog every step equals it within the tolerance).
  /// @throws std::invalid_argument if the log has fewer than 2 samples.
  double SampleTime() const;

  /// Appends a column. @throws std::invalid_argument if `name` is empty or
  /// taken, or values.size() != NumSamples().
  void AddColumn(const std::string& name, const std::string& unit,
                 const Eigen::Ref<const Eigen::VectorXd>& values);
  /// Overwrites the samples of an existing column.
  /// @throws std::invalid_argument if absent or values.size() != NumSamples().
  void SetColumn(const std::string& name, const Eigen::Ref<const Eigen::VectorXd>& values);

 private:
  std::vector<std::string> names_;
  std::vector<std::string> units_;
  Eigen::MatrixXd data_;
  std::string time_column_;
  std::string source_;
};

/// How ReadLog turns a file into a Log. All column names in `columns`,
/// `rename`, `scale` and `units` are the names as they are in the file.
struct LogReadOptions {
  /// Columns to keep, in this order, after the time column (which is always
  /// kept and comes first). Empty: keep every column, in file order.
  std::vector<std::string> columns;

  /// New names: file name -> name in the Log (e.g. {"q_mot_deg_1", "q_1"}).
  std::map<std::string, std::string> rename;

  /// Factors applied to the values of a column after parsing, e.g.
  /// {"q_mot_deg_1", std::numbers::pi / 180} for degrees -> rad. Must be finite.
  std::map<std::string, double> scale;

  /// Units replacing those in the file (e.g. {"q_mot_deg_1", "rad"} with
  /// the scale above).
  std::map<std::string, std::string> units;

  /// Name of the time column in the file. If the file has no such column
  /// and `sample_time` > 0, a time column of this name, unit "s", with
  /// t_k = k * sample_time is created.
  std::string time_column = "t";

  /// s; only used when the file has no time column (see time_column).
  double sample_time = 0.0;

  /// Relative tolerance on every time step: |t_{k+1} - t_k - h| <= tol * h
  /// with h the median step (so a dropped sample shows as one step of 2h).
  /// The default accepts time stamps
  /// stored in single precision up to t ~ 100 s at 4 ms. Set to infinity
  /// to accept non-uniform (still strictly increasing) time.
  double sampling_tolerance = 1e-3;

  /// .mat only: the variable to read (a struct, or a numeric matrix named
  /// by a `names` cell array). Empty: detect (see the file comment).
  std::string mat_variable;

  /// False with a reason naming the field and the violated condition.
  bool IsValid(std::string* why) const;
};

/// Reads a log from `path`: MATLAB if the extension is .mat (any case),
/// CSV otherwise; selects, renames and scales columns as `options` says
/// and validates the result.
/// @throws std::invalid_argument if !options.IsValid().
/// @throws ilc::InputError naming the file, the line (CSV) and the column
///   for: an unreadable or empty file, no data rows, fewer than 2 samples,
///   rows with a wrong number of fields ("expected 43 fields, found 12"),
///   empty or non-numeric fields (quoting the text), NaN or Inf, empty or
///   duplicate column names, conflicting units, variables of different
///   lengths (naming both), a column requested by `options` that does not
///   exist (listing the available ones), a missing time column, time not
///   strictly increasing (naming both times), non-uniform sampling (naming
///   the step found and the one expected).
Log ReadLog(const std::filesystem::path& path, const LogReadOptions& options = {});

/// Writes `log` to `path` atomically (WriteFileAtomically: an existing file
/// is replaced only when the new one is complete): MATLAB v5 if the
/// extension is .mat, CSV otherwise (formats in the file comment).
/// @throws std::invalid_argument if the log is empty, holds NaN/Inf, or
///   has names/units that the format cannot hold (CSV: ',', '[', ']', '#'
///   at the start, line breaks, surrounding spaces; .mat: names must be
///   MATLAB identifiers, at most 63 characters, not ilc_columns/ilc_units).
/// @throws std::runtime_error naming the path if writing fails; the
///   previous file is then left untouched.
void WriteLog(const std::filesystem::path& path, const Log& log);

/// What must agree between two logs of the same experiment (or a log and
/// the trajectory a design was made for).
struct LogLayout {
  Eigen::Index samples = 0;
  double sample_time = 0.0;          ///< s
  std::vector<std::string> columns;  ///< names
  std::vector<std::string> units;    ///< same size as columns, or empty (unknown)
};

/// The layout of `log` (samples, SampleTime(), names, units).
/// @throws std::invalid_argument if the log has fewer than 2 samples.
LogLayout LayoutOf(const Log& log);

struct LogCompatibilityOptions {
  /// Relative tolerance on the sample time: |h_a - h_e| <= tol * h_e.
  double sample_time_tolerance = 1e-6;
  /// True: same column names in the same order. False: the actual log must
  /// contain every expected column (extra columns are allowed).
  bool exact_columns = true;
  /// Compare the units of common columns where both are known.
  bool check_units = true;
  bool IsValid(std::string* why) const;
};

/// Empty if `actual` matches `expected`, otherwise a message saying what
/// differs, e.g. "sample time 0.002 s, expected 0.004 s", "496 samples,
/// expected 500", "missing column 'q_2'", "column 'q_1' in deg, expected rad".
/// @throws std::invalid_argument if !options.IsValid().
std::string DescribeMismatch(const LogLayout& expected, const LogLayout& actual,
                             const LogCompatibilityOptions& options = {});

/// @throws ilc::InputError naming actual.source() and the differing column
///   (if any) when DescribeMismatch(expected, LayoutOf(actual)) is not empty.
void CheckCompatible(const LogLayout& expected, const Log& actual,
                     const LogCompatibilityOptions& options = {});
/// Same with the layout of `expected`.
void CheckCompatible(const Log& expected, const Log& actual,
                     const LogCompatibilityOptions& options = {});

/// How DecimateLog removes what the lower sample rate cannot represent.
///
/// Our choice (not scipy.signal.decimate's, whose IIR default is an
/// order-8 Chebyshev type I filter): a Butterworth low-pass (maximally flat,
/// no ripple on the signal band) of order `filter_order` with cutoff
///   f_c = cutoff_fraction * fs / (2 factor)   [Hz, fs = 1 / SampleTime()],
/// applied forward and backward (SosFilter::FiltFilt, scipy's sosfiltfilt):
/// zero phase, so decimated signals stay aligned with the time column, and
/// magnitude |H|^2 (-6 dB at f_c, 2 n x 20 dB per decade beyond it). The
/// same as, in scipy,
///   sos = butter(filter_order, cutoff_fraction / factor, output="sos")
///   y = sosfiltfilt(sos, x, axis=0)[::factor]
struct LogDecimationOptions {
  /// Butterworth order n, >= 1 (ceil(n / 2) second-order sections).
  int filter_order = 8;

  /// Cutoff as a fraction of the new Nyquist frequency fs / (2 factor), in
  /// (0, 1). At 0.8 an order-8 filter attenuates the new Nyquist
  /// frequency by 2 x 15.6 = 31 dB for large factors (2 x 17.0 dB at
  /// factor 4, 2 x 22.2 dB at factor 2, thanks to the bilinear warping).
  double cutoff_fraction = 0.8;

  /// Columns kept by slicing only, without filtering (counters, flags, mode
  /// numbers: filtering would invent values between them). Names as in the
  /// log. The time column is never filtered.
  std::vector<std::string> unfiltered_columns;

  /// End handling of the forward-backward filtering (default: odd extension
  /// by the filter's default pad length, as sosfiltfilt).
  FiltFiltOptions filtfilt;

  /// False with the field and the violated condition in *why.
  bool IsValid(std::string* why) const;
};

/// Decimates `log` by `factor`: every column except the time column and the
/// unfiltered ones is low-pass filtered as LogDecimationOptions describes,
/// then rows 0, factor, 2 factor, ... are kept (ceil(N / factor) samples,
/// sample time factor * h). Names, units, the time column and source() are
/// those of `log`; factor 1 returns the log unchanged. The log's sampling
/// is taken as uniform with h = SampleTime().
/// @throws std::invalid_argument if factor < 1, !options.IsValid(), an
///   unfiltered column is not in the log (listing the available ones), the
///   log has fewer than 2 samples, or it has no more samples than the
///   filter's padding needs (the message gives both numbers and suggests a
///   lower filter_order).
Log DecimateLog(const Log& log, int factor, const LogDecimationOptions& options = {});

}  // namespace ilc
