#pragma once
// The fuzzers' input as a file: the readers under test take a path.

#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <fstream>
#include <string>

namespace ilc::fuzz {

/// A file of this process, rewritten for every input, with `extension`.
inline std::string WriteInput(const std::uint8_t* data, std::size_t size, const char* extension) {
  const std::string path = "/tmp/ilc_fuzz_" + std::to_string(::getpid()) + extension;
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
  return path;
}

}  // namespace ilc::fuzz
