// `dpga eval`: closed-loop rollouts of float checkpoints or .dpga models (target library in the
// loop) in the ODE tasks, with optional first-frame correction; CSV, markdown table, bar chart,
// videos. `dpga eval --report CSV...` rebuilds the table from earlier runs. docs/eval.md.
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <set>

#include <nlohmann/json.hpp>

#include "cli/command.h"
#include "dpga/dpga.h"
#include "eval/report.h"
#include "eval/rollout.h"
#include "sim/conditions.h"
#include "sim/env.h"
#include "util/atomic_file.h"
#include "util/error.h"
#include "util/progress.h"

namespace {

struct EvalArgs {
  std::vector<std::string> policies, reports, clicks, paired;
  std::string task = "ring", conditions = "id,pos-ood,app-ood,pos-app-ood", correct = "none", override_spec = "all";
  std::string out, video, trace, label, cameras, sampler = "ddim", track = "tracker";
  std::string sampler_noise = "host";
  int rollouts = 10, threads = 2, ddim_steps = 0;
  double ddim_eta = -1;
  uint64_t seed = 0;
  double click_noise = 0, track_noise = 0;
  std::string track_loss = "hold";
  double track_min_ncc = 0;
  int track_template = 11;
  bool json = false, quiet = false;
} args;

namespace fs = std::filesystem;
using namespace dpga;

std::vector<std::string> split_commas(const std::string& s) {
  std::vector<std::string> out;
  size_t a = 0;
  while (a <= s.size()) {
    size_t b = s.find(',', a);
    if (b == std::string::npos) b = s.size();
    if (b > a) out.push_back(s.substr(a, b - a));
    a = b + 1;
  }
  return out;
}

// NAME_OR_INDEX=U,V[@camera]
eval::Click parse_click(const std::string& s, const std::vector<std::string>& names, const std::vector<uint8_t>& dyn,
                        const std::vector<std::string>& cameras) {
  const size_t eq = s.find('=');
  require(eq != std::string::npos, "--click '" + s + "': expected NAME=U,V[@camera]");
  std::string key = s.substr(0, eq), rest = s.substr(eq + 1), cam;
  const size_t at = rest.find('@');
  if (at != std::string::npos) {
    cam = rest.substr(at + 1);
    rest = rest.substr(0, at);
  }
  eval::OverrideSelection sel = eval::parse_override(key + (cam.empty() ? "" : "@" + cam), names, dyn, cameras);
  require(sel.items.size() == 1, "--click '" + s + "': names one keypoint");
  const auto uv = split_commas(rest);
  require(uv.size() == 2, "--click '" + s + "': expected U,V");
  eval::Click c;
  c.camera = std::max(0, sel.items[0].first);
  c.keypoint = sel.items[0].second;
  try {
    c.u = std::stod(uv[0]);
    c.v = std::stod(uv[1]);
  } catch (const std::exception&) {
    throw Error("--click '" + s + "': U,V must be numbers");
  }
  return c;
}

void write_reports(const std::vector<eval::CsvRow>& rows, const std::string& task, bool write_csv) {
  const std::vector<eval::TableRow> table = eval::summarize(rows);
  const std::string md = eval::format_table(table, task);
  const std::string diag = eval::format_diagnostics(rows);
  if (!args.out.empty()) {
    fs::create_directories(args.out);
    if (write_csv) write_file_atomically(args.out + "/rollouts.csv", eval::format_csv(rows));
    write_file_atomically(args.out + "/table.md", md);
    if (!diag.empty()) write_file_atomically(args.out + "/diagnostics.md", diag);
    eval::write_chart(args.out + "/success.png", table, task);
  }
  if (args.json) {
    nlohmann::json j = nlohmann::json::array();
    for (const auto& t : table) {
      nlohmann::json r = {{"policy", t.label}, {"variant", t.variant}, {"model", t.kind},
                          {"correction", t.correction}, {"seeds", t.seeds}};
      for (size_t c = 0; c < t.mean.size(); ++c)
        r[eval::kTableConditions[c]] = {{"mean", std::isnan(t.mean[c]) ? nlohmann::json() : nlohmann::json(t.mean[c])},
                                        {"std", std::isnan(t.stddev[c]) ? nlohmann::json() : nlohmann::json(t.stddev[c])},
                                        {"rollouts", t.rollouts[c]}};
      j.push_back(r);
    }
    std::printf("%s\n", nlohmann::json{{"task", task}, {"rows", j}, {"out", args.out}}.dump(2).c_str());
  } else {
    std::printf("%s", md.c_str());
    if (!diag.empty()) std::printf("\n%s", diag.c_str());
  }
}

// --paired A.csv:B.csv ...: the paired comparison of two evaluations of the same rollouts.
void run_paired() {
  require(args.policies.empty() && args.reports.empty(), "--paired compares CSVs; it takes no --policy or --report");
  std::vector<eval::RunPair> runs;
  std::string a_name, b_name;
  std::vector<std::pair<std::string, std::string>> files;  // every argument checked before any is read
  std::set<std::string> seen;                              // a CSV counted twice would double its pairs' weight
  for (const std::string& p : args.paired) {
    const size_t colon = p.find(':');
    require(colon != std::string::npos && colon > 0 && colon + 1 < p.size(),
            "--paired '" + p + "': expected A.csv:B.csv");
    files.emplace_back(p.substr(0, colon), p.substr(colon + 1));
    for (const std::string& f : {files.back().first, files.back().second})
      require(seen.insert(fs::weakly_canonical(f).string()).second,
              "--paired: " + f + " is given more than once");
  }
  for (const auto& [a_csv, b_csv] : files) {
    runs.emplace_back(eval::read_csv(a_csv), eval::read_csv(b_csv));
    require(!runs.back().first.empty() && !runs.back().second.empty(),
            "--paired '" + a_csv + ":" + b_csv + "': a CSV holds no rollouts");
    auto name = [](const eval::CsvRow& r) { return r.label + " " + r.variant + " " + r.kind; };
    if (a_name.empty()) a_name = name(runs.back().first[0]), b_name = name(runs.back().second[0]);
  }
  const std::string md = eval::format_paired(eval::compare_paired(runs), a_name, b_name);
  if (!args.out.empty()) {
    fs::create_directories(args.out);
    write_file_atomically(args.out + "/paired.md", md);
  }
  std::printf("%s", md.c_str());
}

void run() {
  if (!args.paired.empty()) {
    run_paired();
    return;
  }
  if (!args.reports.empty()) {
    require(args.policies.empty(), "--report rebuilds a table from CSVs; it takes no --policy");
    std::vector<eval::CsvRow> rows;
    for (const auto& p : args.reports) {
      auto r = eval::read_csv(p);
      rows.insert(rows.end(), r.begin(), r.end());
    }
    require(!rows.empty(), "--report: the CSVs hold no rollouts");
    write_reports(rows, rows[0].task, true);
    return;
  }
  require(!args.policies.empty(), "--policy is required (one checkpoint or .dpga per training seed)");
  require(args.rollouts >= 1, "--rollouts must be >= 1");
  require(args.threads >= 1, "--threads must be >= 1");
  require(args.click_noise >= 0, "--click-noise must be >= 0");
  eval::RolloutOptions ro;
  ro.correction = eval::parse_correction(args.correct);
  ro.click_noise_px = args.click_noise;
  require(args.track_noise >= 0, "--track-noise must be >= 0");
  ro.track_noise_px = args.track_noise;
  require(args.track == "tracker" || args.track == "truth", "--track must be tracker or truth, not '" + args.track + "'");
  ro.track_truth = args.track == "truth";
  // Truth replaces the dynamic clicks from the first frame on, so it is a study of the oracle
  // without click noise; noise on the tracked keypoints is --track-noise.
  require(!ro.track_truth || (ro.correction == eval::Correction::kOracle && args.clicks.empty() && args.click_noise == 0),
          "--track truth needs --correct oracle without --click / --click-noise");
  require(args.track_noise == 0 || ro.correction != eval::Correction::kNone || !args.clicks.empty(),
          "--track-noise needs a correction (--correct oracle | interactive, or --click): it perturbs the overrides");
  require(args.sampler == "ddim" || args.sampler == "ddpm", "--sampler must be ddim or ddpm, not '" + args.sampler + "'");
  require(args.ddim_steps >= 0, "--ddim-steps must be >= 0");
  require(args.sampler == "ddim" || args.ddim_steps == 0, "--ddim-steps needs --sampler ddim");
  ro.sampling.ddpm = args.sampler == "ddpm";
  ro.sampling.ddim_steps = args.ddim_steps;
  require(args.ddim_eta < 0 || (args.ddim_eta <= 1 && args.sampler == "ddim"), "--ddim-eta must be in [0, 1] with --sampler ddim");
  ro.sampling.ddim_eta = args.ddim_eta;
  require(args.sampler_noise == "host" || args.sampler_noise == "target",
          "--sampler-noise must be host or target, not '" + args.sampler_noise + "'");
  ro.sampling.target_noise = args.sampler_noise == "target";
  require(args.track_loss == "hold" || args.track_loss == "release",
          "--track-loss must be hold or release, not '" + args.track_loss + "'");
  ro.track_loss.release = args.track_loss == "release";
  ro.track_loss.min_ncc = args.track_min_ncc;
  ro.track_loss.template_side = args.track_template;
  (void)eval::to_target_rule(ro.track_loss);  // range checks with the flags' names, before any work
  require(!ro.track_truth || ro.track_loss.is_default(), "--track truth has no lost tracks: it takes no --track-loss / --track-min-ncc");
  if (!args.out.empty()) {
    fs::create_directories(args.out);
    check_writable_destination(args.out + "/rollouts.csv");
  }

  std::vector<sim::Condition> conds;
  for (const auto& c : split_commas(args.conditions)) conds.push_back(sim::parse_condition(c));
  require(!conds.empty(), "--conditions is empty");

  // Load each policy once here to check it against the task (workers load their own copies).
  std::string variant, kind;
  std::unique_ptr<eval::EvalPolicy> first;
  for (const auto& p : args.policies) {
    auto pol = eval::load_policy(p, ro.sampling);
    eval::check_policy_for_task(pol->info(), args.task);
    if (variant.empty()) {
      variant = pol->info().variant;
      kind = pol->info().kind;
    }
    require(pol->info().variant == variant && pol->info().kind == kind,
            "--policy list mixes " + variant + "/" + kind + " and " + pol->info().variant + "/" + pol->info().kind +
                " (a list is the training seeds of one policy; run eval per policy and merge with --report)");
    if (!args.cameras.empty()) {
      const auto want = split_commas(args.cameras);
      std::string have;
      for (const auto& c : pol->info().cameras) have += (have.empty() ? "" : ",") + c;
      require(want == pol->info().cameras, p + " is a model for " + std::to_string(pol->info().cameras.size()) +
                                               " camera(s) (" + have + "), not " + std::to_string(want.size()) +
                                               " (" + args.cameras + ")");
    }
    require(args.track_noise == 0 || pol->info().kind == "float",
            "--track-noise is not supported for .dpga models (the target keeps its overrides)");
    require(!ro.track_truth || pol->info().kind == "float",
            "--track truth is not supported for .dpga models (the target tracks its overrides)");
    require(ro.correction == eval::Correction::kNone || pol->info().uses_overrides,
            p + " (" + pol->info().variant + ") takes no keypoints: --correct needs a DP-GA or MOP policy");
    if (!first) first = std::move(pol);
  }
  {
    sim::EnvOptions eo;
    eo.render = false;
    sim::Env env(args.task, sim::Condition::Id, 0, 0, eo);
    env.reset();  // the task exists after reset
    std::vector<std::string> names;
    std::vector<uint8_t> dyn;
    for (const auto& k : env.keypoints()) {
      names.push_back(k.name);
      dyn.push_back(k.dynamic);
    }
    ro.selection = eval::parse_override(args.override_spec, names, dyn, first->info().cameras);
    ro.override_spec = args.override_spec;
    for (const auto& c : args.clicks) ro.clicks.push_back(parse_click(c, names, dyn, first->info().cameras));
    // Validate explicit clicks once, before any rollout runs.
    if (!ro.clicks.empty()) {
      eval::RolloutOptions only = ro;
      only.correction = eval::Correction::kNone;
      std::vector<std::vector<double>> truth(first->info().cameras.size(),
                                             std::vector<double>(2 * first->info().keypoints, 0.0));
      eval::first_frame_overrides(first->info(), truth, dyn, only, 0);
    }
  }
  if (ro.correction == eval::Correction::kInteractive) {
    const char* d = std::getenv("DISPLAY");
    require(d != nullptr && *d != '\0',
            "--correct interactive needs a display ($DISPLAY is not set); use --correct oracle or --click");
  }
  if (!args.video.empty()) {
    fs::create_directories(args.video);
    ro.video_dir = args.video;
  }
  if (!args.trace.empty()) {
    fs::create_directories(args.trace);
    ro.trace_dir = args.trace;
  }

  std::vector<eval::RolloutSpec> specs;
  for (size_t p = 0; p < args.policies.size(); ++p)
    for (sim::Condition c : conds)
      for (int r = 0; r < args.rollouts; ++r) {
        eval::RolloutSpec s;
        s.policy_index = static_cast<int>(p);
        s.task = args.task;
        s.condition = c;
        s.world_idx = r % sim::num_worlds(c);
        s.rollout_index = r;
        s.seed = args.seed;
        specs.push_back(s);
      }
  Progress bar("eval " + args.task, static_cast<int64_t>(specs.size()), !args.quiet);
  auto results = eval::run_rollouts(args.policies, specs, ro, args.threads, [&](int done, int ok) {
    char msg[64];
    std::snprintf(msg, sizeof msg, "success %d/%d (%.0f%%)", ok, done, 100.0 * ok / done);
    bar.update(done, msg);
  });
  bar.finish();
  const std::string label = !args.label.empty()         ? args.label
                            : variant == "dp"              ? "DP"
                            : variant == "act"             ? "ACT"
                            : variant.rfind("mop", 0) == 0 ? "MOP"
                                                           : "DP-GA";
  write_reports(eval::to_rows(results, label), args.task, true);
}

dpga::cli::Command eval_command("eval", "closed-loop rollouts in simulation: success table, plots, videos",
                                [](CLI::App& app) {
  app.add_option("--policy", args.policies, "checkpoint(s) or .dpga model(s): one per training seed");
  app.add_option("--report", args.reports, "rebuild the table/chart from these rollouts.csv files");
  app.add_option("--paired", args.paired,
                 "A.csv:B.csv (one per training seed): B against A on the same rollouts, e.g. float with "
                 "--sampler-noise target : its .dpga; writes OUT/paired.md");
  app.add_option("--task", args.task, "ring | cable | particle");
  app.add_option("--conditions", args.conditions, "comma list of id, pos-ood, app-ood, pos-app-ood (, demo)");
  app.add_option("--cameras", args.cameras, "cameras the evaluation must use (checked against each model)");
  app.add_option("--rollouts", args.rollouts, "rollouts per condition (world positions cycle)");
  app.add_option("--seed", args.seed, "evaluation seed (env, click noise, sampler noise)");
  app.add_option("--threads", args.threads, "parallel rollouts (forked worker processes; results do not depend on it)");
  app.add_option("--correct", args.correct, "first-frame correction: none | oracle | interactive");
  app.add_option("--override", args.override_spec,
                 "corrected keypoints: names or indices, optional @camera; all | dynamic | static");
  app.add_option("--click", args.clicks, "explicit first-frame click NAME=U,V[@camera] (pixels); repeatable");
  app.add_option("--click-noise", args.click_noise, "sigma of Gaussian click noise in px (oracle)");
  app.add_option("--sampler", args.sampler, "float checkpoints: ddim (default, as the target) | ddpm (full chain; a study)");
  app.add_option("--ddim-steps", args.ddim_steps, "float checkpoints: DDIM steps (default: the config's)");
  app.add_option("--ddim-eta", args.ddim_eta, "float checkpoints: DDIM eta in [0, 1] (default: the config's)");
  app.add_option("--sampler-noise", args.sampler_noise,
                 "float checkpoints: host (default, the trainer's RNG) | target (the target library's noise for the "
                 "same seed: float and .dpga rollouts paired, for `--paired`)");
  app.add_option("--track-noise", args.track_noise,
                 "sigma px of noise on the tracked keypoints fed to the model every step (float models)");
  app.add_option("--track-loss", args.track_loss,
                 "a lost dynamic override: hold (default: at its last position, tracked on) | release (the "
                 "prediction path from then on, as a lost training label)");
  app.add_option("--track-min-ncc", args.track_min_ncc,
                 "template (occlusion) check: lost when the NCC to the frame-0 patch falls below it, 0 = off (default)");
  app.add_option("--track-template", args.track_template, "template check: patch side, odd, 3..15 (default 11)");
  app.add_option("--track", args.track,
                 "tracker (default: the target's LK tracker) | truth (study: dynamic overrides follow the projected truth; float models)");
  app.add_option("--label", args.label, "the table's Policy column (default DP-GA / DP / MOP / ACT)");
  app.add_option("--out", args.out, "directory for rollouts.csv, table.md, success.png");
  app.add_option("--video", args.video, "directory for rollout videos (first rollout per condition)");
  app.add_option("--trace", args.trace, "directory for per-step CSV traces (state, executed action; first rollout per condition)");
  app.add_flag("--quiet", args.quiet, "no progress bar");
  dpga::cli::add_json_flag(app, args.json);
  app.callback(run);
}, 60);

}  // namespace
