// The data room's subcommands end to end through the `dpga` binary: `annotate` (oracle,
// in place and --out), `dataset info / track-report / video / frame`, and bad input giving one
// error line with a non-zero exit.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <nlohmann/json.hpp>

#include "data/dataset.h"
#include "synthetic_episode.h"

namespace fs = std::filesystem;
using namespace dpga::data;

namespace {

struct Result {
  int rc = -1;
  std::string out, err;
};

class Cli : public ::testing::Test {
 protected:
  void SetUp() override {
    dir = fs::temp_directory_path() / ("dpga_data_cli_" + std::to_string(::getpid()));
    fs::remove_all(dir);
    fs::create_directories(dir);
    demo = (dir / "demo.hdf5").string();
    synth::SyntheticOptions o;
    o.steps = 20;
    Episode a = synth::make_synthetic_episode(o);
    o.seed = 8;
    o.path = [](int t) { return Eigen::Vector2d(60.2 - 0.55 * t, 30.7 + 0.8 * t); };
    Episode b = synth::make_synthetic_episode(o);
    b.task = "cable";
    b.condition = "pos-ood";
    b.episode_index = 1;
    write_dataset(demo, {a, b});
  }
  void TearDown() override { fs::remove_all(dir); }

  Result run(const std::string& args, const std::string& env = "") {
    const std::string out = (dir / "stdout").string(), err = (dir / "stderr").string();
    const std::string cmd = env + " " DPGA_BIN " " + args + " >" + out + " 2>" + err;
    Result r;
    int st = std::system(cmd.c_str());
    r.rc = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
    std::stringstream so, se;
    so << std::ifstream(out).rdbuf();
    se << std::ifstream(err).rdbuf();
    r.out = so.str();
    r.err = se.str();
    return r;
  }

  // A failure: non-zero exit and exactly one line on stderr that contains `what` (besides
  // progress-bar lines "label [##..] ..." of work done before the failure).
  void expect_one_line_error(const Result& r, const std::string& what) {
    EXPECT_EQ(r.rc, 1) << r.err;
    std::istringstream lines(r.err);
    std::string line;
    int n = 0;
    while (std::getline(lines, line)) {
      const size_t b = line.find(" [");
      const bool progress = b != std::string::npos && line.find_first_not_of("#.", b + 2) == line.find(']', b);
      if (!progress) ++n;
    }
    EXPECT_EQ(n, 1) << "one line:\n" << r.err;
    EXPECT_NE(r.err.find(what), std::string::npos) << r.err;
  }

  fs::path dir;
  std::string demo;
};

}  // namespace

TEST_F(Cli, AnnotateOracleInPlaceThenReport) {
  Result r = run("annotate " + demo + " --oracle --click-noise 0 --seed 3 --json");
  ASSERT_EQ(r.rc, 0) << r.err;
  nlohmann::json j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["episodes"], 2);
  EXPECT_EQ(j["clicked"], 4);
  EXPECT_TRUE(read_dataset_info(demo).annotated);
  Episode ep = read_episode(demo, 0);
  EXPECT_EQ(ep.camera_keypoints[0].status[2], uint8_t(KeypointStatus::kTracked));
  EXPECT_EQ(nlohmann::json::parse(ep.annotation_provenance)["mode"], "oracle");
  EXPECT_FALSE(fs::exists(demo + ".tmp." + std::to_string(::getpid())));

  r = run("dataset track-report " + demo + " --json");
  ASSERT_EQ(r.rc, 0) << r.err;
  j = nlohmann::json::parse(r.out);
  ASSERT_EQ(j["per_task"].size(), 2u);
  for (const auto& q : j["per_task"]) {
    EXPECT_EQ(q["tracked_frames"], 19) << q.dump();
    EXPECT_LT(q["median_px"].get<double>(), 0.3) << q.dump();
    EXPECT_EQ(q["lost_frames"], 0);
  }
  EXPECT_TRUE(j["pass"].get<bool>());
  r = run("dataset track-report " + demo + " --condition pos-ood --check");
  ASSERT_EQ(r.rc, 0) << r.err;
  EXPECT_NE(r.out.find("cable"), std::string::npos) << r.out;
  EXPECT_EQ(r.out.find("ring "), std::string::npos) << r.out;
  // --check fails when the thresholds are impossible.
  r = run("dataset track-report " + demo + " --max-median 0 --check");
  expect_one_line_error(r, "tracking quality below the acceptance thresholds");
}

