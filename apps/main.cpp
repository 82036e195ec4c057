// `ilc`: the toolkit's command line. Subcommands register themselves (see
// commands.h); this file only builds the app and turns exceptions into
// messages and exit codes.
#include <cstdio>
#include <exception>
#include <iostream>
#include <string>

#include "commands.h"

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
      return 2;
    }
  }

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    if (e.get_exit_code() == static_cast<int>(CLI::ExitCodes::Success)) {
      return app.exit(e);  // --help, --version
    }
    const std::string name = CommandName(app);
    std::cerr << name << ": error: " << e.what() << "\n"
              << "Run '" << name << " --help' for usage.\n";
    return 2;
  } catch (const std::exception& e) {
    std::cout.flush();
    std::cerr << CommandName(app) << ": error: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
