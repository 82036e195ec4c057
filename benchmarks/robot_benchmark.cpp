// Closed-loop simulation of the LCD substrate transfer robot:
// the full Simulate of the Joint 6 loading task at the top position
// (z_h = 6.1 m, 5.2 s, 5201 control samples at 1 kHz, 10 RK4 substeps each)
// with the shipped parameters, payload on and tracker noise.
//
// Counters:
//  - samples, simulated_s: length of the run;
//  - real_time_factor: simulated time over wall-clock time of Simulate;
//  - cpu_real_time_factor: simulated time over the thread's CPU time (what
//    the run costs with a core to itself; the machine may be shared);
//  - allocs_per_run: heap blocks allocated by one Simulate (memory.h);
//  - allocs_per_step: the marginal heap blocks per control step, from two
//    runs that differ only in the dwell (1000 steps apart): setup
//    allocations cancel, so anything per step shows here;
//  - tip_x_rms_mm: the run's tip X error RMS (the calibrated 1.5-2.5 mm),
//    so the timed run is the one the tests check;
//  - load_average: the 1-minute load average when the case began.
// Run: scripts/benchmarks.sh RobotSimulate (results/robot_benchmark.json).

#include <benchmark/benchmark.h>

#include <cmath>
#include <cstdlib>
#include <ctime>

#include "ilc/io/config.h"
#include "ilc/robot/parameters_io.h"
#include "ilc/robot/simulator.h"
#include "memory.h"

namespace {

using namespace ilc::robot;

RobotParameters Shipped() {
  return ReadRobotParameters(
      ilc::ConfigNode::LoadFile(ILC_SOURCE_DIR "/data/robots/lcd_robot.yaml"));
}

double ThreadCpuSeconds() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

double Rms(const Eigen::VectorXd& v) { return std::sqrt(v.squaredNorm() / v.size()); }

void JointSixTask(benchmark::State& state) {
  double load[1] = {0.0};
  if (getloadavg(load, 1) < 1) load[0] = -1.0;
  const RobotParameters p = Shipped();
  const RobotModel model(p, true);
  TaskOptions task;  // Joint 6, 6.1 m, 0.5 + 1.6 + 1.0 + 1.6 + 0.5 s
  const Reference ref = BuildTaskReference(model, task);
  TaskOptions shorter = task;
  shorter.dwell_s = task.dwell_s - 1.0;
  const Reference ref_short = BuildTaskReference(model, shorter);
  const SimulationOptions options;

  double allocs_long = 0.0, allocs_short = 0.0;
  {
    const ilc::bench::HeapScope scope;
    benchmark::DoNotOptimize(Simulate(p, ref, options).tip_x_error.data());
    allocs_long = scope.allocations();
  }
  {
    const ilc::bench::HeapScope scope;
    benchmark::DoNotOptimize(Simulate(p, ref_short, options).tip_x_error.data());
    allocs_short = scope.allocations();
  }

  double wall = 0.0, cpu = 0.0, simulated = 0.0, allocs = 0.0, rms = 0.0;
  for (auto _ : state) {
    const ilc::bench::HeapScope scope;
    const double cpu_start = ThreadCpuSeconds();
    const SimulationResult r = Simulate(p, ref, options);
    cpu += ThreadCpuSeconds() - cpu_start;
    allocs = scope.allocations();
    wall += r.wall_time_s;
    simulated += r.time(r.time.size() - 1);
    rms = Rms(r.tip_x_error) * 1e3;
    benchmark::DoNotOptimize(r.tip_x_error.data());
  }
  const double steps = static_cast<double>(ref.samples() - ref_short.samples());
  state.counters["samples"] = static_cast<double>(ref.samples());
  state.counters["simulated_s"] = static_cast<double>(ref.samples() - 1) * ref.sample_time;
  state.counters["real_time_factor"] = wall > 0 ? simulated / wall : 0.0;
  state.counters["cpu_real_time_factor"] = cpu > 0 ? simulated / cpu : 0.0;
  state.counters["allocs_per_run"] = allocs;
  state.counters["allocs_per_step"] = (allocs_long - allocs_short) / steps;
  state.counters["heap_counted"] = ilc::bench::HeapCounting() ? 1.0 : 0.0;
  state.counters["tip_x_rms_mm"] = rms;
  state.counters["load_average"] = load[0];
}

BENCHMARK(JointSixTask)
    ->Name("RobotSimulate/joint6_task/height:6.1")
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->Iterations(5);

}  // namespace

BENCHMARK_MAIN();
