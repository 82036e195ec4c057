// Structure check of MATLAB level-5 files before matio reads them.
//
// matio stops quietly at the first element it cannot read and returns the
// variables before it, and it does not verify the checksum of compressed
// variables. This walks every top-level element: sizes against the file,
// every sub-element against its parent and every numeric array's byte
// count against its dimensions; compressed elements are inflated to the
// end of their zlib stream, whose adler32 checksum zlib verifies.
// Layout: "MAT-File Format", The MathWorks, section 1 (level-5 files).

#include <zlib.h>

#include <algorithm>
#include <cctype>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <iterator>
#include <sstream>
#include <string>
#include <vector>

#include "ilc/core/errors.h"
#include "log_internal.h"

namespace ilc::log_internal {

namespace {

// Data types (table 1-1 of the format).
enum : std::uint32_t {
  kMiInt8 = 1,
  kMiUint8 = 2,
  kMiInt16 = 3,
  kMiUint16 = 4,
  kMiInt32 = 5,
  kMiUint32 = 6,
  kMiSingle = 7,
  kMiDouble = 9,
  kMiInt64 = 12,
  kMiUint64 = 13,
  kMiMatrix = 14,
  kMiCompressed = 15,
  kMiUtf8 = 16,
  kMiUtf16 = 17,
  kMiUtf32 = 18,
};

// Array classes (table 1-3).
enum : std::uint32_t {
  kMxCell = 1,
  kMxStruct = 2,
  kMxObject = 3,
  kMxChar = 4,
  kMxSparse = 5,
  kMxFunction = 16,
  kMxOpaque = 17,
};

/// The largest variable this reader inflates (bytes): a log beyond it is
/// refused with its size rather than allocated.
constexpr std::uint64_t kMaxInflatedBytes = std::uint64_t{4} << 30;

std::size_t SizeOf(std::uint32_t type) {
  switch (type) {
    case kMiInt8:
    case kMiUint8:
    case kMiUtf8:
      return 1;
    case kMiInt16:
    case kMiUint16:
    case kMiUtf16:
      return 2;
    case kMiInt32:
    case kMiUint32:
    case kMiSingle:
    case kMiUtf32:
      return 4;
    case kMiDouble:
    case kMiInt64:
    case kMiUint64:
      return 8;
    default:
      return 0;
  }
}

std::uint64_t Pad8(std::uint64_t n) { return (n + 7) / 8 * 8; }

// A fault found in a buffer: where (offset in that buffer) and what.
struct Fault {
  std::uint64_t at;
  std::string what;
};

// One data element's tag.
struct Tag {
  std::uint32_t type = 0;
  std::uint64_t bytes = 0;  ///< data bytes, without padding
  std::uint64_t data = 0;   ///< offset of the data
  std::uint64_t end = 0;    ///< offset after the data and its padding
};

// Reads elements of one buffer (the file, or an inflated variable).
class Walker {
 public:
  Walker(const unsigned char* bytes, std::uint64_t size, bool swap)
      : p_(bytes), size_(size), swap_(swap) {}

  std::uint32_t U32(std::uint64_t at) const {
    std::uint32_t v;
    std::memcpy(&v, p_ + at, 4);
    return swap_ ? __builtin_bswap32(v) : v;
  }

  // The tag at `at`, whose element must end by `limit`.
  Tag ReadTag(std::uint64_t at, std::uint64_t limit, const char* what) const {
    if (limit - at < 8) {
      throw Fault{at, std::string(what) + ": tag cut short (" + std::to_string(limit - at) +
                          " of 8 bytes)"};
    }
    Tag tag;
    const std::uint32_t first = U32(at);
    if ((first >> 16) != 0) {  // small data element: 2-byte count, 2-byte type
      tag.type = first & 0xffffu;
      tag.bytes = first >> 16;
      if (tag.bytes > 4) {
        throw Fault{at, std::string(what) + ": corrupt tag (a small element of " +
                            std::to_string(tag.bytes) + " bytes; at most 4)"};
      }
      tag.data = at + 4;
      tag.end = at + 8;
      return tag;
    }
    tag.type = first;
    tag.bytes = U32(at + 4);
    tag.data = at + 8;
    tag.end = tag.data + Pad8(tag.bytes);
    if (tag.data + tag.bytes > limit) {
      throw Fault{at, std::string(what) + ": data ends early (the tag says " +
                          std::to_string(tag.bytes) + " bytes, " +
                          std::to_string(limit - tag.data) + " are left)"};
    }
    if (tag.end > limit) tag.end = limit;  // the last element may lack its padding
    return tag;
  }

