// HDF5 dataset round trip, atomic writes (killed writer, stale temp files) and h5py-compatible
// layout (h5dump -H and h5py itself when present; under CI a missing tool fails instead of skipping).
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "data/dataset.h"
#include "data/tracker.h"
#include "synthetic_episode.h"
#include "util/error.h"

namespace fs = std::filesystem;
using namespace dpga::data;

namespace {

fs::path scratch_dir(const std::string& name) {
  fs::path d = fs::temp_directory_path() / ("dpga_data_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

Episode annotated_episode(uint64_t seed = 7, int steps = 12) {
  synth::SyntheticOptions o;
  o.steps = steps;
  o.seed = seed;
  Episode ep = synth::make_synthetic_episode(o);
  // A second camera with another size and pose, so per-camera keys are exercised.
  dpga::sim::Camera side = dpga::sim::Camera::look_at("left", 64, 48, 50.0, {1.0, 0.5, 1.2}, {0.0, 0.0, 0.0});
  ep.cameras.push_back(side);
  std::vector<uint8_t> frames(static_cast<size_t>(steps) * 64 * 48 * 3);
  for (size_t i = 0; i < frames.size(); ++i) frames[i] = static_cast<uint8_t>((i * 2654435761u) >> 13);
  ep.rgb.push_back(frames);
  fill_projected_truth(ep);
  FirstFrameClicks clicks = {Eigen::Vector2d(40.0, 45.0), Eigen::Vector2d(100.25, 20.5)};
  annotate_camera(ep, 0, clicks, TrackerParams{});
  ep.annotation_provenance = R"({"mode":"oracle","click_noise_px":0.5})";
  return ep;
}

// Bitwise equality (NaN truth of a point behind a camera compares equal to itself).
bool same_bits(const RowMatrixXd& a, const RowMatrixXd& b) {
  return a.rows() == b.rows() && a.cols() == b.cols() && (a.size() == 0 ||
         std::memcmp(a.data(), b.data(), sizeof(double) * static_cast<size_t>(a.size())) == 0);
}

void expect_same_episode(const Episode& a, const Episode& b) {
  EXPECT_EQ(a.task, b.task);
  EXPECT_EQ(a.condition, b.condition);
  EXPECT_EQ(a.world_idx, b.world_idx);
  EXPECT_EQ(std::isnan(a.target_x), std::isnan(b.target_x));
  if (!std::isnan(a.target_x)) EXPECT_EQ(a.target_x, b.target_x);
  EXPECT_EQ(std::isnan(a.target_y), std::isnan(b.target_y));
  if (!std::isnan(a.target_y)) EXPECT_EQ(a.target_y, b.target_y);
  EXPECT_EQ(std::isnan(a.grasp_offset_deg), std::isnan(b.grasp_offset_deg));
  if (!std::isnan(a.grasp_offset_deg)) EXPECT_EQ(a.grasp_offset_deg, b.grasp_offset_deg);
  EXPECT_EQ(a.seed, b.seed);
  EXPECT_EQ(a.episode_index, b.episode_index);
  EXPECT_EQ(a.success, b.success);
  EXPECT_EQ(a.control_dt, b.control_dt);
  ASSERT_EQ(a.keypoints.size(), b.keypoints.size());
  for (size_t k = 0; k < a.keypoints.size(); ++k) {
    EXPECT_EQ(a.keypoints[k].name, b.keypoints[k].name);
    EXPECT_EQ(a.keypoints[k].dynamic, b.keypoints[k].dynamic);
  }
  EXPECT_EQ(a.time, b.time);
  EXPECT_EQ(a.joint_pos, b.joint_pos);  // bit-exact doubles
  EXPECT_EQ(a.joint_vel, b.joint_vel);
  EXPECT_EQ(a.actions, b.actions);
  EXPECT_EQ(a.keypoints_world, b.keypoints_world);
  EXPECT_EQ(a.annotation_provenance, b.annotation_provenance);
  ASSERT_EQ(a.cameras.size(), b.cameras.size());
  for (size_t c = 0; c < a.cameras.size(); ++c) {
    EXPECT_EQ(a.cameras[c].name, b.cameras[c].name);
    EXPECT_EQ(a.cameras[c].width, b.cameras[c].width);
    EXPECT_EQ(a.cameras[c].height, b.cameras[c].height);
    EXPECT_EQ(a.cameras[c].intrinsics(), b.cameras[c].intrinsics());
    EXPECT_TRUE(a.cameras[c].world_from_cam.matrix().isApprox(b.cameras[c].world_from_cam.matrix(), 1e-15));
    EXPECT_EQ(a.rgb[c], b.rgb[c]) << "images must round-trip bit-exactly";
  }
  ASSERT_EQ(a.camera_keypoints.size(), b.camera_keypoints.size());
  for (size_t c = 0; c < a.camera_keypoints.size(); ++c) {
    EXPECT_TRUE(same_bits(a.camera_keypoints[c].truth, b.camera_keypoints[c].truth));
    EXPECT_TRUE(same_bits(a.camera_keypoints[c].annotated, b.camera_keypoints[c].annotated));
    EXPECT_EQ(a.camera_keypoints[c].status, b.camera_keypoints[c].status);
  }
}

std::string run_capture(const std::string& cmd, int& rc) {
  std::string out;
  FILE* p = ::popen((cmd + " 2>&1").c_str(), "r");
  if (!p) {
    rc = -1;
    return out;
  }
  char buf[4096];
  size_t n;
  while ((n = std::fread(buf, 1, sizeof buf, p)) > 0) out.append(buf, n);
  int st = ::pclose(p);
  rc = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
  return out;
}

// A tool the layout checks need: skip with a reason locally, fail under CI.
bool tool_available(const std::string& probe, const std::string& what) {
  int rc = 0;
  run_capture(probe, rc);
  if (rc == 0) return true;
  if (std::getenv("CI")) {
    ADD_FAILURE() << what << " is not available (CI is set, so this is a failure, not a skip)";
  } else {
    std::printf("SKIP: %s is not available (%s failed)\n", what.c_str(), probe.c_str());
  }
  return false;
}

}  // namespace

TEST(Dataset, RoundTripEveryFieldBitExact) {
  fs::path dir = scratch_dir("roundtrip");
  const std::string path = (dir / "demo.hdf5").string();
  std::vector<Episode> eps = {annotated_episode(1), annotated_episode(2, 9)};
  eps[1].task = "ring";
  eps[1].condition = "pos-ood";
  eps[1].success = false;
  eps[1].seed = 0xFFFFFFFFFFFFFFFFull;  // full uint64 range survives
  eps[1].camera_keypoints.clear();      // an episode with neither truth nor annotation channels
  eps[0].target_x = 0.45;                // the optional target position (episode 1: not recorded)
  eps[0].target_y = -0.1234567890123;
  eps[1].grasp_offset_deg = -31.25;      // the optional grasp turn (episode 0: not recorded)
  write_dataset(path, eps);
  ASSERT_TRUE(fs::exists(path));
  std::vector<Episode> back = read_dataset(path);
  ASSERT_EQ(back.size(), 2u);
  expect_same_episode(eps[0], back[0]);
  Episode e1 = eps[1];
  expect_same_episode(e1, back[1]);
  Episode single = read_episode(path, 1);
  EXPECT_EQ(single.seed, 0xFFFFFFFFFFFFFFFFull);

  DatasetInfo info = read_dataset_info(path);
  EXPECT_EQ(info.format_version, kDatasetFormatVersion);
  EXPECT_EQ(info.task, "ring");
  EXPECT_EQ(info.num_episodes, 2);
  EXPECT_EQ(info.num_steps, (std::vector<int>{12, 9}));
  EXPECT_EQ(info.camera_names, (std::vector<std::string>{"front", "left"}));
  EXPECT_FALSE(info.annotated);  // episode 1 has no annotation; camera "left" of episode 0 neither
  EXPECT_EQ(info.conditions, (std::vector<std::string>{"id", "pos-ood"}));
  EXPECT_EQ(info.success, (std::vector<uint8_t>{1, 0}));
  EXPECT_EQ(info.total_steps(), 21);
  ASSERT_EQ(info.keypoints.size(), 2u);
  EXPECT_TRUE(info.keypoints[0].dynamic);
  fs::remove_all(dir);
}

TEST(Dataset, DeflateLevelsAllRoundTrip) {
  fs::path dir = scratch_dir("deflate");
  Episode ep = annotated_episode(3);
  uintmax_t size0 = 0;
  for (int level : {0, 1, 4}) {
    const std::string path = (dir / ("d" + std::to_string(level) + ".hdf5")).string();
    write_dataset(path, {ep}, DatasetWriteOptions{level});
    expect_same_episode(ep, read_episode(path, 0));
    if (level == 0) size0 = fs::file_size(path);
    else EXPECT_LT(fs::file_size(path), size0) << "deflate " << level << " should shrink the images";
  }
  EXPECT_THROW(DatasetWriter((dir / "x.hdf5").string(), DatasetWriteOptions{12}), dpga::Error);
  fs::remove_all(dir);
}

TEST(Dataset, AnnotationInfoAndEmptyDataset) {
  fs::path dir = scratch_dir("info");
  Episode ep = annotated_episode(4);
  ep.cameras.resize(1);
  ep.rgb.resize(1);
  ep.camera_keypoints.resize(1);
  const std::string path = (dir / "a.hdf5").string();
  write_dataset(path, {ep});
  EXPECT_TRUE(read_dataset_info(path).annotated);
  const std::string empty = (dir / "empty.hdf5").string();
  write_dataset(empty, {});
  DatasetInfo info = read_dataset_info(empty);
  EXPECT_EQ(info.num_episodes, 0);
  EXPECT_FALSE(info.annotated);
  EXPECT_TRUE(read_dataset(empty).empty());
  fs::remove_all(dir);
}

TEST(Dataset, WriterWithoutCommitLeavesNothing) {
  fs::path dir = scratch_dir("nocommit");
  const std::string path = (dir / "d.hdf5").string();
  std::string tmp;
  {
    DatasetWriter w(path);
    w.append(annotated_episode(5));
    tmp = w.temp_path();
    EXPECT_TRUE(fs::exists(tmp));
    EXPECT_FALSE(fs::exists(path));
  }
  EXPECT_FALSE(fs::exists(tmp));
  EXPECT_FALSE(fs::exists(path));
  // An invalid episode throws before anything is written.
  DatasetWriter w(path);
  Episode bad = annotated_episode(5);
  bad.actions.resize(3, 7);
  try {
    w.append(bad);
    FAIL() << "expected an error";
  } catch (const dpga::Error& e) {
    EXPECT_NE(std::string(e.what()).find("actions"), std::string::npos) << e.what();
  }
  fs::remove_all(dir);
}

TEST(Dataset, KilledWriterLeavesNoDatasetAndStaleTempIsCleaned) {
  fs::path dir = scratch_dir("killed");
  const std::string path = (dir / "d.hdf5").string();
  Episode ep = annotated_episode(6);
  pid_t child = ::fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    DatasetWriter w(path);
    w.append(ep);
    ::kill(::getpid(), SIGKILL);  // dies mid-record, before commit()
    ::_exit(0);
  }
  int status = 0;
  ::waitpid(child, &status, 0);
  ASSERT_TRUE(WIFSIGNALED(status));
  EXPECT_FALSE(fs::exists(path)) << "a killed writer must not leave a dataset at the destination";
  const fs::path stale = dir / ("d.hdf5.tmp." + std::to_string(child));
  EXPECT_TRUE(fs::exists(stale)) << "the dead writer's temporary file is where we expect it";
  // A live process's temp file must survive cleanup (our own pid stands in for a live writer).
  { std::ofstream(dir / ("d.hdf5.tmp.1")) << "init is alive"; }
  DatasetWriter w(path);  // next run for the same destination removes the dead one's temp file
  EXPECT_FALSE(fs::exists(stale));
  EXPECT_TRUE(fs::exists(dir / "d.hdf5.tmp.1"));
  w.append(ep);
  w.commit();
  EXPECT_TRUE(fs::exists(path));
  EXPECT_FALSE(fs::exists(w.temp_path()));
  expect_same_episode(ep, read_episode(path, 0));
  fs::remove_all(dir);
}

TEST(Dataset, LayoutSeenByH5dump) {
  if (!tool_available("h5dump --version", "h5dump (hdf5-tools)")) return;
  fs::path dir = scratch_dir("h5dump");
  const std::string path = (dir / "d.hdf5").string();
  write_dataset(path, {annotated_episode(8)});
  int rc = 0;
  std::string out = run_capture("h5dump -H " + path, rc);
  ASSERT_EQ(rc, 0) << out;
  for (const char* key : {"GROUP \"data\"", "ATTRIBUTE \"format_version\"", "GROUP \"demo_0\"", "DATASET \"actions\"",
                          "DATASET \"time\"", "GROUP \"obs\"", "DATASET \"measured_joint_pos\"",
                          "DATASET \"measured_joint_vel\"", "DATASET \"front_rgb_image\"", "DATASET \"left_rgb_image\"",
                          "GROUP \"keypoints\"", "DATASET \"world\"", "DATASET \"front_truth\"",
                          "DATASET \"front_annotated\"", "DATASET \"front_status\"", "GROUP \"cameras\"",
                          "DATASET \"intrinsics\"", "DATASET \"world_from_cam\"", "ATTRIBUTE \"keypoint_names\"",
                          "H5T_STD_U8LE", "H5T_IEEE_F64LE", "CSET H5T_CSET_UTF8", "STRSIZE H5T_VARIABLE"})
    EXPECT_NE(out.find(key), std::string::npos) << "h5dump -H lacks " << key;
  EXPECT_NE(out.find("( 12, 96, 128, 3 )"), std::string::npos) << "front_rgb_image should be T x H x W x 3";
  EXPECT_EQ(out.find("H5T_COMPOUND"), std::string::npos) << "no compound types (h5py-friendly)";
  // The image dataset is chunked per frame and deflated.
  out = run_capture("h5dump -p -H -d /data/demo_0/obs/front_rgb_image " + path, rc);
  EXPECT_NE(out.find("CHUNKED ( 1, 96, 128, 3 )"), std::string::npos) << out;
  EXPECT_NE(out.find("COMPRESSION DEFLATE"), std::string::npos) << out;
  fs::remove_all(dir);
}

TEST(Dataset, ReadableWithH5py) {
  if (!tool_available("/usr/bin/python3 -c 'import h5py'", "python3-h5py")) return;
  fs::path dir = scratch_dir("h5py");
  const std::string path = (dir / "d.hdf5").string();
  Episode ep = annotated_episode(9);
  write_dataset(path, {ep});
  const std::string script = R"PY(
import sys, h5py
f = h5py.File(sys.argv[1], "r")
d = f["data"]
assert int(d.attrs["format_version"]) == 1, d.attrs["format_version"]
assert int(d.attrs["num_episodes"]) == 1
g = d["demo_0"]
assert g.attrs["task"] == "ring", g.attrs["task"]
assert list(g.attrs["keypoint_names"]) == ["ring_low", "pole_base"], g.attrs["keypoint_names"]
assert list(g.attrs["keypoint_dynamic"]) == [1, 0]
assert int(g.attrs["seed"]) == %SEED%
img = g["obs/front_rgb_image"]
assert img.shape == (12, 96, 128, 3) and img.dtype.name == "uint8", (img.shape, img.dtype)
print("pixel", int(img[3, 10, 20, 1]))
print("q", repr(float(g["obs/measured_joint_pos"][2, 4])))
print("status", list(g["keypoints/front_status"][1]))
print("K", g["cameras/front/intrinsics"][0, 0])
)PY";
  std::string s = script;
  s.replace(s.find("%SEED%"), 6, std::to_string(ep.seed));
  { std::ofstream(dir / "check.py") << s; }
  int rc = 0;
  std::string out = run_capture("/usr/bin/python3 " + (dir / "check.py").string() + " " + path, rc);
  ASSERT_EQ(rc, 0) << out;
  const size_t px = (static_cast<size_t>(3) * 96 * 128 + 10 * 128 + 20) * 3 + 1;
  EXPECT_NE(out.find("pixel " + std::to_string(ep.rgb[0][px])), std::string::npos) << out;
  char q[64];
  std::snprintf(q, sizeof q, "q %.17g", ep.joint_pos(2, 4));
  // Python's repr is the shortest round-trip form; compare numerically instead of textually.
  const size_t at = out.find("q ");
  ASSERT_NE(at, std::string::npos) << out;
  EXPECT_EQ(std::strtod(out.c_str() + at + 2, nullptr), ep.joint_pos(2, 4)) << q;
  EXPECT_NE(out.find("status [2, 3]"), std::string::npos) << out;  // tracked, static
  fs::remove_all(dir);
}
