// `dpga train` / `dpga offline-eval` end to end through the real binary (DPGA_BIN, set by CMake):
// SIGKILL + --resume reproduces an uninterrupted run (issue 3, acceptance 5) and bad input gives
// one clear error line without losing what was written (acceptance 7).
#include <gtest/gtest.h>

#include <sys/wait.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "policy/checkpoint.h"
#include "test_trainer_fixture.h"
#include "util/atomic_file.h"

using namespace dpga;
namespace fs = std::filesystem;

namespace {

struct Result {
  int status = 0;  // raw wait status
  std::string out, err;
  int exit_code() const { return WIFEXITED(status) ? WEXITSTATUS(status) : -1; }
  bool ended_by(int sig) const {  // directly or as a shell's 128 + sig
    return (WIFSIGNALED(status) && WTERMSIG(status) == sig) || exit_code() == 128 + sig;
  }
  bool killed() const { return ended_by(SIGKILL); }
};

class TrainCli : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    const char* bin = std::getenv("DPGA_BIN");
    ASSERT_NE(bin, nullptr) << "DPGA_BIN is not set (ctest sets it to the dpga binary)";
    bin_ = bin;
    dir_ = test::temp_dir("train_cli");
    std::ofstream(dir_ + "/tiny.json") << test::tiny_config_json().dump(2);
    test::write_tiny_dataset(dir_ + "/tiny.h5", 3, true);
    test::write_tiny_dataset(dir_ + "/plain.h5", 2, false);
  }
  static void TearDownTestSuite() { fs::remove_all(dir_); }

  Result run(const std::string& args) {
    const std::string o = dir_ + "/stdout", e = dir_ + "/stderr";
    Result r;
    // exec: the shell becomes dpga, so a signal ends dpga itself and no shell adds its own line.
    r.status = std::system(("exec " + bin_ + " " + args + " > " + o + " 2> " + e).c_str());
    r.out = test::read_text(o);
    r.err = test::read_text(e);
    return r;
  }
  // The common part of the training command lines.
  std::string train(const std::string& out, const std::string& extra = "") {
    return "train --config " + dir_ + "/tiny.json --data " + dir_ + "/tiny.h5 --out " + dir_ + "/" + out +
           " --steps 10 --checkpoint-every 4 --val-every 3 --threads 2 --quiet " + extra;
  }
  // Expects a failure with exactly one line on stderr, mentioning `what`.
  void expect_one_line_error(const Result& r, const std::string& what) {
    EXPECT_EQ(r.exit_code(), 1) << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
    EXPECT_NE(r.err.find("error"), std::string::npos) << r.err;
    EXPECT_NE(r.err.find(what), std::string::npos) << "expected '" << what << "' in: " << r.err;
  }
  // The two checkpoints hold the same tensors, bit for bit.
  static void expect_same_tensors(const std::string& a_path, const std::string& b_path) {
    const auto a = policy::load_checkpoint(a_path);
    const auto b = policy::load_checkpoint(b_path);
    ASSERT_EQ(a.tensors.size(), b.tensors.size());
    for (size_t i = 0; i < a.tensors.size(); ++i) EXPECT_EQ(a.tensors[i].data, b.tensors[i].data) << a.tensors[i].name;
  }
  void expect_recorded_and_kept_on_resume(const std::string& name, const std::string& flag, const std::string& key,
                                          const nlohmann::json& value);
  std::vector<std::string> log_without_wall(const std::string& run) {
    std::vector<std::string> rows;
    std::stringstream ss(test::read_text(dir_ + "/" + run + "/log.csv"));
    std::string line;
    while (std::getline(ss, line)) rows.push_back(line.substr(0, line.rfind(',')));
    return rows;
  }

  static std::string bin_, dir_;
};
std::string TrainCli::bin_, TrainCli::dir_;

}  // namespace

