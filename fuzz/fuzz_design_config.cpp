// libFuzzer harness: the `ilc update` learning design's validation,
// ParseLearningDesign on YAML/JSON text (learning filters, Q filters,
// tapers, the nominal-model warnings). Any ilc::InputError or other
// std::exception is an accepted outcome; a sanitizer report, a crash or a
// hang is a bug.
#include <cstddef>
#include <cstdint>
#include <exception>
#include <string>

#include "ilc/io/config.h"
#include "ilc/studies/learning_workflow.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    const ilc::studies::LearningDesign design =
        ilc::studies::ParseLearningDesign(ilc::ConfigNode::Parse(text, "design.yaml"));
    (void)design.warnings.size();
  } catch (const std::exception&) {
  }
  return 0;
}
