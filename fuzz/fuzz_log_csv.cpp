// libFuzzer harness: ReadLog on a CSV file. Any ilc::InputError or other
// std::exception is an accepted outcome; a sanitizer report, a crash or a
// hang is a bug.
#include <cstddef>
#include <cstdint>
#include <exception>

#include "fuzz_input_file.h"
#include "ilc/io/log.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string path = ilc::fuzz::WriteInput(data, size, ".csv");
  try {
    const ilc::Log log = ilc::ReadLog(path);
    (void)log.data().sum();
  } catch (const std::exception&) {
  }
  return 0;
}