  // A miMATRIX element's contents [begin, end); `top` for a file's variable
  // (whose name must be an identifier).
  void CheckMatrix(std::uint64_t begin, std::uint64_t end, bool top, std::string* name,
                   int depth) const {
    if (depth > 64) throw Fault{begin, "arrays nested more than 64 deep"};
    if (begin == end) return;  // an empty array
    const Tag flags = ReadTag(begin, end, "array flags");
    if (flags.type != kMiUint32 || flags.bytes != 8) {
      throw Fault{begin, "corrupt array flags (type " + std::to_string(flags.type) + ", " +
                             std::to_string(flags.bytes) + " bytes; expected 8 bytes of uint32)"};
    }
    const std::uint32_t word = U32(flags.data);
    const std::uint32_t array_class = word & 0xffu;
    const bool complex = (word & 0x0800u) != 0;
    if (array_class < kMxCell || array_class > kMxOpaque) {
      throw Fault{begin, "unknown array class " + std::to_string(array_class)};
    }
    if (array_class == kMxFunction || array_class == kMxOpaque) return;  // not data

    const Tag dims = ReadTag(flags.end, end, "dimensions");
    if (dims.type != kMiInt32 || dims.bytes < 8 || dims.bytes % 4 != 0) {
      throw Fault{flags.end, "corrupt dimensions (type " + std::to_string(dims.type) + ", " +
                                 std::to_string(dims.bytes) + " bytes)"};
    }
    std::uint64_t count = 1;
    for (std::uint64_t d = 0; d < dims.bytes / 4; ++d) {
      const auto n = static_cast<std::int32_t>(U32(dims.data + 4 * d));
      if (n < 0) throw Fault{dims.data + 4 * d, "negative dimension " + std::to_string(n)};
      count *= static_cast<std::uint64_t>(n);
      if (count > size_) {
        // More elements than the buffer has bytes: no array of any class fits.
        throw Fault{dims.data, "dimensions larger than the data (" + std::to_string(count) +
                                   "+ elements in " + std::to_string(size_) + " bytes)"};
      }
    }

    const Tag name_tag = ReadTag(dims.end, end, "array name");
    if (name_tag.type != kMiInt8 && name_tag.type != kMiUint8) {
      throw Fault{dims.end, "corrupt array name (type " + std::to_string(name_tag.type) + ")"};
    }
    std::string array_name(reinterpret_cast<const char*>(p_ + name_tag.data), name_tag.bytes);
    if (top) {
      if (!IsIdentifier(array_name)) {
        throw Fault{dims.end, "corrupt variable name '" + Printable(array_name) +
                                  "' (expected a letter, then letters, digits or '_')"};
      }
      *name = array_name;
    }

    std::uint64_t at = name_tag.end;
    if (array_class == kMxCell) {
      for (std::uint64_t i = 0; i < count; ++i) at = CheckChild(at, end, "cell element", depth);
    } else if (array_class == kMxStruct || array_class == kMxObject) {
      if (array_class == kMxObject) {
        const Tag class_name = ReadTag(at, end, "class name");
        if (class_name.type != kMiInt8) throw Fault{at, "corrupt class name"};
        at = class_name.end;
      }
      const Tag length = ReadTag(at, end, "field name length");
      if (length.type != kMiInt32 || length.bytes != 4) {
        throw Fault{at, "corrupt field name length"};
      }
      const std::uint32_t width = U32(length.data);
      if (width == 0 || width > 64) {
        throw Fault{length.data, "field name length " + std::to_string(width) + " (1 to 64)"};
      }
      const Tag names = ReadTag(length.end, end, "field names");
      if (names.type != kMiInt8 || names.bytes % width != 0) {
        throw Fault{length.end, "corrupt field names (" + std::to_string(names.bytes) +
                                    " bytes for names of " + std::to_string(width) + ")"};
      }
      const std::uint64_t fields = names.bytes / width;
      at = names.end;
      if (fields != 0 && count > size_ / fields) throw Fault{at, "struct larger than the data"};
      for (std::uint64_t i = 0; i < count * fields; ++i) {
        at = CheckChild(at, end, "struct field", depth);
      }
    } else if (array_class == kMxSparse) {
      for (const char* part : {"row indices", "column indices"}) {
        const Tag t = ReadTag(at, end, part);
        if (t.type != kMiInt32) throw Fault{at, std::string("corrupt sparse ") + part};
        at = t.end;
      }
      const int parts = complex ? 2 : 1;
      for (int part = 0; part < parts; ++part) {
        const Tag t = ReadTag(at, end, part == 0 ? "real part" : "imaginary part");
        at = t.end;
      }
    } else {  // numeric or char: count values of the stored type
      const int parts = complex ? 2 : 1;
      for (int part = 0; part < parts; ++part) {
        const char* what = part == 0 ? "real part" : "imaginary part";
        const Tag t = ReadTag(at, end, what);
        const std::size_t width = SizeOf(t.type);
        if (width == 0 || (array_class != kMxChar && t.type >= kMiUtf8)) {
          throw Fault{at, std::string("corrupt ") + what + " (data type " +
                              std::to_string(t.type) + ")"};
        }
        const bool utf8 = t.type == kMiUtf8;  // variable width: 1 to 4 bytes a character
        if (utf8 ? (t.bytes < count || t.bytes > 4 * count) : t.bytes != count * width) {
          throw Fault{at, std::string(what) + " has " + std::to_string(t.bytes) +
                              " bytes; the dimensions need " + std::to_string(count) + " x " +
                              std::to_string(width)};
        }
        at = t.end;
      }
    }
    if (end - at >= 8) {
      throw Fault{at, std::to_string(end - at) + " unexplained bytes at the end of the array"};
    }
  }

