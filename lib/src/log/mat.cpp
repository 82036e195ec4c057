// MATLAB logs through matio: reading v4/v5/v7.3, writing v5.

#include <matio.h>

#include <cctype>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <map>
#include <memory>
#include <random>
#include <sstream>
#include <system_error>

#include "ilc/io/atomic_file.h"
#include "ilc/core/errors.h"
#include "log_internal.h"

namespace ilc::log_internal {

namespace {

struct MatCloser {
  void operator()(mat_t* mat) const { Mat_Close(mat); }
};
struct VarFreer {
  void operator()(matvar_t* var) const { Mat_VarFree(var); }
};
using MatPtr = std::unique_ptr<mat_t, MatCloser>;
using VarPtr = std::unique_ptr<matvar_t, VarFreer>;

std::size_t Elements(const matvar_t* var) {
  std::size_t n = 1;
  for (int d = 0; d < var->rank; ++d) n *= var->dims[d];
  return n;
}

bool IsNumeric(const matvar_t* var) {
  switch (var->class_type) {
    case MAT_C_DOUBLE:
    case MAT_C_SINGLE:
    case MAT_C_INT8:
    case MAT_C_UINT8:
    case MAT_C_INT16:
    case MAT_C_UINT16:
    case MAT_C_INT32:
    case MAT_C_UINT32:
    case MAT_C_INT64:
    case MAT_C_UINT64:
      return var->data != nullptr && var->isComplex == 0;
    default:
      return false;
  }
}

// Element i of a numeric variable as double.
template <typename T>
double At(const matvar_t* var, std::size_t i) {
  return static_cast<double>(static_cast<const T*>(var->data)[i]);
}

double Value(const matvar_t* var, std::size_t i) {
  switch (var->data_type) {
    case MAT_T_DOUBLE:
      return At<double>(var, i);
    case MAT_T_SINGLE:
      return At<float>(var, i);
    case MAT_T_INT8:
      return At<std::int8_t>(var, i);
    case MAT_T_UINT8:
      return At<std::uint8_t>(var, i);
    case MAT_T_INT16:
      return At<std::int16_t>(var, i);
    case MAT_T_UINT16:
      return At<std::uint16_t>(var, i);
    case MAT_T_INT32:
      return At<std::int32_t>(var, i);
    case MAT_T_UINT32:
      return At<std::uint32_t>(var, i);
    case MAT_T_INT64:
      return At<std::int64_t>(var, i);
    case MAT_T_UINT64:
      return At<std::uint64_t>(var, i);
    default:
      return std::nan("");
  }
}

bool ReadString(const matvar_t* var, std::string* out) {
  if (var == nullptr || var->class_type != MAT_C_CHAR) return false;
  out->clear();
  const std::size_t n = Elements(var);
  if (n == 0 || var->data == nullptr) return true;
  if (var->data_size == 1) {
    out->assign(static_cast<const char*>(var->data), n);
  } else if (var->data_size == 2) {
    const auto* chars = static_cast<const std::uint16_t*>(var->data);
    for (std::size_t i = 0; i < n; ++i) out->push_back(chars[i] < 128 ? char(chars[i]) : '?');
  } else {
    return false;
  }
  return true;
}

// The strings of a cell array, or false if it is not a cell of strings.
bool ReadStrings(matvar_t* cell, std::vector<std::string>* out) {
  if (cell == nullptr || cell->class_type != MAT_C_CELL) return false;
  out->clear();
  const std::size_t n = Elements(cell);
  for (std::size_t i = 0; i < n; ++i) {
    std::string s;
    if (!ReadString(Mat_VarGetCell(cell, static_cast<int>(i)), &s)) return false;
    out->push_back(std::move(s));
  }
  return true;
}

// Collects columns of equal length, remembering which variable gave the
// length, so that a mismatch names both.
class ColumnCollector {
 public:
  ColumnCollector(std::string file, std::string prefix)
      : file_(std::move(file)), prefix_(std::move(prefix)) {}

  // Adds the numeric entry `var` named `name`; ignores others and scalars.
  void Add(const std::string& name, const matvar_t* var) {
    if (var == nullptr || !IsNumeric(var) || var->rank != 2) return;
    const std::size_t rows = var->dims[0], cols = var->dims[1];
    if (rows * cols <= 1) return;
    const bool vector = rows == 1 || cols == 1;
    const std::size_t samples = vector ? rows * cols : rows;
    const std::string what = prefix_ + name;
    if (reference_.empty()) {
      reference_ = what;
      samples_ = samples;
    } else if (samples != samples_) {
      throw InputError({file_, 0, name}, "variable '" + what + "' has " + std::to_string(samples) +
                                             " samples (rows) but '" + reference_ + "' has " +
                                             std::to_string(samples_));
    }
    const std::size_t count = vector ? 1 : cols;
    for (std::size_t c = 0; c < count; ++c) {
      const std::string column = vector ? name : name + "_" + std::to_string(c + 1);
      std::vector<double> values(samples);
      for (std::size_t k = 0; k < samples; ++k) {
        const double x = Value(var, c * rows + k);
        if (!std::isfinite(x)) {
          std::ostringstream text;
          text << x;
          throw InputError({file_, 0, column}, "not a finite number at sample " +
                                                   std::to_string(k + 1) + ": " + text.str());
        }
        values[k] = x;
      }
      names_.push_back(column);
      columns_.push_back(std::move(values));
    }
  }

