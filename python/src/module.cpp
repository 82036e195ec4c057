// ilc._core: the compiled part of `import ilc`. The workflows of
// ilc::studies (workflows.cpp) and the array-level API of the libraries
// (arrays.cpp); the errors of the toolkit become Python exceptions:
//   ilc::InputError, std::invalid_argument  -> ValueError (same message)
//   ilc::ComputationError                    -> ilc.ComputationError (a RuntimeError)
//   ilc::OutputError, filesystem errors      -> ilc.OutputError (an OSError)
#include <exception>
#include <limits>
#include <filesystem>
#include <sstream>
#include <stdexcept>

#include "convert.h"
#include "ilc/core/errors.h"
#include "ilc/core/run_errors.h"

namespace ilc::python {

void RegisterWorkflows(py::module_& m);
void RegisterArrays(py::module_& m);

namespace {

std::string Repr(const py::handle& value) {
  std::string text = py::repr(value).cast<std::string>();
  if (text.size() > 60) text = text.substr(0, 57) + "...";
  return text;
}

bool IsNumber(const py::handle& value) {
  return (py::isinstance<py::float_>(value) || py::isinstance<py::int_>(value)) &&
         !py::isinstance<py::bool_>(value);
}

double ToDouble(const py::handle& v) {
  return py::float_(py::reinterpret_borrow<py::object>(v)).cast<double>();
}

py::int_ ToInt(const py::handle& v) { return py::int_(py::reinterpret_borrow<py::object>(v)); }

std::string Join(const std::vector<std::string>& names) {
  std::string out;
  for (const std::string& n : names) out += (out.empty() ? "" : ", ") + n;
  return out;
}

}  // namespace

void OptionReader::Fail(const char* name, const std::string& expected) const {
  throw std::invalid_argument(command_ + ": option '" + name + "' expects " + expected + ", got " +
                              Repr(options_[name]));
}

void OptionReader::Get(const char* name, double* value) {
  known_.insert(name);
  if (!Has(name)) return;
  const py::handle v = options_[name];
  // numpy scalars convert through __float__.
  if (!IsNumber(v) && !py::hasattr(v, "__float__")) Fail(name, "a number");
  if (py::isinstance<py::bool_>(v) || py::isinstance<py::str>(v)) Fail(name, "a number");
  *value = ToDouble(v);
}

void OptionReader::Get(const char* name, int* value) {
  known_.insert(name);
  if (!Has(name)) return;
  const py::handle v = options_[name];
  if (py::isinstance<py::bool_>(v) || !(py::isinstance<py::int_>(v) || py::hasattr(v, "__index__"))) {
    Fail(name, "an integer");
  }
  const long long n = ToInt(v).cast<long long>();
  if (n < std::numeric_limits<int>::min() || n > std::numeric_limits<int>::max()) {
    Fail(name, "an integer in int range");
  }
  *value = static_cast<int>(n);
}

void OptionReader::Get(const char* name, std::uint64_t* value) {
  known_.insert(name);
  if (!Has(name)) return;
  const py::handle v = options_[name];
  if (py::isinstance<py::bool_>(v) || !(py::isinstance<py::int_>(v) || py::hasattr(v, "__index__"))) {
    Fail(name, "an integer >= 0");
  }
  const py::int_ n = ToInt(v);
  if (n < py::int_(0)) Fail(name, "an integer >= 0");
  *value = n.cast<std::uint64_t>();
}

void OptionReader::Get(const char* name, bool* value) {
  known_.insert(name);
  if (!Has(name)) return;
  const py::handle v = options_[name];
  if (!py::isinstance<py::bool_>(v)) Fail(name, "True or False");
  *value = v.cast<bool>();
}

void OptionReader::Get(const char* name, std::string* value) {
  known_.insert(name);
  if (!Has(name)) return;
  py::handle v = options_[name];
  py::object text = py::reinterpret_borrow<py::object>(v);
  if (py::hasattr(v, "__fspath__")) text = v.attr("__fspath__")();
  if (!py::isinstance<py::str>(text)) Fail(name, "a string");
  *value = text.cast<std::string>();
}

void OptionReader::Get(const char* name, std::vector<double>* value) {
  known_.insert(name);
  if (!Has(name)) return;
  const py::handle v = options_[name];
  if (IsNumber(v)) {
    *value = {v.cast<double>()};
    return;
  }
  if (py::isinstance<py::str>(v) || !py::isinstance<py::sequence>(v)) Fail(name, "a list of numbers");
  std::vector<double> out;
  for (const py::handle item : v) {
    if (!IsNumber(item) && !py::hasattr(item, "__float__")) Fail(name, "a list of numbers");
    if (py::isinstance<py::str>(item)) Fail(name, "a list of numbers");
    out.push_back(ToDouble(item));
  }
  *value = out;
}

void OptionReader::Get(const char* name, std::vector<std::string>* value) {
  known_.insert(name);
  if (!Has(name)) return;
  const py::handle v = options_[name];
  if (py::isinstance<py::str>(v)) {
    // "a,b" as on the command line.
    std::vector<std::string> out;
    std::stringstream text(v.cast<std::string>());
    for (std::string item; std::getline(text, item, ',');) out.push_back(item);
    *value = out;
    return;
  }
  if (!py::isinstance<py::sequence>(v)) Fail(name, "a list of strings");
  std::vector<std::string> out;
  for (const py::handle item : v) {
    if (!py::isinstance<py::str>(item)) Fail(name, "a list of strings");
    out.push_back(item.cast<std::string>());
  }
  *value = out;
}

void OptionReader::GetInRange(const char* name, double lo, double hi, double* value) {
  Get(name, value);
  if (!(*value >= lo && *value <= hi)) {
    std::ostringstream os;
    os << command_ << ": option '" << name << "' must be in [" << lo << ", " << hi << "], got "
       << *value;
    throw std::invalid_argument(os.str());
  }
}

void OptionReader::GetInRange(const char* name, int lo, int hi, int* value) {
  Get(name, value);
  if (*value < lo || *value > hi) {
    std::ostringstream os;
    os << command_ << ": option '" << name << "' must be in [" << lo << ", " << hi << "], got "
       << *value;
    throw std::invalid_argument(os.str());
  }
}

void OptionReader::GetChoice(const char* name, const std::vector<std::string>& allowed,
                             std::string* value) {
  Get(name, value);
  for (const std::string& a : allowed) {
    if (*value == a) return;
  }
  throw std::invalid_argument(command_ + ": option '" + name + "' must be one of " +
                              Join(allowed) + ", got '" + *value + "'");
}

void OptionReader::Finish() const {
  for (const auto& [key, unused] : options_) {
    const std::string name = py::str(key).cast<std::string>();
    if (known_.count(name) == 0) {
      throw std::invalid_argument(command_ + ": unknown option '" + name + "'; expected one of: " +
                                  Join(std::vector<std::string>(known_.begin(), known_.end())));
    }
  }
}

py::dict LogToDict(const Log& log) {
  py::dict out;
  for (Eigen::Index j = 0; j < log.NumColumns(); ++j) {
    const Eigen::VectorXd column = log.data().col(j);
    out[py::str(log.names()[static_cast<std::size_t>(j)])] =
        py::array_t<double>(column.size(), column.data());
  }
  return out;
}

py::object JsonToPython(const nlohmann::json& value) {
  return py::module_::import("json").attr("loads")(value.dump());
}

}  // namespace ilc::python

PYBIND11_MODULE(_core, m) {
  namespace py = pybind11;
  m.doc() = "The compiled part of the ilc package (see `import ilc`).";
  static py::exception<ilc::ComputationError> computation_error(m, "ComputationError",
                                                                PyExc_RuntimeError);
  static py::exception<ilc::OutputError> output_error(m, "OutputError", PyExc_OSError);
  // Registered last, so tried first.
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const ilc::InputError& e) {
      PyErr_SetString(PyExc_ValueError, e.what());
    } catch (const ilc::ComputationError& e) {
      PyErr_SetString(computation_error.ptr(), e.what());
    } catch (const ilc::OutputError& e) {
      PyErr_SetString(output_error.ptr(), e.what());
    } catch (const std::filesystem::filesystem_error& e) {
      PyErr_SetString(output_error.ptr(), e.what());
    }
  });
  ilc::python::RegisterWorkflows(m);
  ilc::python::RegisterArrays(m);
}
