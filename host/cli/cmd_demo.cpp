// `dpga demo` (scripts/demo): the main job on the embedded default, end to end, by running this
// same binary's subcommands (no duplicated code): record Ring demonstrations -> oracle annotation
// -> train DP-GA (default) and DP -> quantize both -> evaluate both through the target library
// (DP-GA without / with oracle correction, DP without: it takes no keypoints) in all four
// conditions -> merged table, bar chart, one video per condition. Steps whose output exists are
// skipped, so an interrupted demo resumes.
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>

#include "cli/command.h"
#include "util/error.h"

namespace {

namespace fs = std::filesystem;
using dpga::Error;
using dpga::require;

struct DemoArgs {
  std::string out = "runs/demo", config = "models/configs/m7.json";
  bool quick = false;
  int episodes = -1, steps = -1, rollouts = -1, threads = 2;
} args;

std::string self_exe() {
  std::error_code ec;
  fs::path p = fs::read_symlink("/proc/self/exe", ec);
  require(!ec, "cannot locate the dpga binary (/proc/self/exe)");
  return p.string();
}

std::chrono::steady_clock::time_point t_start;

void stage(const std::string& title, const std::string& cmd, const std::string& done_file) {
  const double t = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count();
  if (!done_file.empty() && fs::exists(done_file)) {
    std::fprintf(stderr, "[demo %5.0fs] %s: exists, skipped (%s)\n", t, title.c_str(), done_file.c_str());
    return;
  }
  std::fprintf(stderr, "[demo %5.0fs] %s\n  $ %s\n", t, title.c_str(), cmd.c_str());
  const int rc = std::system(cmd.c_str());
  require(rc == 0, title + " failed (exit " + std::to_string(WEXITSTATUS(rc)) + "): " + cmd);
}

void run() {
  t_start = std::chrono::steady_clock::now();
  const int episodes = args.episodes > 0 ? args.episodes : (args.quick ? 4 : 30);
  const int steps = args.steps > 0 ? args.steps : (args.quick ? 30 : 600);
  const int rollouts = args.rollouts > 0 ? args.rollouts : (args.quick ? 1 : 10);
  require(args.threads >= 1, "--threads must be >= 1");
  const std::string bin = self_exe(), o = args.out;
  fs::create_directories(o + "/data");
  if (args.quick)
    std::printf("dpga demo --quick: SMALL NUMBERS (%d demos, %d training steps, %d rollout per condition) - "
                "a smoke run of the whole chain, not a result\n",
                episodes, steps, rollouts);
  std::fflush(stdout);
  const std::string th = " --threads " + std::to_string(args.threads);
  stage("record " + std::to_string(episodes) + " Ring demonstrations",
        bin + " record --task ring --condition demo --episodes " + std::to_string(episodes) + " --seed 0 --out " + o +
            "/data/raw.h5 --target-jitter 0.03 --successful-only",
        o + "/data/raw.h5");
  // The Ring recipe of docs/results/sim.md "Label coverage": the pole within +-3 cm of each demo
  // position, and labels in every frame (no occlusion check), so that training routes the override
  // path through the carry and the placement, where a corrected rollout uses it.
  stage("annotate with the oracle (projected truth, LK tracking, labels in every frame)",
        bin + " annotate " + o + "/data/raw.h5 --oracle --min-ncc 0 --drift-radius 0 --reacquire-ncc 0 --out " + o +
            "/data/ring.h5",
        o + "/data/ring.h5");
  for (const std::string v : {"default", "dp"})
    stage("train " + v + " (" + std::to_string(steps) + " steps)",
          bin + " train --config " + args.config + " --variant " + v + " --data " + o + "/data/ring.h5 --out " + o +
              "/train_" + v + " --steps " + std::to_string(steps) + " --seed 0" + th,
          o + "/train_" + v + "/final.ckpt");
  for (const std::string v : {"default", "dp"})
    stage("quantize " + v + " -> .dpga (target library blob)",
          bin + " quantize --ckpt " + o + "/train_" + v + "/final.ckpt --data " + o + "/data/ring.h5 --out " + o +
              "/dpga_" + v + ".dpga" +
              // --quick: the int16 selection's trials dominate a small run; fewer windows keep it short.
              (args.quick ? " --calib 16 --heldout 8 --int16-select 4" : ""),
          o + "/dpga_" + v + ".dpga");
  const std::string ev = bin + " eval --task ring --conditions id,pos-ood,app-ood,pos-app-ood --rollouts " +
                         std::to_string(rollouts) + " --seed 0" + th;
  stage("evaluate DP-GA (target library in the loop), no correction",
        ev + " --policy " + o + "/dpga_default.dpga --correct none --out " + o + "/eval_dpga_none --video " + o +
            "/videos",
        o + "/eval_dpga_none/rollouts.csv");
  stage("evaluate DP-GA (target library in the loop), oracle first-frame correction + target tracker",
        ev + " --policy " + o + "/dpga_default.dpga --correct oracle --click-noise 1 --out " + o +
            "/eval_dpga_oracle --video " + o + "/videos",
        o + "/eval_dpga_oracle/rollouts.csv");
  stage("evaluate DP (target library in the loop)",
        ev + " --policy " + o + "/dpga_dp.dpga --correct none --out " + o + "/eval_dp", o + "/eval_dp/rollouts.csv");
  stage("table", bin + " eval --report " + o + "/eval_dpga_none/rollouts.csv " + o + "/eval_dpga_oracle/rollouts.csv " +
                     o + "/eval_dp/rollouts.csv --out " + o,
        "");
  const double t = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count();
  std::printf("\ndemo done in %.0f s%s: table %s/table.md, chart %s/success.png, videos %s/videos/\n", t,
              args.quick ? " (--quick: small numbers)" : "", o.c_str(), o.c_str(), o.c_str());
}

dpga::cli::Command demo_command("demo", "the whole chain on the embedded default (record -> ... -> eval table)",
                                [](CLI::App& app) {
  app.add_option("--out", args.out, "output directory (default runs/demo); existing stages are reused");
  app.add_flag("--quick", args.quick, "a few minutes with small numbers (says so in its output)");
  app.add_option("--config", args.config, "model config");
  app.add_option("--episodes", args.episodes, "demonstrations (default 30, --quick 4)");
  app.add_option("--steps", args.steps, "training steps per policy (default 600, --quick 30)");
  app.add_option("--rollouts", args.rollouts, "rollouts per condition (default 10, --quick 1)");
  app.add_option("--threads", args.threads, "threads for training and evaluation");
  app.callback(run);
}, 990);

}  // namespace