  RawTable Finish() {
    if (names_.empty()) {
      throw InputError({file_, 0, ""}, "no numeric vectors (columns) found" +
                                           (prefix_.empty() ? std::string() : " in " + prefix_));
    }
    RawTable raw;
    raw.data.resize(static_cast<Eigen::Index>(samples_), static_cast<Eigen::Index>(names_.size()));
    std::map<std::string, std::size_t> seen;
    for (std::size_t j = 0; j < names_.size(); ++j) {
      const auto [it, fresh] = seen.emplace(names_[j], j);
      if (!fresh) throw InputError({file_, 0, names_[j]}, "duplicate column name");
      raw.data.col(static_cast<Eigen::Index>(j)) = Eigen::Map<const Eigen::VectorXd>(
          columns_[j].data(), static_cast<Eigen::Index>(samples_));
    }
    raw.names = names_;
    raw.units.assign(names_.size(), "");
    return raw;
  }

 private:
  std::string file_, prefix_;
  std::string reference_;
  std::size_t samples_ = 0;
  std::vector<std::string> names_;
  std::vector<std::vector<double>> columns_;
};

// Units from cell arrays `units_of` (names in `names_of`, or the columns in
// order if names_of is null).
void ApplyUnits(const std::string& file, const std::vector<std::string>* names_of,
                const std::vector<std::string>& units_of, RawTable* raw) {
  if (names_of == nullptr) {
    if (units_of.size() != raw->names.size()) {
      throw InputError({file, 0, "units"}, "has " + std::to_string(units_of.size()) +
                                               " entries, expected " +
                                               std::to_string(raw->names.size()));
    }
    raw->units = units_of;
    return;
  }
  if (names_of->size() != units_of.size()) {
    throw InputError({file, 0, "ilc_units"}, "has " + std::to_string(units_of.size()) +
                                                 " entries but ilc_columns has " +
                                                 std::to_string(names_of->size()));
  }
  for (std::size_t i = 0; i < names_of->size(); ++i) {
    for (std::size_t j = 0; j < raw->names.size(); ++j) {
      if (raw->names[j] == (*names_of)[i]) raw->units[j] = units_of[i];
    }
  }
}

// Puts the columns listed in `order` first, in that order (v7.3 files list
// their variables alphabetically, not in the order they were written).
void OrderColumns(const std::vector<std::string>& order, RawTable* raw) {
  std::vector<Eigen::Index> permutation;
  std::vector<bool> used(raw->names.size(), false);
  for (const std::string& name : order) {
    for (std::size_t j = 0; j < raw->names.size(); ++j) {
      if (!used[j] && raw->names[j] == name) {
        permutation.push_back(static_cast<Eigen::Index>(j));
        used[j] = true;
      }
    }
  }
  for (std::size_t j = 0; j < raw->names.size(); ++j) {
    if (!used[j]) permutation.push_back(static_cast<Eigen::Index>(j));
  }
  RawTable ordered;
  ordered.data.resize(raw->data.rows(), raw->data.cols());
  for (std::size_t j = 0; j < permutation.size(); ++j) {
    const auto src = static_cast<std::size_t>(permutation[j]);
    ordered.names.push_back(raw->names[src]);
    ordered.units.push_back(raw->units[src]);
    ordered.data.col(static_cast<Eigen::Index>(j)) = raw->data.col(permutation[j]);
  }
  ordered.lines = std::move(raw->lines);
  *raw = std::move(ordered);
}

matvar_t* Find(const std::vector<VarPtr>& vars, const std::string& name) {
  for (const VarPtr& v : vars) {
    if (v->name != nullptr && name == v->name) return v.get();
  }
  return nullptr;
}

std::vector<std::string> NamesOf(const std::vector<VarPtr>& vars) {
  std::vector<std::string> names;
  for (const VarPtr& v : vars) names.emplace_back(v->name != nullptr ? v->name : "");
  return names;
}

RawTable ReadStruct(const std::string& file, matvar_t* s) {
  if (Elements(s) != 1) {
    throw InputError({file, 0, s->name}, "struct array of " + std::to_string(Elements(s)) +
                                             " elements; expected a 1x1 struct");
  }
  ColumnCollector collector(file, std::string(s->name) + ".");
  const unsigned fields = Mat_VarGetNumberOfFields(s);
  char* const* names = Mat_VarGetStructFieldnames(s);
  for (unsigned f = 0; f < fields; ++f) {
    collector.Add(names[f], Mat_VarGetStructFieldByIndex(s, f, 0));
  }
  return collector.Finish();
}

RawTable ReadMatrix(const std::string& file, const std::vector<VarPtr>& vars, matvar_t* m) {
  std::vector<std::string> names, units;
  matvar_t* names_var = Find(vars, "names");
  if (names_var == nullptr) names_var = Find(vars, "columns");
  if (!ReadStrings(names_var, &names)) {
    throw InputError({file, 0, m->name},
                     "a matrix log needs a cell array of strings 'names' or 'columns' naming its "
                     "columns");
  }
  if (m->rank != 2 || names.size() != m->dims[1]) {
    throw InputError({file, 0, names_var->name},
                     "has " + std::to_string(names.size()) + " names but matrix '" + m->name +
                         "' has " + std::to_string(m->rank == 2 ? m->dims[1] : 0) + " columns");
  }
  const std::size_t rows = m->dims[0];
  if (rows < 2) {
    throw InputError({file, 0, m->name},
                     "needs at least 2 samples (rows), found " + std::to_string(rows));
  }
  ColumnCollector collector(file, "");
  for (std::size_t j = 0; j < names.size(); ++j) {
    // Column j of the matrix as a shallow n x 1 variable.
    matvar_t column = *m;
    std::size_t dims[2] = {rows, 1};
    column.dims = dims;
    column.data = static_cast<char*>(m->data) + j * rows * static_cast<std::size_t>(m->data_size);
    collector.Add(names[j], &column);
  }
  RawTable raw = collector.Finish();
  if (ReadStrings(Find(vars, "units"), &units)) ApplyUnits(file, nullptr, units, &raw);
  return raw;
}

}  // namespace

RawTable ReadMat(const std::string& file, const std::string& variable) {
  MatPtr mat(Mat_Open(file.c_str(), MAT_ACC_RDONLY));
  if (!mat) throw InputError({file, 0, ""}, "not a MATLAB file (matio cannot open it)");
  std::vector<VarPtr> vars;
  while (matvar_t* var = Mat_VarReadNext(mat.get())) vars.emplace_back(var);
  if (vars.empty()) throw InputError({file, 0, ""}, "empty file: no variables");

  if (!variable.empty()) {
    matvar_t* chosen = Find(vars, variable);
    if (chosen == nullptr) {
      throw InputError({file, 0, variable},
                       "no such variable; available: " + JoinNames(NamesOf(vars)));
    }
    if (chosen->class_type == MAT_C_STRUCT) return ReadStruct(file, chosen);
    if (IsNumeric(chosen)) return ReadMatrix(file, vars, chosen);
    throw InputError({file, 0, variable}, "expected a struct or a numeric matrix");
  }

  std::vector<matvar_t*> structs, matrices;
  for (const VarPtr& v : vars) {
    if (v->class_type == MAT_C_STRUCT) structs.push_back(v.get());
    if (IsNumeric(v.get()) && v->rank == 2 && v->dims[0] > 1 && v->dims[1] > 1) {
      matrices.push_back(v.get());
    }
  }
  if (structs.size() == 1) return ReadStruct(file, structs.front());
  if (structs.size() > 1) {
    std::vector<std::string> names;
    for (const matvar_t* s : structs) names.emplace_back(s->name);
    throw InputError({file, 0, ""}, "several structs (" + JoinNames(names) +
                                        "); choose one with LogReadOptions::mat_variable");
  }
  const bool named_matrix = Find(vars, "names") != nullptr || Find(vars, "columns") != nullptr;
  if (named_matrix && matrices.size() == 1) return ReadMatrix(file, vars, matrices.front());

  ColumnCollector collector(file, "");
  for (const VarPtr& v : vars) collector.Add(v->name, v.get());
  RawTable raw = collector.Finish();
  std::vector<std::string> names, units;
  const bool have_order = ReadStrings(Find(vars, "ilc_columns"), &names);
  if (ReadStrings(Find(vars, "ilc_units"), &units)) {
    if (!have_order) names = raw.names;
    ApplyUnits(file, &names, units, &raw);
  }
  if (have_order) OrderColumns(names, &raw);
  return raw;
}

// ---------------------------------------------------------------- writing

namespace {

bool IsMatlabIdentifier(const std::string& name) {
  if (name.empty() || name.size() > 63 || !std::isalpha(static_cast<unsigned char>(name[0]))) {
    return false;
  }
  for (const char c : name) {
    if (!std::isalnum(static_cast<unsigned char>(c)) && c != '_') return false;
  }
  return true;
}

// A temporary file removed when this goes out of scope.
class TemporaryFile {
 public:
  TemporaryFile() {
    std::random_device device;
    std::ostringstream name;
    name << "ilc_log_" << std::hex << device() << device() << ".mat";
    path_ = std::filesystem::temp_directory_path() / name.str();
  }
  ~TemporaryFile() {
    std::error_code ec;
    std::filesystem::remove(path_, ec);
  }
  TemporaryFile(const TemporaryFile&) = delete;
  TemporaryFile& operator=(const TemporaryFile&) = delete;
  const std::filesystem::path& path() const { return path_; }