TEST_F(TrainCli, SigkillAndResumeEqualsUninterrupted) {
  Result a = run(train("full", "--json"));
  ASSERT_EQ(a.exit_code(), 0) << a.err;
  const auto summary = nlohmann::json::parse(a.out);
  EXPECT_EQ(summary.at("steps"), 10);
  EXPECT_TRUE(fs::exists(dir_ + "/full/final.ckpt"));
  EXPECT_TRUE(fs::exists(dir_ + "/full/loss.png"));
  const auto full = log_without_wall("full");
  ASSERT_EQ(full.size(), 11u);  // header + 10 rows
  // Validation on the held-out episode (every 3rd: episode 2) at the checkpoints and the end.
  EXPECT_NE(full[4].substr(full[4].size() - 3), ",,,");

  // Killed with SIGKILL after step 6: last.ckpt is step 4, log.csv already has rows 5 and 6.
  Result k = run(train("killed", "--kill-after 6"));
  EXPECT_TRUE(k.killed()) << "status " << k.status << " " << k.err;
  EXPECT_EQ(policy::load_checkpoint(dir_ + "/killed/last.ckpt").meta.at("step"), 4);
  EXPECT_EQ(log_without_wall("killed").size(), 7u);
  EXPECT_FALSE(fs::exists(dir_ + "/killed/final.ckpt"));

  // Without --resume the run directory is not overwritten.
  Result again = run(train("killed"));
  expect_one_line_error(again, "--resume");
  // Resume: same losses, same final weights, EMA and optimizer state.
  Result r = run("train --config " + dir_ + "/tiny.json --data " + dir_ + "/tiny.h5 --out " + dir_ +
                 "/killed --val-every 3 --threads 2 --quiet --resume");
  ASSERT_EQ(r.exit_code(), 0) << r.err;
  EXPECT_EQ(log_without_wall("killed"), full);
  expect_same_tensors(dir_ + "/full/final.ckpt", dir_ + "/killed/final.ckpt");

  // Resuming with another config is refused and loses nothing.
  auto cfg = test::tiny_config_json();
  cfg["train"]["lr"] = 5e-4;
  std::ofstream(dir_ + "/other.json") << cfg.dump(2);
  const auto before = read_file_bytes(dir_ + "/killed/last.ckpt");
  const auto log_before = test::read_text(dir_ + "/killed/log.csv");
  Result o = run("train --config " + dir_ + "/other.json --data " + dir_ + "/tiny.h5 --out " + dir_ +
                 "/killed --quiet --resume");
  expect_one_line_error(o, "another config");
  EXPECT_EQ(read_file_bytes(dir_ + "/killed/last.ckpt"), before);
  EXPECT_EQ(test::read_text(dir_ + "/killed/log.csv"), log_before);
  // ... and so is another variant.
  Result v = run("train --config " + dir_ + "/tiny.json --variant coord --data " + dir_ + "/tiny.h5 --out " + dir_ +
                 "/killed --quiet --resume");
  expect_one_line_error(v, "variant");

  // Offline evaluation of the result on the held-out episode.
  Result e = run("offline-eval --ckpt " + dir_ + "/full/final.ckpt --data " + dir_ + "/tiny.h5 --stride 4 --json");
  ASSERT_EQ(e.exit_code(), 0) << e.err;
  const auto ej = nlohmann::json::parse(e.out);
  EXPECT_EQ(ej.at("episode_ids"), std::vector<int>{2});
  EXPECT_GT(ej.at("windows").get<int>(), 0);
  EXPECT_TRUE(ej.at("kp_rmse_px").is_number());
  EXPECT_GT(ej.at("baseline_mse").get<double>(), 0.0);
}

// A training option FLAG: recorded in the final checkpoint's config at loss.KEY, it changes the
// training against the same run without it, and a run with it killed after step 6 resumes
// without the flag (the checkpoint's value) to the uninterrupted run's log.
void TrainCli::expect_recorded_and_kept_on_resume(const std::string& name, const std::string& flag,
                                                  const std::string& key, const nlohmann::json& value) {
  Result a = run(train(name + "_full", flag));
  ASSERT_EQ(a.exit_code(), 0) << a.err;
  EXPECT_EQ(policy::load_checkpoint(dir_ + "/" + name + "_full/final.ckpt").meta.at("config").at("loss").at(key), value);
  Result plain = run(train(name + "_plain"));
  ASSERT_EQ(plain.exit_code(), 0) << plain.err;
  EXPECT_NE(log_without_wall(name + "_full"), log_without_wall(name + "_plain"));
  Result k = run(train(name + "_killed", flag + " --kill-after 6"));
  EXPECT_TRUE(k.killed()) << "status " << k.status << " " << k.err;
  Result r = run("train --config " + dir_ + "/tiny.json --data " + dir_ + "/tiny.h5 --out " + dir_ +
               "/" + name + "_killed --val-every 3 --threads 2 --quiet --resume");
  ASSERT_EQ(r.exit_code(), 0) << r.err;
  EXPECT_EQ(log_without_wall(name + "_killed"), log_without_wall(name + "_full"));
}

