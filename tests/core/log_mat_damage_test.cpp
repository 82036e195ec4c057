// Damaged MATLAB logs: the committed files of data/log_make_mat.py cut at
// every offset, with single bits flipped in every compressed byte and in
// every variable's tag. Each damaged file must be refused with a clear
// message (an ilc::InputError naming the file) or read with exactly the
// values, names and units of the undamaged file; none may be read with
// other values. Level-4 files: a fuzzer's find and every cut of a small
// file.

#include <gtest/gtest.h>
#include <matio.h>

#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include "ilc/core/errors.h"
#include "ilc/io/log.h"
#include "log_test_files.h"

namespace {

namespace fs = std::filesystem;
using ilc::testing::TemporaryDirectory;

fs::path Data(const std::string& name) { return fs::path(ILC_TEST_DATA_DIR) / name; }

std::string Bytes(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

void Put(const fs::path& path, const std::string& bytes) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
}

std::uint32_t U32(const std::string& b, std::size_t at) {
  std::uint32_t v;
  std::memcpy(&v, b.data() + at, 4);
  return v;
}

// One top-level element of a level-5 file (little endian), found by
// walking the tags from byte 128: its offset, type and data size.
struct Element {
  std::size_t at, type, bytes;
};
std::vector<Element> Elements(const std::string& b) {
  std::vector<Element> out;
  std::size_t at = 128;
  while (at + 8 <= b.size()) {
    const Element e{at, U32(b, at), U32(b, at + 4)};
    out.push_back(e);
    at += 8 + (e.type == 15 ? e.bytes : (e.bytes + 7) / 8 * 8);
  }
  return out;
}

// Outcomes of reading damaged copies of one file.
struct Counts {
  int refused = 0;         // InputError naming the file
  int same = 0;            // read, identical to the undamaged file
  int changed = 0;         // read, with other values, names or units
  int unclear = 0;         // another exception, or a message in internal terms
  std::string first_bad;   // the first changed or unclear case
};

bool Identical(const ilc::Log& a, const ilc::Log& b) {
  return a.names() == b.names() && a.units() == b.units() && a.data().rows() == b.data().rows() &&
         a.data().cols() == b.data().cols() &&
         std::memcmp(a.data().data(), b.data().data(),
                     sizeof(double) * static_cast<std::size_t>(a.data().size())) == 0;
}

void Try(const fs::path& path, const std::string& bytes, const ilc::Log& original,
         const std::string& what, Counts* counts) {
  Put(path, bytes);
  try {
    const ilc::Log log = ilc::ReadLog(path);
    if (Identical(log, original)) {
      ++counts->same;
    } else {
      ++counts->changed;
      if (counts->first_bad.empty()) counts->first_bad = what + ": read with changed values";
    }
  } catch (const ilc::InputError& e) {
    const std::string message = e.what();
    const bool clear = message.rfind(path.string() + ": ", 0) == 0 &&
                       message.find("basic_string") == std::string::npos &&
                       message.size() < 400;
    if (clear) {
      ++counts->refused;
    } else {
      ++counts->unclear;
      if (counts->first_bad.empty()) counts->first_bad = what + ": " + message;
    }
  } catch (const std::exception& e) {
    ++counts->unclear;
    if (counts->first_bad.empty()) counts->first_bad = what + ": " + e.what();
  }
}

// Files with the column list first (ilc_columns): a cut after any variable
// still names the lost columns. The others are cut everywhere but at the
// end of a variable, where the cut leaves a complete, shorter file.
const char* const kListed[] = {"log_listed.mat", "log_listed_z.mat"};
const char* const kUnlisted[] = {"log_struct.mat", "log_matrix.mat", "log_vectors.mat",
                                 "log_struct_z.mat", "log_vectors_z.mat"};

TEST(LogMatDamage, EveryCutIsRefusedOrReadWhole) {
  TemporaryDirectory dir("mat_cut");
  const fs::path path = dir.path() / "log.mat";
  int total_refused = 0, total_cases = 0;
  for (const bool listed : {true, false}) {
    const auto& files = listed ? std::vector<std::string>(std::begin(kListed), std::end(kListed))
                               : std::vector<std::string>(std::begin(kUnlisted),
                                                          std::end(kUnlisted));
    for (const std::string& name : files) {
      const std::string bytes = Bytes(Data(name));
      ASSERT_GT(bytes.size(), 128u) << name;
      const ilc::Log original = ilc::ReadLog(Data(name));
      std::vector<bool> boundary(bytes.size() + 1, false);
      for (const Element& e : Elements(bytes)) boundary[e.at] = true;
      Counts counts;
      for (std::size_t cut = 0; cut < bytes.size(); ++cut) {
        if (!listed && boundary[cut]) continue;
        Try(path, bytes.substr(0, cut), original, name + " cut at " + std::to_string(cut),
            &counts);
      }
      EXPECT_EQ(counts.changed, 0) << name << ": " << counts.first_bad;
      EXPECT_EQ(counts.unclear, 0) << name << ": " << counts.first_bad;
      // A cut file lacks bytes of some variable: none reads whole.
      EXPECT_EQ(counts.same, 0) << name;
      total_refused += counts.refused;
      total_cases += counts.refused + counts.same + counts.changed + counts.unclear;
    }
  }
  RecordProperty("cuts_refused", total_refused);
  EXPECT_EQ(total_refused, total_cases);
  EXPECT_GT(total_cases, 9000);  // 9,000+ cuts of the 7 files
}

TEST(LogMatDamage, EveryBitFlipInCompressedDataIsRefusedOrHarmless) {
  TemporaryDirectory dir("mat_flip");
  const fs::path path = dir.path() / "log.mat";
  int refused = 0, same = 0;
  // Every bit of every compressed byte of the small file; of the larger
  // ones every bit of every 5th byte and of each stream's first 2 (zlib
  // header) and last 4 (adler32) bytes, to keep the test short.
  for (const auto& [name, stride] : {std::pair<const char*, std::size_t>{"log_vectors_z.mat", 1},
                                     {"log_struct_z.mat", 5},
                                     {"log_listed_z.mat", 5}}) {
    const std::string bytes = Bytes(Data(name));
    const ilc::Log original = ilc::ReadLog(Data(name));
    Counts counts;
    for (const Element& e : Elements(bytes)) {
      ASSERT_EQ(e.type, 15u) << name << " at " << e.at;  // every variable compressed
      for (std::size_t at = e.at + 8; at < e.at + 8 + e.bytes; ++at) {
        const std::size_t i = at - e.at - 8;
        if (i % stride != 0 && i >= 2 && i + 4 < e.bytes) continue;
        for (int bit = 0; bit < 8; ++bit) {
          std::string damaged = bytes;
          damaged[at] = static_cast<char>(damaged[at] ^ (1 << bit));
          Try(path, damaged, original,
              std::string(name) + " byte " + std::to_string(at) + " bit " + std::to_string(bit),
              &counts);
        }
      }
    }
    EXPECT_EQ(counts.changed, 0) << name << ": " << counts.first_bad;
    EXPECT_EQ(counts.unclear, 0) << name << ": " << counts.first_bad;
    refused += counts.refused;
    same += counts.same;
  }
  RecordProperty("flips_refused", refused);
  RecordProperty("flips_harmless", same);
  // A flip the checksum cannot see changes no value: it falls in the unused
  // bits after a stream's last block. Almost all flips are refused.
  EXPECT_GT(refused, 20 * same);
  EXPECT_GT(refused + same, 6000);
}

TEST(LogMatDamage, EveryBitFlipInATagIsRefusedOrHarmless) {
  TemporaryDirectory dir("mat_tag");
  const fs::path path = dir.path() / "log.mat";
  for (const char* name : {"log_struct.mat", "log_matrix.mat", "log_vectors.mat",
                           "log_listed.mat", "log_listed_z.mat", "log_struct_z.mat"}) {
    const std::string bytes = Bytes(Data(name));
    const ilc::Log original = ilc::ReadLog(Data(name));
    Counts counts;
    for (const Element& e : Elements(bytes)) {
      for (std::size_t at = e.at; at < e.at + 8; ++at) {
        for (int bit = 0; bit < 8; ++bit) {
          std::string damaged = bytes;
          damaged[at] = static_cast<char>(damaged[at] ^ (1 << bit));
          Try(path, damaged, original,
              std::string(name) + " byte " + std::to_string(at) + " bit " + std::to_string(bit),
              &counts);
        }
      }
    }
    EXPECT_EQ(counts.changed, 0) << name << ": " << counts.first_bad;
    EXPECT_EQ(counts.unclear, 0) << name << ": " << counts.first_bad;
    EXPECT_GT(counts.refused, 0) << name;
  }
}

TEST(LogMatDamage, MessageNamesTheVariableAndItsByte) {
  TemporaryDirectory dir("mat_message");
  const fs::path path = dir.path() / "log.mat";
  // log_listed_z.mat: ilc_columns, ilc_units, t, q_m1, ... each compressed.
  const std::string bytes = Bytes(Data("log_listed_z.mat"));
  const std::vector<Element> elements = Elements(bytes);
  ASSERT_GE(elements.size(), 4u);
  const Element q = elements[3];
  const std::size_t kept = q.bytes / 2;
  Put(path, bytes.substr(0, q.at + 8 + kept));
  try {
    ilc::ReadLog(path);
    FAIL() << "a cut file was read";
  } catch (const ilc::InputError& e) {
    EXPECT_EQ(std::string(e.what()),
              path.string() + ": variable 'q_m1' at byte " + std::to_string(q.at) +
                  ": compressed data ends early (expected " + std::to_string(q.bytes) +
                  " bytes, the file holds " + std::to_string(kept) + ")");
  }
  // The same variable's checksum (the last 4 bytes of its zlib stream).
  std::string flipped = bytes;
  const std::size_t last = q.at + 8 + q.bytes - 1;
  flipped[last] = static_cast<char>(flipped[last] ^ 1);
  Put(path, flipped);
  try {
    ilc::ReadLog(path);
    FAIL() << "a file with a wrong checksum was read";
  } catch (const ilc::InputError& e) {
    const std::string message = e.what();
    EXPECT_EQ(message.rfind(path.string() + ": variable 'q_m1' at byte ", 0), 0u) << message;
    EXPECT_NE(message.find("incorrect data check"), std::string::npos) << message;
  }
}

TEST(LogMatDamage, LogsWrittenByWriteLogListTheirColumnsFirst) {
  // WriteLog's .mat files are refused when cut after any column, too.
  TemporaryDirectory dir("mat_written");
  Eigen::MatrixXd data(5, 3);
  for (int k = 0; k < 5; ++k) data.row(k) << 0.01 * k, k * k, -k;
  const ilc::Log log({"t", "x", "y"}, {"s", "m", "N"}, data);
  const fs::path written = dir.path() / "written.mat";
  ilc::WriteLog(written, log);
  const std::string bytes = Bytes(written);
  const std::vector<Element> elements = Elements(bytes);
  ASSERT_EQ(elements.size(), 5u);  // ilc_columns, ilc_units, t, x, y
  const fs::path path = dir.path() / "log.mat";
  for (std::size_t i = 1; i < elements.size(); ++i) {
    Put(path, bytes.substr(0, elements[i].at));
    EXPECT_THROW(ilc::ReadLog(path), ilc::InputError) << "cut before element " << i;
  }
  EXPECT_TRUE(Identical(ilc::ReadLog(written), log));
}

}  // namespace

