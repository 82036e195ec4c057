// libFuzzer harness: ReadLog on a MATLAB .mat file (the level-5 structure
// check, then matio). Any std::exception is an accepted outcome.
#include <cstddef>
#include <cstdint>
#include <exception>

#include "fuzz_input_file.h"
#include "ilc/io/log.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string path = ilc::fuzz::WriteInput(data, size, ".mat");
  try {
    const ilc::Log log = ilc::ReadLog(path);
    (void)log.data().sum();
  } catch (const std::exception&) {
  }
  return 0;
}
