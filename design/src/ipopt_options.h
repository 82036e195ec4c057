#pragma once
// Ipopt's registry of options and the parsing of an option's text value,
// shared by the option check (CheckIpoptOption, ipopt_options.cpp) and the
// Ipopt backend that sets the options (ipopt_backend.cpp).

#include <IpRegOptions.hpp>
#include <string>

namespace ilc::design::internal {

/// Ipopt's registry of options (names, types, ranges), built once.
const Ipopt::SmartPtr<Ipopt::RegisteredOptions>& IpoptRegistry();

/// `text` as a whole finite number; false if it is not one.
bool ParseNumber(const std::string& text, double* value);

/// `text` as a whole integer; false if it is not one.
bool ParseInteger(const std::string& text, int* value);

}  // namespace ilc::design::internal