// SIGTERM mid-run (SIGINT takes the same handler): the step in progress finishes, last.ckpt is
// written for it (step 6, between the checkpoints at 4 and 8), one line says so and the process
// ends by the signal; --resume then continues to the uninterrupted run's log and weights.
TEST_F(TrainCli, SigtermCheckpointsTheStepDoneAndResumes) {
  ASSERT_EQ(run(train("term_full")).exit_code(), 0);
  Result t = run(train("term", "--term-after 6"));
  EXPECT_TRUE(t.ended_by(SIGTERM)) << "status " << t.status << " " << t.err;
  EXPECT_EQ(std::count(t.err.begin(), t.err.end(), '\n'), 1) << t.err;
  EXPECT_NE(t.err.find("stopped by SIGTERM after step 6 of 10"), std::string::npos) << t.err;
  EXPECT_EQ(policy::load_checkpoint(dir_ + "/term/last.ckpt").meta.at("step"), 6);
  EXPECT_FALSE(fs::exists(dir_ + "/term/final.ckpt"));
  Result r = run(train("term", "--resume"));
  ASSERT_EQ(r.exit_code(), 0) << r.err;
  EXPECT_EQ(log_without_wall("term"), log_without_wall("term_full"));
  expect_same_tensors(dir_ + "/term_full/final.ckpt", dir_ + "/term/final.ckpt");
}

// --keep-every: intermediate checkpoints at its multiples, each the run's state at that step
// (the same tensors a run killed there leaves in last.ckpt), kept through a resume.
TEST_F(TrainCli, KeepEveryKeepsTheIntermediateCheckpoints) {
  ASSERT_EQ(run(train("keep", "--keep-every 4 --kill-after 6")).killed(), true);
  EXPECT_TRUE(fs::exists(dir_ + "/keep/step4.ckpt"));
  EXPECT_FALSE(fs::exists(dir_ + "/keep/step8.ckpt"));
  Result r = run(train("keep", "--keep-every 4 --resume"));
  ASSERT_EQ(r.exit_code(), 0) << r.err;
  for (int s : {4, 8}) {
    const auto c = policy::load_checkpoint(dir_ + "/keep/step" + std::to_string(s) + ".ckpt");
    EXPECT_EQ(c.meta.at("step"), s);
  }
  EXPECT_FALSE(fs::exists(dir_ + "/keep/step10.ckpt"));
  ASSERT_TRUE(run(train("kill4", "--kill-after 4")).killed());  // last.ckpt is written at step 4
  expect_same_tensors(dir_ + "/keep/step4.ckpt", dir_ + "/kill4/last.ckpt");
  // A multiple at the last step: its kept copy is the final checkpoint.
  ASSERT_EQ(run(train("keep5", "--keep-every 5")).exit_code(), 0);
  EXPECT_EQ(policy::load_checkpoint(dir_ + "/keep5/step10.ckpt").meta.at("step"), 10);
  EXPECT_EQ(policy::load_checkpoint(dir_ + "/keep5/step5.ckpt").meta.at("step"), 5);
  expect_same_tensors(dir_ + "/keep5/step10.ckpt", dir_ + "/keep5/final.ckpt");
  expect_one_line_error(run(train("keep_bad", "--keep-every -1")), "--keep-every must be >= 0");
}