  // Checks the miMATRIX child element at `at`; returns the offset after it.
  std::uint64_t CheckChild(std::uint64_t at, std::uint64_t end, const char* what,
                           int depth) const {
    const Tag t = ReadTag(at, end, what);
    if (t.type != kMiMatrix) {
      throw Fault{at, std::string("corrupt ") + what + " (data type " + std::to_string(t.type) +
                          ", expected an array)"};
    }
    CheckMatrix(t.data, t.data + t.bytes, false, nullptr, depth + 1);
    return t.end;
  }

  // The name of the miMATRIX element at `at`, best effort ("" if it cannot
  // be read), for messages about a damaged variable.
  std::string TryName(std::uint64_t at) const {
    try {
      // The element may be cut short: only its first sub-elements are read.
      if (size_ < 8 || at > size_ - 8 || U32(at) != kMiMatrix) return "";
      const Tag flags = ReadTag(at + 8, size_, "");
      const Tag dims = ReadTag(flags.end, size_, "");
      const Tag name = ReadTag(dims.end, size_, "");
      if (name.type != kMiInt8) return "";
      std::string s(reinterpret_cast<const char*>(p_ + name.data), name.bytes);
      return IsIdentifier(s) ? s : "";
    } catch (const Fault&) {
      return "";
    }
  }

