// `ilc`: the toolkit's command line. Subcommands register themselves (see
// commands.h); this file only builds the app and turns exceptions into
// messages and exit codes.
#include <cstdio>
#include <exception>
#include <filesystem>
#include <iostream>
#include <new>
#include <string>

#include "commands.h"
#include "exit_codes.h"
#include "ilc/core/run_errors.h"

namespace {

using Register = void (*)(CLI::App&);

// One line per subcommand, in the order of `ilc --help`.
constexpr Register kCommands[] = {
    ilc::app::RegisterVersionCommand,
    ilc::app::RegisterFilterCommand,
    ilc::app::RegisterLtiCommand,
    ilc::app::RegisterUpdateCommand,
    ilc::app::RegisterIdentifyCommand,
    ilc::app::RegisterReproducePaperCommand,
    ilc::app::RegisterSimulateCommand,
    ilc::app::RegisterCompareCommand,
    ilc::app::RegisterCalibrateRobotCommand,
    ilc::app::RegisterSweepCommand,
};

// "ilc filter" for the subcommand that was running, "ilc" before one was
// recognised.
std::string CommandName(const CLI::App& app) {
  std::string name = "ilc";
  const CLI::App* current = &app;
  while (true) {
    const auto parsed = current->get_subcommands();
    if (parsed.empty()) break;
    current = parsed.front();
    name += " " + current->get_name();
  }
  return name;
}

}  // namespace

int main(int argc, char** argv) {
  using ilc::app::ExitCode;
  using ilc::app::ToInt;
  CLI::App app{
      "ilc: iterative learning control design toolkit.\n"
      "Logs trials, identifies the robot, designs learning laws and computes the next "
      "reference."};
  app.name("ilc");
  app.require_subcommand(1);
  app.set_version_flag("--version", std::string(ILC_VERSION));
  for (const Register add : kCommands) add(app);
  app.footer("Run 'ilc <command> --help' for the options of a command.");

  // CLI11 would report "A subcommand is required" for a misspelt one.
  if (argc > 1 && argv[1][0] != '-') {
    bool known = false;
    std::string names;
    for (const CLI::App* sub : app.get_subcommands([](CLI::App*) { return true; })) {
      known = known || sub->check_name(argv[1]);
      names += (names.empty() ? "" : ", ") + sub->get_name();
    }
    if (!known) {
      std::cerr << "ilc: error: unknown command '" << argv[1] << "'; available: " << names
                << "\nRun 'ilc --help' for usage.\n";
      return ToInt(ExitCode::kBadInput);
    }
  }

  // Every command's failures end here; the exception's type gives the code
  // (exit_codes.h).
  const auto fail = [&](const std::exception& e, ExitCode code) {
    std::cout.flush();
    std::cerr << CommandName(app) << ": error: " << e.what() << "\n";
    return ToInt(code);
  };
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    if (e.get_exit_code() == static_cast<int>(CLI::ExitCodes::Success)) {
      return app.exit(e);  // --help, --version
    }
    const std::string name = CommandName(app);
    std::cerr << name << ": error: " << e.what() << "\n"
              << "Run '" << name << " --help' for usage.\n";
    return ToInt(ExitCode::kBadInput);
  } catch (const ilc::app::ExitStatus& e) {
    std::cout.flush();
    return e.code;
  } catch (const ilc::ComputationError& e) {
    return fail(e, ExitCode::kComputationFailed);
  } catch (const ilc::OutputError& e) {
    return fail(e, ExitCode::kOutputNotWritten);
  } catch (const std::filesystem::filesystem_error& e) {
    // Raised by the creation of an output folder.
    return fail(e, ExitCode::kOutputNotWritten);
  } catch (const std::bad_alloc& e) {
    return fail(e, ExitCode::kComputationFailed);
  } catch (const std::exception& e) {
    return fail(e, ExitCode::kBadInput);
  }
  return ToInt(ExitCode::kSuccess);
}
