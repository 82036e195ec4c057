#include "ilc/io/atomic_file.h"

#include <fstream>
#include <random>
#include <sstream>
#include <stdexcept>
#include <system_error>

namespace ilc {
namespace fs = std::filesystem;

namespace {
fs::path TemporarySibling(const fs::path& path) {
  std::random_device device;
  std::ostringstream name;
  name << "." << path.filename().string() << ".tmp" << std::hex << device() << device();
  return path.parent_path() / name.str();
}
}  // namespace

void WriteFileAtomically(const fs::path& path, const std::function<void(std::ostream&)>& writer) {
  std::error_code ec;
  if (path.has_parent_path()) {
    fs::create_directories(path.parent_path(), ec);
    if (ec) {
      throw std::runtime_error("cannot create directory " + path.parent_path().string() + ": " +
                               ec.message());
    }
  }
  const fs::path temporary = TemporarySibling(path);
  try {
    {
      std::ofstream out(temporary, std::ios::binary | std::ios::trunc);
      if (!out) throw std::runtime_error("cannot open " + temporary.string() + " for writing");
      out.exceptions(std::ios::failbit | std::ios::badbit);
      writer(out);
      out.flush();
    }
    fs::rename(temporary, path, ec);
    if (ec) throw std::runtime_error("cannot rename into " + path.string() + ": " + ec.message());
  } catch (const std::ios_base::failure&) {
    fs::remove(temporary, ec);
    throw std::runtime_error("write error on " + path.string() + " (disk full?); file left unchanged");
  } catch (...) {
    fs::remove(temporary, ec);
    throw;
  }
}

void WriteFileAtomically(const fs::path& path, const std::string& content) {
  WriteFileAtomically(path, [&content](std::ostream& out) { out << content; });
}

std::string ReadTextFile(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error("cannot open " + path.string() + " for reading");
  std::ostringstream content;
  content << in.rdbuf();
  return content.str();
}

}  // namespace ilc
