// studies/src/trial_loop.cpp, which the workflow harnesses link for the
// learning design and the sandbox's trial loop, also holds the robot's
// trial plant (RobotTrialPlant), which calls robot::Simulate. No harness
// builds a robot plant, and the robot sources are not compiled into the
// fuzz build: this definition satisfies the link and aborts (a reported
// crash) if a harness ever reaches it.
#include <cstdio>
#include <cstdlib>

#include "ilc/robot/simulator.h"

namespace ilc::robot {

SimulationResult Simulate(const RobotParameters& /*parameters*/, const Reference& /*reference*/,
                          const SimulationOptions& /*options*/, const SimulationInputs& /*inputs*/) {
  std::fputs("fuzz: robot::Simulate reached from a harness, which should never happen\n", stderr);
  std::abort();
}

}  // namespace ilc::robot
