// libFuzzer harness: ConfigNode::Parse on YAML/JSON text, then a small
// schema read the way the commands read theirs (RequireOnlyKeys on every
// map, Get with and without defaults, ranges, vectors and matrices).
#include <Eigen/Core>
#include <cstddef>
#include <cstdint>
#include <exception>
#include <string>

#include "ilc/io/config.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    const ilc::ConfigNode root = ilc::ConfigNode::Parse(text, "fuzz.yaml");
    root.RequireOnlyKeys({"name", "trials", "gain", "enabled", "plant", "inputs", "laws"});
    (void)root.Get<std::string>("name", "x");
    (void)root.GetInRange<int>("trials", 1, 1000, 10);
    (void)root.Get<double>("gain", 1.0);
    (void)root.Get<bool>("enabled", true);
    if (root.Has("plant")) {
      const ilc::ConfigNode plant = root["plant"];
      plant.RequireOnlyKeys({"A", "B", "Ts"});
      (void)plant.Get<Eigen::MatrixXd>("A").sum();
      (void)plant.Get<Eigen::VectorXd>("B", Eigen::VectorXd::Zero(1)).sum();
      (void)plant.GetPositive<double>("Ts");
    }
    if (root.Has("inputs")) (void)root.Get<std::vector<int>>("inputs").size();
    if (root.Has("laws")) {
      for (const ilc::ConfigNode& law : root["laws"].Elements()) {
        law.RequireOnlyKeys({"type", "weights"});
        (void)law.Get<std::string>("type");
        (void)law.Get<std::vector<double>>("weights", {}).size();
      }
    }
  } catch (const std::exception&) {
  }
  return 0;
}