// `--routing-per keypoint` (other routing draws); resuming it as the other mode is another config.
TEST_F(TrainCli, RoutingPerKeypointIsRecordedAndKeptOnResume) {
  expect_recorded_and_kept_on_resume("route", "--routing-per keypoint", "routing_per", "keypoint");
  Result o = run("train --config " + dir_ + "/tiny.json --data " + dir_ + "/tiny.h5 --out " + dir_ +
                 "/route_killed --val-every 3 --threads 2 --quiet --resume --routing-per slot");
  expect_one_line_error(o, "routing_per");
}

// `--keypoint-noise`: the noise is a stream of (seed, step) like every other draw.
TEST_F(TrainCli, KeypointNoiseIsRecordedAndResumesExactly) {
  expect_recorded_and_kept_on_resume("kpn", "--keypoint-noise 2", "keypoint_noise_px", 2.0);
}

// `dpga export`: EMA weights + metadata with the task, same offline results as the full
// checkpoint, a quarter of the size, and it refuses to be resumed.
TEST_F(TrainCli, ExportKeepsTheEmaWeightsAndTheTask) {
  Result a = run(train("exp", ""));
  ASSERT_EQ(a.exit_code(), 0) << a.err;
  Result x = run("export --ckpt " + dir_ + "/exp/final.ckpt --out " + dir_ + "/exp/model.ckpt --json");
  ASSERT_EQ(x.exit_code(), 0) << x.err;
  const auto xj = nlohmann::json::parse(x.out);
  EXPECT_FALSE(xj.at("task").get<std::string>().empty());
  const auto full = std::filesystem::file_size(dir_ + "/exp/final.ckpt");
  EXPECT_LT(xj.at("bytes").get<uint64_t>() * 3, full);
  Result e1 = run("offline-eval --ckpt " + dir_ + "/exp/final.ckpt --data " + dir_ + "/tiny.h5 --stride 4 --json");
  Result e2 = run("offline-eval --ckpt " + dir_ + "/exp/model.ckpt --data " + dir_ + "/tiny.h5 --stride 4 --json");
  ASSERT_EQ(e2.exit_code(), 0) << e2.err;
  EXPECT_EQ(nlohmann::json::parse(e1.out).at("action_mse"), nlohmann::json::parse(e2.out).at("action_mse"));
  std::filesystem::create_directories(dir_ + "/exp2");
  std::filesystem::copy_file(dir_ + "/exp/model.ckpt", dir_ + "/exp2/last.ckpt");
  expect_one_line_error(run(train("exp2", "--resume")), "param/");
  expect_one_line_error(run("export --ckpt " + dir_ + "/none.ckpt --out " + dir_ + "/x.ckpt"), "none.ckpt");
}

TEST_F(TrainCli, BadInputIsOneClearLine) {
  expect_one_line_error(run(train("bad1", "--variant fancy")), "variant");
  auto cfg = test::tiny_config_json();
  cfg["train"]["learning_rate"] = 1e-3;
  std::ofstream(dir_ + "/typo.json") << cfg.dump(2);
  expect_one_line_error(run("train --config " + dir_ + "/typo.json --data " + dir_ + "/tiny.h5 --out " + dir_ + "/bad2"),
                        "learning_rate");
  expect_one_line_error(run("train --config " + dir_ + "/tiny.json --data " + dir_ + "/missing.h5 --out " + dir_ + "/bad3"),
                        "missing.h5");
  expect_one_line_error(run("train --config " + dir_ + "/tiny.json --data " + dir_ + "/plain.h5 --out " + dir_ +
                            "/bad4 --val-every 0 --quiet"),
                        "annotation");
  expect_one_line_error(run(train("bad5", "--resume")), "nothing to resume");
  expect_one_line_error(run(train("bad6", "--routing-per frame")), "--routing-per must be slot or keypoint");
  expect_one_line_error(run(train("bad7", "--keypoint-noise -1")), "--keypoint-noise must be >= 0 px");
  expect_one_line_error(run("offline-eval --ckpt " + dir_ + "/none.ckpt --data " + dir_ + "/tiny.h5"), "none.ckpt");
  // No run directory was left with a checkpoint by any of these.
  for (const char* d : {"bad1", "bad2", "bad3", "bad4", "bad5", "bad6", "bad7"}) EXPECT_FALSE(fs::exists(dir_ + "/" + d + "/last.ckpt")) << d;
}