 private:
  std::filesystem::path path_;
};

VarPtr StringCell(const char* name, const std::vector<std::string>& strings) {
  std::size_t dims[2] = {1, strings.size()};
  VarPtr cell(Mat_VarCreate(name, MAT_C_CELL, MAT_T_CELL, 2, dims, nullptr, 0));
  if (!cell) throw std::runtime_error("matio cannot create the cell array " + std::string(name));
  for (std::size_t i = 0; i < strings.size(); ++i) {
    std::size_t sdims[2] = {1, strings[i].size()};
    matvar_t* s =
        Mat_VarCreate(nullptr, MAT_C_CHAR, MAT_T_UINT8, 2, sdims,
                      strings[i].empty() ? nullptr : const_cast<char*>(strings[i].data()), 0);
    if (s == nullptr) throw std::runtime_error("matio cannot create a string");
    Mat_VarSetCell(cell.get(), static_cast<int>(i), s);
  }
  return cell;
}

}  // namespace

void WriteMat(const std::filesystem::path& path, const Log& log) {
  const auto& names = log.names();
  for (const std::string& name : names) {
    ILC_CHECK_ARGUMENT(IsMatlabIdentifier(name), "WriteLog(", path.string(), "): column name '",
                       name,
                       "' is not a MATLAB identifier (a letter, then letters, digits or '_', at "
                       "most 63 characters)");
    ILC_CHECK_ARGUMENT(name != "ilc_columns" && name != "ilc_units", "WriteLog(", path.string(),
                       "): column name '", name, "' is reserved in .mat logs");
  }
  const Eigen::MatrixXd& data = log.data();
  for (Eigen::Index j = 0; j < data.cols(); ++j) {
    for (Eigen::Index k = 0; k < data.rows(); ++k) {
      ILC_CHECK_ARGUMENT(std::isfinite(data(k, j)), "WriteLog(", path.string(), "): column '",
                         names[static_cast<std::size_t>(j)], "' sample ", k + 1, " is ", data(k, j),
                         "; logs hold finite values only");
    }
  }
  TemporaryFile temporary;
  {
    MatPtr mat(Mat_CreateVer(temporary.path().c_str(), "ilc log", MAT_FT_MAT5));
    if (!mat) throw std::runtime_error("cannot create " + temporary.path().string());
    for (Eigen::Index j = 0; j < data.cols(); ++j) {
      std::size_t dims[2] = {static_cast<std::size_t>(data.rows()), 1};
      VarPtr var(Mat_VarCreate(names[static_cast<std::size_t>(j)].c_str(), MAT_C_DOUBLE,
                               MAT_T_DOUBLE, 2, dims, const_cast<double*>(data.col(j).data()),
                               MAT_F_DONT_COPY_DATA));
      if (!var || Mat_VarWrite(mat.get(), var.get(), MAT_COMPRESSION_NONE) != 0) {
        throw std::runtime_error("cannot write " + path.string() + ": matio failed on '" +
                                 names[static_cast<std::size_t>(j)] + "'");
      }
    }
    for (const auto& [name, strings] :
         {std::pair<const char*, const std::vector<std::string>&>{"ilc_columns", names},
          std::pair<const char*, const std::vector<std::string>&>{"ilc_units", log.units()}}) {
      VarPtr cell = StringCell(name, strings);
      if (Mat_VarWrite(mat.get(), cell.get(), MAT_COMPRESSION_NONE) != 0) {
        throw std::runtime_error("cannot write " + path.string() + ": matio failed on " + name);
      }
    }
  }
  std::string bytes;
  try {
    bytes = ReadTextFile(temporary.path());
  } catch (const std::runtime_error&) {
    throw std::runtime_error("cannot write " + path.string() + ": temporary file lost");
  }
  WriteFileAtomically(path, bytes);
}

}  // namespace ilc::log_internal
