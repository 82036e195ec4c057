#pragma once
// Conversions shared by the binding files of ilc._core: keyword options
// checked by name and type (the errors a command line would give), logs as
// dicts of numpy arrays, JSON values as Python objects.

#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <cstdint>
#include <nlohmann/json.hpp>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include "ilc/io/log.h"

namespace ilc::python {
namespace py = pybind11;

/// Reads the options of one workflow from a dict of keyword arguments.
/// Every Get marks its key as known; Finish() refuses the keys no Get asked
/// for, listing the known ones. Type errors throw std::invalid_argument
/// (ValueError) "<command>: option '<name>' expects <what>, got <repr>".
class OptionReader {
 public:
  OptionReader(std::string command, py::dict options)
      : command_(std::move(command)), options_(std::move(options)) {}

  bool Has(const char* name) const { return options_.contains(name); }
  void Get(const char* name, double* value);
  void Get(const char* name, int* value);
  void Get(const char* name, std::uint64_t* value);  ///< a seed: an integer >= 0
  void Get(const char* name, bool* value);
  void Get(const char* name, std::string* value);
  /// A list of numbers, or one number (a list of one).
  void Get(const char* name, std::vector<double>* value);
  void Get(const char* name, std::vector<std::string>* value);
  /// Get, then lo <= value <= hi.
  void GetInRange(const char* name, double lo, double hi, double* value);
  void GetInRange(const char* name, int lo, int hi, int* value);
  /// A string that must be one of `allowed`.
  void GetChoice(const char* name, const std::vector<std::string>& allowed, std::string* value);
  /// @throws std::invalid_argument for a key no Get asked for.
  void Finish() const;

 private:
  [[noreturn]] void Fail(const char* name, const std::string& expected) const;
  std::string command_;
  py::dict options_;
  std::set<std::string> known_;
};

/// A log as {column name: 1-D float64 array}, in the log's column order.
py::dict LogToDict(const Log& log);

/// A JSON value as the Python object json.loads would make (NaN-free JSON:
/// non-finite numbers are already null).
py::object JsonToPython(const nlohmann::json& value);

}  // namespace ilc::python