TEST_F(Cli, AnnotateToAnotherFileLeavesTheInputAlone) {
  const std::string out = (dir / "annotated.hdf5").string();
  Result r = run("annotate " + demo + " --oracle --click-noise 1.0 --out " + out);
  ASSERT_EQ(r.rc, 0) << r.err;
  EXPECT_FALSE(read_dataset_info(demo).annotated);
  EXPECT_TRUE(read_dataset_info(out).annotated);
  // Re-tracking in memory from noisy clicks reports the same layout without writing.
  r = run("dataset track-report " + demo + " --retrack --click-noise 1.0 --json");
  ASSERT_EQ(r.rc, 0) << r.err;
  EXPECT_TRUE(nlohmann::json::parse(r.out)["retracked"].get<bool>());
  EXPECT_FALSE(read_dataset_info(demo).annotated);
}

TEST_F(Cli, InfoVideoFrame) {
  Result r = run("dataset info " + demo + " --json");
  ASSERT_EQ(r.rc, 0) << r.err;
  nlohmann::json j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["episodes"], 2);
  EXPECT_EQ(j["task"], "mixed");
  EXPECT_EQ(j["cameras"][0]["width"], 128);
  r = run("dataset info " + demo);
  ASSERT_EQ(r.rc, 0) << r.err;
  EXPECT_NE(r.out.find("keypoint ring_low (dynamic)"), std::string::npos) << r.out;

  fs::create_directories(dir / "videos");
  r = run("dataset video " + demo + " --out " + (dir / "videos").string());
  ASSERT_EQ(r.rc, 0) << r.err;
  EXPECT_TRUE(fs::exists(dir / "videos" / "ring_id_ep000_front.avi"));
  EXPECT_TRUE(fs::exists(dir / "videos" / "cable_pos-ood_ep001_front.avi"));

  r = run("dataset frame " + demo + " --episode 1 --t 5 --out " + (dir / "f.png").string());
  ASSERT_EQ(r.rc, 0) << r.err;
  EXPECT_TRUE(fs::exists(dir / "f.png"));
  r = run("dataset frame " + demo + " --episode 1 --t 99 --out " + (dir / "g.png").string());
  expect_one_line_error(r, "--t 99 out of range (the episode has 20 frames)");
}

TEST_F(Cli, BadInputIsOneLine) {
  const std::string trunc = (dir / "trunc.hdf5").string();
  fs::copy_file(demo, trunc);
  fs::resize_file(trunc, fs::file_size(demo) / 2);
  expect_one_line_error(run("annotate " + trunc + " --oracle"), "dpga annotate: error: not an HDF5 file or truncated: " + trunc);
  expect_one_line_error(run("dataset info " + trunc), "dpga dataset: error: not an HDF5 file or truncated");

  const std::string text = (dir / "notes.txt").string();
  { std::ofstream(text) << "hello"; }
  expect_one_line_error(run("dataset track-report " + text), "not an HDF5 file or truncated: " + text);
  expect_one_line_error(run("annotate " + (dir / "missing.hdf5").string() + " --oracle"), "no such file");

  // No frames: an episode without cameras.
  synth::SyntheticOptions o;
  o.steps = 3;
  Episode blind = synth::make_synthetic_episode(o);
  blind.cameras.clear();
  blind.rgb.clear();
  blind.camera_keypoints.clear();
  const std::string noframes = (dir / "noframes.hdf5").string();
  write_dataset(noframes, {blind});
  expect_one_line_error(run("annotate " + noframes + " --oracle"), "has no frames to annotate");
  const std::string empty = (dir / "empty.hdf5").string();
  write_dataset(empty, {});
  expect_one_line_error(run("annotate " + empty + " --oracle"), "has no frames to annotate (0 episodes");

  expect_one_line_error(run("annotate " + demo + " --interactive", "env -u DISPLAY -u WAYLAND_DISPLAY"),
                        "--interactive needs a display ($DISPLAY is not set)");
  expect_one_line_error(run("annotate " + demo), "choose exactly one of --oracle and --interactive");
  expect_one_line_error(run("annotate " + demo + " --oracle --out " + (dir / "nodir" / "x.hdf5").string()),
                        "cannot write '");
  expect_one_line_error(run("annotate " + demo + " --oracle --window 4"), "LK window must be odd");
  expect_one_line_error(run("annotate " + demo + " --oracle --click-noise -2"), "--click-noise must be >= 0 px");
  expect_one_line_error(run("dataset track-report " + demo), "is not annotated");
  expect_one_line_error(run("dataset video " + demo + " --out " + (dir / "nodir").string()), "is not a directory");
  // None of the failures touched the input.
  EXPECT_FALSE(read_dataset_info(demo).annotated);
  for (const fs::directory_entry& e : fs::directory_iterator(dir))
    EXPECT_EQ(e.path().filename().string().find(".tmp."), std::string::npos) << "stray temp file " << e.path();
}