  static bool IsIdentifier(const std::string& s) {
    if (s.empty() || s.size() > 63 || !std::isalpha(static_cast<unsigned char>(s[0]))) {
      return false;
    }
    for (const char c : s) {
      if (!std::isalnum(static_cast<unsigned char>(c)) && c != '_') return false;
    }
    return true;
  }

  // At most 40 characters of `s`, others than printable ASCII as '?'.
  static std::string Printable(const std::string& s) {
    std::string out;
    for (const char c : s.substr(0, 40)) out.push_back(c >= 32 && c < 127 ? c : '?');
    if (s.size() > 40) out += "...";
    return out;
  }

 private:
  const unsigned char* p_;
  std::uint64_t size_;
  bool swap_;
};

std::string Describe(const std::string& name, std::size_t ordinal, std::uint64_t at) {
  std::string who = name.empty() ? "variable " + std::to_string(ordinal) + " (name unreadable)"
                                 : "variable '" + name + "'";
  return who + " at byte " + std::to_string(at) + ": ";
}

// Inflates the zlib stream of `compressed_bytes` bytes at `in` to its end.
// Throws a Fault (offset in the compressed data) if it is damaged.
std::vector<unsigned char> Inflate(const unsigned char* in, std::uint64_t compressed_bytes,
                                   bool swap, std::string* name) {
  z_stream z{};
  if (inflateInit(&z) != Z_OK) throw Fault{0, "zlib cannot start"};
  struct End {
    z_stream* z;
    ~End() { inflateEnd(z); }
  } end{&z};
  std::vector<unsigned char> out(8);
  z.next_in = const_cast<unsigned char*>(in);
  z.avail_in = static_cast<uInt>(compressed_bytes);
  if (compressed_bytes > 0xffffffffu) throw Fault{0, "compressed element over 4 GB"};
  z.next_out = out.data();
  z.avail_out = 8;
  int rc = Z_OK;
  // The inner tag first: it gives the inflated size.
  while (z.avail_out > 0 && rc == Z_OK) rc = inflate(&z, Z_NO_FLUSH);
  const auto data_error = [&](int code) {
    return Fault{z.total_in, std::string("corrupt compressed data (zlib: ") +
                                 (z.msg != nullptr ? z.msg : zError(code)) + ")"};
  };
  if (rc != Z_OK && rc != Z_STREAM_END && rc != Z_BUF_ERROR) throw data_error(rc);
  if (z.avail_out > 0) {
    throw Fault{z.total_in, "compressed data ends early (it inflates to " +
                                std::to_string(z.total_out) + " bytes, less than a tag)"};
  }
  std::uint32_t w[2];
  std::memcpy(w, out.data(), 8);
  const std::uint32_t type = swap ? __builtin_bswap32(w[0]) : w[0];
  const std::uint64_t bytes = swap ? __builtin_bswap32(w[1]) : w[1];
  if (type != kMiMatrix) {
    throw Fault{0, "the compressed element holds data type " + std::to_string(type) +
                       ", expected an array"};
  }
  const std::uint64_t expected = 8 + bytes;
  if (expected > kMaxInflatedBytes) {
    throw Fault{0, "inflates to " + std::to_string(expected >> 20) + " MB, more than the " +
                       std::to_string(kMaxInflatedBytes >> 20) + " MB this reader accepts"};
  }
  // Deflate inflates at most 1032-fold: a larger claim is a damaged tag.
  if (expected > 1032 * compressed_bytes + 64) {
    throw Fault{0, "corrupt tag in the compressed data (it claims " + std::to_string(expected) +
                       " bytes, more than " + std::to_string(compressed_bytes) +
                       " compressed bytes can hold)"};
  }
  // The buffer grows with the output, so that a damaged size costs nothing.
  while (rc == Z_OK && z.total_out < expected) {
    const std::uint64_t have = z.total_out;
    out.resize(static_cast<std::size_t>(std::min(expected, std::max<std::uint64_t>(2 * have, 4096))));
    z.next_out = out.data() + have;
    z.avail_out = static_cast<uInt>(out.size() - have);
    while (rc == Z_OK && z.avail_out > 0) rc = inflate(&z, Z_NO_FLUSH);
  }
  out.resize(static_cast<std::size_t>(z.total_out));
  // The name, for messages, if the start of the array inflated.
  *name = Walker(out.data(), z.total_out, swap).TryName(0);
  if (rc == Z_OK && z.avail_out == 0) {
    // All the expected bytes: the stream must end here.
    unsigned char extra;
    z.next_out = &extra;
    z.avail_out = 1;
    rc = inflate(&z, Z_NO_FLUSH);
    if (rc == Z_OK && z.avail_out == 0) {
      throw Fault{z.total_in, "compressed data inflates to more than the " +
                                  std::to_string(expected) + " bytes its array tag gives"};
    }
  }
  if (rc == Z_STREAM_END) {
    if (z.total_out != expected) {
      throw Fault{z.total_in, "compressed data inflates to " + std::to_string(z.total_out) +
                                  " bytes, its array tag gives " + std::to_string(expected)};
    }
    if (z.avail_in != 0) {
      throw Fault{z.total_in, std::to_string(z.avail_in) +
                                  " bytes after the end of the compressed stream"};
    }
    return out;
  }
  if (rc == Z_BUF_ERROR || (rc == Z_OK && z.avail_in == 0)) {
    throw Fault{z.total_in, "compressed data ends early (expected " +
                                std::to_string(expected) + " bytes, inflated " +
                                std::to_string(z.total_out) + ")"};
  }
  throw data_error(rc);
}

// A level-4 file: a sequence of variables, each a 20-byte header (type
// MOPT, rows, columns, imaginary flag, name length), the name, the data.
// Refuses a header that is not one or data the file does not hold, so that
// matio never sizes an allocation from a damaged header.
void CheckLevel4(const std::string& file, const std::vector<unsigned char>& bytes) {
  const std::uint64_t size = bytes.size();
  if (size == 0) throw InputError({file, 0, ""}, "not a MATLAB file (matio cannot open it)");
  std::uint64_t at = 0;
  for (std::size_t ordinal = 1; at < size; ++ordinal) {
    const std::string where = "variable " + std::to_string(ordinal) + " at byte " +
                              std::to_string(at) + ": ";
    if (size - at < 20) {
      throw InputError({file, 0, ""}, ordinal == 1 ? "not a MATLAB file (matio cannot open it)"
                                                   : where + "header cut short");
    }
    std::uint32_t h[5];
    std::memcpy(h, bytes.data() + at, 20);
    // M = 1 is a big-endian file: its header words are byte-swapped here.
    if (h[0] > 4052) {
      for (std::uint32_t& w : h) w = __builtin_bswap32(w);
    }
    const std::uint32_t type = h[0];
    const std::uint32_t m = type / 1000, o = type / 100 % 10, p = type / 10 % 10, t = type % 10;
    static constexpr std::uint64_t kWidth[] = {8, 4, 4, 2, 2, 1};
    if (type > 4052 || m > 4 || o != 0 || p > 5 || t > 2 || h[3] > 1 || h[4] == 0 ||
        h[4] > 4096) {
      throw InputError({file, 0, ""}, ordinal == 1 ? "not a MATLAB file (matio cannot open it)"
                                                   : where + "corrupt variable header");
    }
    const std::uint64_t data = static_cast<std::uint64_t>(h[1]) * h[2] * kWidth[p] * (h[3] + 1);
    const std::uint64_t need = 20 + std::uint64_t{h[4]} + data;
    if (need > size - at) {
      throw InputError({file, 0, ""}, where + "data ends early (its header needs " +
                                          std::to_string(need) + " bytes, " +
                                          std::to_string(size - at) + " are left)");
    }
    at += need;
  }
}

}  // namespace

void CheckMatFile(const std::string& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) return;  // matio reports it
  std::vector<unsigned char> bytes((std::istreambuf_iterator<char>(in)),
                                   std::istreambuf_iterator<char>());
  const std::uint64_t size = bytes.size();
  static constexpr char kText[] = "MATLAB 5.0 MAT-file";
  const bool says_v5 = size >= 10 && std::memcmp(bytes.data(), kText, std::min<std::uint64_t>(
                                                                           size, 19)) == 0;
  if (size < 128) {
    if (says_v5 || (size >= 6 && std::memcmp(bytes.data(), "MATLAB", 6) == 0)) {
      throw InputError({file, 0, ""}, "the 128-byte MATLAB header is cut short (" +
                                          std::to_string(size) + " bytes)");
    }
    return CheckLevel4(file, bytes);
  }
  const bool little = bytes[126] == 'I' && bytes[127] == 'M';
  const bool big = bytes[126] == 'M' && bytes[127] == 'I';
  if (!little && !big) {
    if (says_v5) throw InputError({file, 0, ""}, "corrupt header (byte order mark at byte 126)");
    return CheckLevel4(file, bytes);
  }
  // The version word: 0x0100 level 5, 0x0200 level 7.3 (HDF5, its own checks).
  const unsigned version = little ? bytes[124] | (bytes[125] << 8) : (bytes[124] << 8) | bytes[125];
  if (version == 0x0200) return;
  if (version != 0x0100) {
    throw InputError({file, 0, ""}, "corrupt header (version " + std::to_string(version) +
                                        " at byte 124; expected a level-5 file)");
  }
  const bool swap = big;  // this reader runs on little-endian machines
  const Walker walker(bytes.data(), size, swap);
  std::uint64_t at = 128;
  for (std::size_t ordinal = 1; at < size; ++ordinal) {
    std::string name;
    try {
      if (size - at < 8) {
        throw Fault{at, "tag cut short (" + std::to_string(size - at) + " of 8 bytes)"};
      }
      if (walker.U32(at) == kMiCompressed && walker.U32(at + 4) > size - at - 8) {
        // Cut short: inflate what there is for the name, then refuse.
        const std::uint64_t expected = walker.U32(at + 4);
        try {
          Inflate(bytes.data() + at + 8, size - at - 8, swap, &name);
        } catch (const Fault&) {
        }
        throw Fault{at, "compressed data ends early (expected " + std::to_string(expected) +
                            " bytes, the file holds " + std::to_string(size - at - 8) + ")"};
      }
      const Tag tag = walker.ReadTag(at, size, "data element");
      if (tag.type == kMiMatrix) {
        name = walker.TryName(at);
        walker.CheckMatrix(tag.data, tag.data + tag.bytes, true, &name, 0);
      } else if (tag.type == kMiCompressed) {
        std::vector<unsigned char> inner;
        try {
          inner = Inflate(bytes.data() + tag.data, tag.bytes, swap, &name);
        } catch (Fault& fault) {
          fault.at += tag.data;
          throw;
        }
        const Walker inner_walker(inner.data(), inner.size(), swap);
        name = inner_walker.TryName(0);
        try {
          inner_walker.CheckMatrix(8, inner.size(), true, &name, 0);
        } catch (const Fault& fault) {
          throw InputError({file, 0, ""},
                           Describe(name, ordinal, at) + "at inflated byte " +
                               std::to_string(fault.at) + ": " + fault.what);
        }
      } else {
        throw Fault{at, "corrupt tag (data type " + std::to_string(tag.type) +
                            "; a variable is an array or compressed)"};
      }
      at = tag.type == kMiCompressed ? tag.data + tag.bytes : tag.end;
    } catch (const Fault& fault) {
      if (name.empty()) {
        // The name of a damaged compressed variable, if its start inflates.
        const Walker file_walker(bytes.data(), size, swap);
        name = file_walker.TryName(at);
      }
      throw InputError({file, 0, ""},
                       Describe(name, ordinal, fault.at) + fault.what);
    }
  }
}

}  // namespace ilc::log_internal
