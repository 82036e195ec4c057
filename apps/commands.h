#pragma once
// The subcommands of `ilc`. Each lives in its own file apps/cmd_<name>.cpp
// and adds itself to the top-level app with one function, which declares
// the subcommand's options and sets its callback. Adding a subcommand:
//   1. write apps/cmd_<name>.cpp defining Register<Name>Command (the folder
//      is globbed into the executable);
//   2. declare it below and add it to kCommands in main.cpp.
// Callbacks parse options, call one workflow of ilc::studies (which checks
// them, runs, and writes the output files) and print; they hold no numerics
// and no file formats. They report bad input by throwing (ilc::InputError
// for the user's files, std::exception otherwise); main.cpp prints
// "ilc <cmd>: error: <message>" and exits with 1 (2 for usage errors).

#include <CLI/CLI.hpp>
#include <filesystem>
#include <system_error>

namespace ilc::app {

/// The running `ilc` executable (/proc/self/exe; "" if unknown), so that
/// installed data is found relative to it.
inline std::filesystem::path ExecutablePath() {
  std::error_code ec;
  std::filesystem::path self = std::filesystem::read_symlink("/proc/self/exe", ec);
  return ec ? std::filesystem::path() : self;
}

/// Thrown by a command that ran another program (`ilc sweep`) to exit with
/// that program's code, already reported by it.
struct ExitStatus {
  int code = 0;
};

void RegisterCalibrateRobotCommand(CLI::App& app);
void RegisterCompareCommand(CLI::App& app);
void RegisterFilterCommand(CLI::App& app);
void RegisterIdentifyCommand(CLI::App& app);
void RegisterLtiCommand(CLI::App& app);
void RegisterReproducePaperCommand(CLI::App& app);
void RegisterSimulateCommand(CLI::App& app);
void RegisterSweepCommand(CLI::App& app);
void RegisterUpdateCommand(CLI::App& app);
void RegisterVersionCommand(CLI::App& app);

}  // namespace ilc::app
