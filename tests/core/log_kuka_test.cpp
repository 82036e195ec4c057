// The real KUKA KR300 logs (../shared/data/kuka-kr300, see its README):
// 2501 samples at 4 ms, 43 columns, time stamps stored in single precision.
// Skipped where the folder is absent.

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <numbers>

#include "ilc/io/log.h"

namespace fs = std::filesystem;

namespace {
fs::path KukaDir() { return fs::path(ILC_SOURCE_DIR) / ".." / "shared" / "data" / "kuka-kr300"; }

fs::path KukaLog(const std::string& name) {
  const fs::path p = KukaDir() / name;
  return fs::exists(p) ? p : fs::path();
}
}  // namespace

TEST(LogKuka, ReadsTrajectoryAWithKnownEntries) {
  const fs::path p = KukaLog("rec_FF_A_08ms.csv");
  if (p.empty()) GTEST_SKIP() << "no KUKA logs at " << KukaDir();
  const ilc::Log log = ilc::ReadLog(p);
  EXPECT_EQ(log.NumSamples(), 2501);
  EXPECT_EQ(log.NumColumns(), 43);
  EXPECT_EQ(log.names().front(), "t");
  EXPECT_EQ(log.names()[1], "q_mot_deg_1");
  EXPECT_EQ(log.names().back(), "q_ref_deg_6");
  EXPECT_NEAR(log.SampleTime(), 0.004, 1e-6);
  // Values as printed on the file's first, second and last data lines.
  EXPECT_EQ(log.Time()(0), 0.0);
  EXPECT_EQ(log.Time()(1), 0.0039999999);
  EXPECT_EQ(log.Time()(2500), 9.99999975);
  EXPECT_EQ(log.Column("q_mot_deg_1")(0), 0.0596790024);
  EXPECT_EQ(log.Column("q_mot_deg_3")(0), -0.103125703);
  EXPECT_EQ(log.Column("q_se_deg_1")(0), -0.0208258357);
  EXPECT_EQ(log.Column("tau_abs_Nm_3")(0), -16.616066);
  EXPECT_EQ(log.Column("qd_mot_dps_5")(0), -1.48219694e-323);  // subnormal
  EXPECT_EQ(log.Column("q_mot_deg_1")(1), 0.0597644751);
  EXPECT_EQ(log.Column("q_mot_deg_1")(2500), -0.000701789727);
  EXPECT_TRUE(std::signbit(log.Column("q_ref_deg_1")(1)));  // "-0"
}

TEST(LogKuka, SelectsAxisOneInRadians) {
  const fs::path p = KukaLog("rec_FF_A_08ms.csv");
  if (p.empty()) GTEST_SKIP() << "no KUKA logs at " << KukaDir();
  ilc::LogReadOptions options;
  options.columns = {"q_mot_deg_1", "q_se_deg_1", "tau_abs_Nm_1"};
  options.rename = {
      {"q_mot_deg_1", "q_mot_1"}, {"q_se_deg_1", "q_se_1"}, {"tau_abs_Nm_1", "tau_1"}};
  options.scale = {{"q_mot_deg_1", std::numbers::pi / 180}, {"q_se_deg_1", std::numbers::pi / 180}};
  options.units = {
      {"t", "s"}, {"q_mot_deg_1", "rad"}, {"q_se_deg_1", "rad"}, {"tau_abs_Nm_1", "N m"}};
  const ilc::Log log = ilc::ReadLog(p, options);
  EXPECT_EQ(log.names(), (std::vector<std::string>{"t", "q_mot_1", "q_se_1", "tau_1"}));
  EXPECT_EQ(log.units(), (std::vector<std::string>{"s", "rad", "rad", "N m"}));
  EXPECT_DOUBLE_EQ(log.Column("q_mot_1")(0), 0.0596790024 * std::numbers::pi / 180);
  EXPECT_DOUBLE_EQ(log.Column("q_se_1")(1), -0.0207445704 * std::numbers::pi / 180);
  EXPECT_EQ(log.Column("tau_1")(0), 2.09807038);
  // The README: deflection q_mot - q_se on axis 1 up to about 0.17 degrees.
  const double deflection =
      (log.Column("q_mot_1") - log.Column("q_se_1")).cwiseAbs().maxCoeff() * 180 / std::numbers::pi;
  EXPECT_GT(deflection, 0.15);
  EXPECT_LT(deflection, 0.19);
}

TEST(LogKuka, ThreeTrajectoriesShareOneLayout) {
  const fs::path a = KukaLog("rec_FF_A_08ms.csv"), b = KukaLog("rec_FF_B_08ms.csv"),
                 c = KukaLog("rec_FF_C_08ms.csv");
  if (a.empty() || b.empty() || c.empty()) GTEST_SKIP() << "no KUKA logs at " << KukaDir();
  const ilc::Log la = ilc::ReadLog(a);
  EXPECT_NO_THROW(ilc::CheckCompatible(la, ilc::ReadLog(b)));
  EXPECT_NO_THROW(ilc::CheckCompatible(la, ilc::ReadLog(c)));
}
