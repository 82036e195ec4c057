// libFuzzer harness: the `ilc identify` configuration's validation,
// ReadIdentifyConfig on YAML/JSON text (logs, columns, model, parameters
// with bounds and scales, estimator, robot export). Any ilc::InputError
// or other std::exception is an accepted outcome; a sanitizer report, a
// crash or a hang is a bug.
#include <cstddef>
#include <cstdint>
#include <exception>
#include <string>

#include "ilc/io/config.h"
#include "ilc/studies/identify.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    (void)ilc::studies::ReadIdentifyConfig(ilc::ConfigNode::Parse(text, "identify.yaml"));
  } catch (const std::exception&) {
  }
  return 0;
}
