// libFuzzer harness: the `ilc lti` configuration's validation,
// ParseLtiSandboxConfig on YAML/JSON text (and SandboxWarnings on what it
// accepts). The text is parsed as a file in a folder that holds the
// reference ref.csv (written once), so `reference: ref.csv` resolves.
// Any ilc::InputError or other std::exception is an accepted outcome; a
// sanitizer report, a crash or a hang is a bug.
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <exception>
#include <filesystem>
#include <fstream>
#include <string>

#include "ilc/io/config.h"
#include "ilc/studies/lti_sandbox.h"

namespace {

std::string ConfigPath() {
  static const std::string path = [] {
    const auto dir = std::filesystem::temp_directory_path() /
                     ("ilc_fuzz_sandbox_" + std::to_string(::getpid()));
    std::filesystem::create_directories(dir);
    std::ofstream(dir / "ref.csv") << "t,y\n0,0\n0.1,0.5\n0.2,1\n0.3,1\n0.4,1\n0.5,0.5\n";
    std::ofstream(dir / "ref2.csv") << "t,y1,y2\n0,0,0\n0.01,1,2\n0.02,1,2\n0.03,0,1\n";
    return (dir / "sandbox.yaml").string();
  }();
  return path;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    const ilc::studies::LtiSandboxConfig config =
        ilc::studies::ParseLtiSandboxConfig(ilc::ConfigNode::Parse(text, ConfigPath()));
    (void)ilc::studies::SandboxWarnings(config).size();
  } catch (const std::exception&) {
  }
  return 0;
}
