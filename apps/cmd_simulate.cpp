// `ilc simulate --out DIR [--height M] [--payload on|off] [--task j6|j5]
//   [--params FILE] [--seed N] [--tracker-noise M] [--link-counts N]
//   [--link-resolution M] [--corrections FILE] [--quiet]`
// `ilc simulate --out DIR --excite JOINT [--signal chirp|multisine]
//   [--amplitude A] [--f-min HZ] [--f-max HZ] [--duration S] [--ramp S]
//   [--components K] [--extension M] [--height M] ...`
// One closed-loop run of the simulated robot (studies/simulate_study.h):
// the loading/unloading task, optionally with the reference corrections
// that `ilc update` wrote, or an identification excitation. Writes
// DIR/log.csv, DIR/summary.json and the paper's fig. 4 as DIR/figure4.png
// and DIR/figure4.svg.
#include <iostream>
#include <memory>
#include <string>

#include "cli_checks.h"
#include "commands.h"
#include "ilc/plot/progress.h"
#include "ilc/robot/parameters_io.h"
#include "ilc/studies/simulate_study.h"

namespace ilc::app {
namespace {

struct SimulateCommandOptions {
  std::string out;
  std::string params = robot::ShippedRobotParametersFile(ExecutablePath()).string();
  studies::SimulateStudyOptions study;
  // The command line's names of the typed options.
  std::string payload = studies::SimulateStudyOptions{}.payload ? "on" : "off";
  std::string task = studies::TaskName(studies::SimulateStudyOptions{}.task);
  std::string signal = studies::SignalName(studies::SimulateStudyOptions{}.excitation.signal);
  std::string corrections;
  bool quiet = false;
};

void RunSimulate(SimulateCommandOptions& o) {
  studies::SimulateStudyOptions& s = o.study;
  s.parameter_file = o.params;
  s.corrections_file = o.corrections;
  s.payload = o.payload == "on";
  s.task = o.task == "j5" ? robot::TaskKind::kJoint5 : robot::TaskKind::kJoint6;
  s.excitation.signal = o.signal == "multisine" ? robot::ExcitationOptions::Signal::kMultisine
                                                : robot::ExcitationOptions::Signal::kChirp;
  std::unique_ptr<ProgressReporter> progress;
  s.progress = [&](Eigen::Index done, Eigen::Index total, double simulated_s) {
    if (done == 0) {
      ProgressOptions p;
      p.quiet = o.quiet;
      p.unit = "samples";
      progress = std::make_unique<ProgressReporter>("simulate", total, p);
      return;
    }
    progress->Update(done, FormatDuration(simulated_s) + " simulated");
  };
  studies::CheckSimulateOutputDir(s, o.out);
  const studies::SimulateStudyResult result = studies::RunSimulateStudy(s);
  if (progress) progress->Finish();
  PlotOptions plot_options;
  plot_options.quiet = o.quiet;
  const studies::SimulateOutputs w = studies::WriteSimulateOutputs(result, o.out, plot_options);
  std::cout << studies::SimulateReport(result, w);
}

}  // namespace

void RegisterSimulateCommand(CLI::App& app) {
  auto o = std::make_shared<SimulateCommandOptions>();
  CLI::App* cmd = app.add_subcommand(
      "simulate",
      "Simulate the LCD substrate transfer robot in closed loop (the Joint 6/5 loading task or "
      "an identification excitation): log.csv, summary.json, figure4.png/.svg");
  cmd->add_option("--out,-o", o->out, "Output directory (created if missing)")->required();
  cmd->add_option("--params", o->params, "Robot parameter file (YAML)")->capture_default_str();
  cmd->add_option("--height", o->study.height_m,
                  "Hand height z_h, m (1.6 .. 6.1 for the shipped robot)")
      ->capture_default_str();
  cmd->add_option("--payload", o->payload, "Glass substrate on the Joint 6 hand")
      ->capture_default_str()
      ->check(CLI::IsMember({"on", "off"}));
  CLI::Option* task = cmd->add_option("--task", o->task, "Loading task of the Joint 6 or 5 hand")
                          ->capture_default_str()
                          ->check(CLI::IsMember({"j6", "j5"}));
  cmd->add_option("--seed", o->study.sensors.seed, "Seed of the tracker noise")
      ->capture_default_str();
  cmd->add_option("--tracker-noise", o->study.sensors.tracker_noise_m,
                  "Laser tracker noise, standard deviation per axis, m")
      ->capture_default_str()
      ->check(NonNegative("a noise level in m"));
  cmd->add_option("--link-counts", o->study.sensors.link_encoder_counts_per_rev,
                  "Load-side encoders of the rotary Joints 2, 5, 6 in the log's q_l columns, "
                  "counts per turn (0: the true load positions)")
      ->capture_default_str()
      ->check(NonNegative("counts per turn"));
  cmd->add_option("--link-resolution", o->study.sensors.link_scale_resolution_m,
                  "Linear scales of the prismatic Joints 1, 3, 4 in the log's q_l columns, m "
                  "(0: the true load positions)")
      ->capture_default_str()
      ->check(NonNegative("a resolution in m"));
  CLI::Option* excite =
      cmd->add_option("--excite", o->study.excite_joint,
                      "Excite this joint (1..6) at a fixed posture instead of running the task")
          ->check(JointNumber());
  task->excludes(excite);
  cmd->add_option("--corrections", o->corrections,
                  "Reference corrections of the task run (corrections.csv of `ilc update`: time "
                  "column t, r_q1 and r_q2 in motor rad)")
      ->excludes(excite);
  auto& e = o->study.excitation;
  // An option of the excitation: shown with its default, checked, only with --excite.
  auto excitation = [&](const char* name, auto& value, const char* help, CLI::Validator check) {
    cmd->add_option(name, value, help)->capture_default_str()->check(check)->needs(excite);
  };
  excitation("--signal", o->signal, "Excitation signal", CLI::IsMember({"chirp", "multisine"}));
  excitation("--amplitude", e.amplitude, "Excitation amplitude, load units (m or rad)",
             NonNegative("an amplitude"));
  excitation("--f-min", e.f_min_hz, "Lowest excitation frequency, Hz",
             Positive("a frequency in Hz"));
  excitation("--f-max", e.f_max_hz, "Highest excitation frequency, Hz",
             Positive("a frequency in Hz"));
  excitation("--duration", e.duration_s, "Excitation length, s", Positive("a duration in s"));
  excitation("--ramp", e.ramp_s, "Raised-cosine fade in and out, s",
             NonNegative("a duration in s"));
  excitation("--components", e.multisine_components,
             "Multisine components (log-spaced, Schroeder phases)", CLI::Range(1, 10000));
  cmd->add_option("--extension", e.extension_m, "Wrist extension of the Joint 6 hand, m")
      ->capture_default_str()
      ->needs(excite);
  cmd->add_flag("--quiet,-q", o->quiet, "No progress on stderr");
  cmd->callback([o] { RunSimulate(*o); });
}

}  // namespace ilc::app
