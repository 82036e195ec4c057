#pragma once
// Formats behind ReadLog/WriteLog. A reader returns the file's columns as
// they are (a RawTable); ReadLog then selects, renames, scales and checks
// time the same way for every format.

#include <Eigen/Core>
#include <cstddef>
#include <string>
#include <vector>

#include "ilc/io/log.h"

namespace ilc::log_internal {

struct RawTable {
  std::vector<std::string> names;
  std::vector<std::string> units;  ///< one per name, "" if unknown
  Eigen::MatrixXd data;            ///< samples x names
  /// Line of each sample in the file (CSV); empty where lines do not apply.
  std::vector<std::size_t> lines;
};

/// "a, b, c"
std::string JoinNames(const std::vector<std::string>& names);

RawTable ReadCsv(const std::string& file);
RawTable ReadMat(const std::string& file, const std::string& variable);

void WriteCsv(const std::filesystem::path& path, const Log& log);
void WriteMat(const std::filesystem::path& path, const Log& log);

}  // namespace ilc::log_internal