namespace {

// Found by fuzz/fuzz_log_mat.cpp: no level-5 header, so matio took the file
// for level 4 and sized a buffer from a header claiming 2^30 x 2^30 values
// (a stall, then out of memory). The level-4 headers are checked now.
TEST(LogMatDamage, Level4HeaderClaimingMoreThanTheFileIsRefused) {
  const fs::path p = Data("log_fuzz_level4_huge.mat");
  EXPECT_THROW(ilc::ReadLog(p), ilc::InputError);
}

// A valid level-4 file (written by matio) reads, and each cut of it is
// refused.
TEST(LogMatDamage, Level4FileReadsAndItsCutsAreRefused) {
  TemporaryDirectory dir("mat_v4");
  const fs::path p = dir.path() / "v4.mat";
  {
    mat_t* mat = Mat_CreateVer(p.c_str(), nullptr, MAT_FT_MAT4);
    ASSERT_NE(mat, nullptr);
    double t[6], x[6];
    for (int k = 0; k < 6; ++k) {
      t[k] = 0.5 * k;
      x[k] = k * k;
    }
    std::size_t dims[2] = {6, 1};
    for (auto [name, values] : {std::pair<const char*, double*>{"t", t}, {"x", x}}) {
      matvar_t* v = Mat_VarCreate(name, MAT_C_DOUBLE, MAT_T_DOUBLE, 2, dims, values, 0);
      ASSERT_EQ(Mat_VarWrite(mat, v, MAT_COMPRESSION_NONE), 0);
      Mat_VarFree(v);
    }
    Mat_Close(mat);
  }
  const ilc::Log log = ilc::ReadLog(p);
  ASSERT_EQ(log.names(), (std::vector<std::string>{"t", "x"}));
  EXPECT_EQ(log.data()(5, 1), 25.0);
  const std::string bytes = Bytes(p);
  const fs::path cut = dir.path() / "cut.mat";
  int refused = 0;
  for (std::size_t n = 0; n < bytes.size(); ++n) {
    Put(cut, bytes.substr(0, n));
    try {
      const ilc::Log partial = ilc::ReadLog(cut);
      // Cut exactly after variable t: a complete file without x.
      EXPECT_EQ(partial.names(), (std::vector<std::string>{"t"})) << n;
    } catch (const ilc::InputError&) {
      ++refused;
    }
  }
  EXPECT_GE(refused, static_cast<int>(bytes.size()) - 1);
}

}  // namespace
