// HDF5 dataset writer and validating reader. Layout (docs/dataset.md), robomimic-style:
//   /data                      attrs format, format_version, num_episodes, total, task, creator
//   /data/demo_<i>             attrs num_samples, task, condition, world_idx, seed, episode_index,
//                              success, control_dt, keypoint_names, keypoint_dynamic, camera_names,
//                              target_x, target_y, grasp_offset_deg (optional)
//     time (T)  actions (T,7)
//     obs/measured_joint_pos (T,7)  obs/measured_joint_vel (T,7)  obs/<cam>_rgb_image (T,H,W,3) u8
//     keypoints/world (T,K,3)  keypoints/<cam>_truth (T,K,2)
//     keypoints/<cam>_annotated (T,K,2)  keypoints/<cam>_status (T,K) u8     (when annotated)
//     cameras/<cam>: attrs width, height; intrinsics (3,3), world_from_cam (4,4), cam_from_world (4,4)
#include "data/dataset.h"

#include <signal.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <set>

#include "data/hdf5_io.h"
#include "util/atomic_file.h"
#include "util/error.h"

namespace dpga::data {
namespace fs = std::filesystem;
using h5::Handle;

namespace {

constexpr const char* kFormatName = "dpga-dataset";

std::string demo_name(int i) { return "demo_" + std::to_string(i); }

// ---------------------------------------------------------------- writing

void write_matrix(hid_t loc, const std::string& name, const RowMatrixXd& m, std::vector<hsize_t> dims) {
  h5::write_dataset(loc, name, H5T_NATIVE_DOUBLE, dims, m.data());
}

void write_camera(hid_t cameras, const sim::Camera& cam) {
  Handle g = h5::create_group(cameras, cam.name);
  h5::write_attr_i64(g.get(), "width", cam.width);
  h5::write_attr_i64(g.get(), "height", cam.height);
  Eigen::Matrix<double, 3, 3, Eigen::RowMajor> K = cam.intrinsics();
  Eigen::Matrix<double, 4, 4, Eigen::RowMajor> wc = cam.world_from_cam.matrix();
  Eigen::Matrix<double, 4, 4, Eigen::RowMajor> cw = cam.cam_from_world().matrix();
  h5::write_dataset(g.get(), "intrinsics", H5T_NATIVE_DOUBLE, {3, 3}, K.data());
  h5::write_dataset(g.get(), "world_from_cam", H5T_NATIVE_DOUBLE, {4, 4}, wc.data());
  h5::write_dataset(g.get(), "cam_from_world", H5T_NATIVE_DOUBLE, {4, 4}, cw.data());
}

void write_episode_group(hid_t data, int index, const Episode& ep, const DatasetWriteOptions& opt) {
  const hsize_t T = static_cast<hsize_t>(ep.num_steps());
  const hsize_t K = static_cast<hsize_t>(ep.num_keypoints());
  Handle demo = h5::create_group(data, demo_name(index));
  hid_t g = demo.get();
  h5::write_attr_i64(g, "num_samples", static_cast<int64_t>(T));
  h5::write_attr_string(g, "task", ep.task);
  h5::write_attr_string(g, "condition", ep.condition);
  h5::write_attr_i64(g, "world_idx", ep.world_idx);
  if (!std::isnan(ep.target_x)) h5::write_attr_f64(g, "target_x", ep.target_x);
  if (!std::isnan(ep.target_y)) h5::write_attr_f64(g, "target_y", ep.target_y);
  if (!std::isnan(ep.grasp_offset_deg)) h5::write_attr_f64(g, "grasp_offset_deg", ep.grasp_offset_deg);
  h5::write_attr_u64(g, "seed", ep.seed);
  h5::write_attr_i64(g, "episode_index", ep.episode_index);
  h5::write_attr_i64(g, "success", ep.success ? 1 : 0);
  h5::write_attr_f64(g, "control_dt", ep.control_dt);
  std::vector<std::string> kp_names, cam_names;
  std::vector<uint8_t> kp_dynamic;
  for (const KeypointInfo& kp : ep.keypoints) {
    kp_names.push_back(kp.name);
    kp_dynamic.push_back(kp.dynamic ? 1 : 0);
  }
  for (const sim::Camera& cam : ep.cameras) cam_names.push_back(cam.name);
  h5::write_attr_strings(g, "keypoint_names", kp_names);
  h5::write_attr_u8s(g, "keypoint_dynamic", kp_dynamic);
  h5::write_attr_strings(g, "camera_names", cam_names);

  h5::write_dataset(g, "time", H5T_NATIVE_DOUBLE, {T}, ep.time.data());
  write_matrix(g, "actions", ep.actions, {T, kActionDim});

  Handle obs = h5::create_group(g, "obs");
  write_matrix(obs.get(), "measured_joint_pos", ep.joint_pos, {T, kStateDim});
  write_matrix(obs.get(), "measured_joint_vel", ep.joint_vel, {T, kStateDim});
  for (size_t c = 0; c < ep.cameras.size(); ++c) {
    const sim::Camera& cam = ep.cameras[c];
    const hsize_t H = cam.height, W = cam.width;
    // One chunk per frame: a reader that wants frame t decompresses 1 frame, not the episode.
    h5::write_dataset(obs.get(), cam.name + "_rgb_image", H5T_NATIVE_UINT8, {T, H, W, 3}, ep.rgb[c].data(),
                      {1, H, W, 3}, opt.deflate_level);
  }

  Handle kps = h5::create_group(g, "keypoints");
  if (!ep.annotation_provenance.empty()) h5::write_attr_string(kps.get(), "annotation", ep.annotation_provenance);
  write_matrix(kps.get(), "world", ep.keypoints_world, {T, K, 3});
  for (size_t c = 0; c < ep.camera_keypoints.size(); ++c) {
    const CameraKeypoints& ck = ep.camera_keypoints[c];
    const std::string& cam = ep.cameras[c].name;
    write_matrix(kps.get(), cam + "_truth", ck.truth, {T, K, 2});
    if (ck.has_annotation()) {
      write_matrix(kps.get(), cam + "_annotated", ck.annotated, {T, K, 2});
      h5::write_dataset(kps.get(), cam + "_status", H5T_NATIVE_UINT8, {T, K}, ck.status.data());
    }
  }

  Handle cams = h5::create_group(g, "cameras");
  for (const sim::Camera& cam : ep.cameras) write_camera(cams.get(), cam);
}

// ---------------------------------------------------------------- reading / validation

// An open, validated dataset file.
struct OpenDataset {
  std::string path;
  Handle file;
  Handle data;
  int version = 0;
  int num_episodes = 0;
};

OpenDataset open_dataset(const std::string& path) {
  h5::silence_errors();
  std::error_code ec;
  if (!fs::exists(path, ec)) throw Error("cannot open '" + path + "': no such file");
  if (fs::is_directory(path, ec)) throw Error("cannot open '" + path + "': it is a directory");
  OpenDataset d;
  d.path = path;
  if (H5Fis_hdf5(path.c_str()) <= 0) throw Error("not an HDF5 file or truncated: " + path);
  // A truncated file still has the signature; opening it fails on the end-of-file check.
  d.file = Handle(H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT));
  if (!d.file.valid()) throw Error("not an HDF5 file or truncated: " + path);
  const std::string foreign = "not a dpga dataset (no /data group / format_version): " + path;
  if (!h5::link_exists(d.file.get(), "data")) throw Error(foreign);
  d.data = Handle(H5Gopen2(d.file.get(), "data", H5P_DEFAULT));
  if (!d.data.valid() || !h5::attr_exists(d.data.get(), "format_version")) throw Error(foreign);
  try {
    d.version = static_cast<int>(h5::read_attr_i64(d.data.get(), "format_version"));
  } catch (const Error&) {
    throw Error(foreign);
  }
  if (d.version != kDatasetFormatVersion)
    throw Error(path + ": dataset format version " + std::to_string(d.version) +
                " is not supported (this build reads version " + std::to_string(kDatasetFormatVersion) + ")");
  try {
    d.num_episodes = static_cast<int>(h5::read_attr_i64(d.data.get(), "num_episodes"));
  } catch (const Error& e) {
    throw Error(path + ": " + e.what());
  }
  if (d.num_episodes < 0) throw Error(path + ": /data num_episodes is negative");
  return d;
}

// Shapes and attributes of one episode group, checked for consistency without reading the bulk.
struct EpisodeLayout {
  int T = 0, K = 0;
  std::vector<sim::Camera> cameras;  // with intrinsics/extrinsics read
  std::vector<KeypointInfo> keypoints;
  std::vector<bool> has_truth, has_annotation;
  std::string task, condition;
  bool success = false;
};

void expect_dims(hid_t loc, const std::string& where, const std::string& name, const std::vector<hsize_t>& want) {
  std::vector<hsize_t> got;
  try {
    got = h5::dataset_dims(loc, name);
  } catch (const Error&) {
    throw Error(where + " is missing '" + name + "'");
  }
  if (got != want)
    throw Error(where + "/" + name + " has shape " + h5::dims_to_string(got) + ", expected " +
                h5::dims_to_string(want));
}

sim::Camera read_camera(hid_t cameras, const std::string& where, const std::string& name) {
  if (!h5::link_exists(cameras, name)) throw Error(where + " is missing 'cameras/" + name + "'");
  Handle g = h5::open_group(cameras, name);
  const std::string w = where + "/cameras/" + name;
  sim::Camera cam;
  cam.name = name;
  cam.width = static_cast<int>(h5::read_attr_i64(g.get(), "width"));
  cam.height = static_cast<int>(h5::read_attr_i64(g.get(), "height"));
  if (cam.width <= 0 || cam.height <= 0 || cam.width > 16384 || cam.height > 16384)
    throw Error(w + " has an invalid image size " + std::to_string(cam.width) + "x" + std::to_string(cam.height));
  expect_dims(g.get(), w, "intrinsics", {3, 3});
  expect_dims(g.get(), w, "world_from_cam", {4, 4});
  Eigen::Matrix<double, 3, 3, Eigen::RowMajor> K;
  Eigen::Matrix<double, 4, 4, Eigen::RowMajor> wc;
  h5::read_dataset(g.get(), "intrinsics", H5T_NATIVE_DOUBLE, K.data());
  h5::read_dataset(g.get(), "world_from_cam", H5T_NATIVE_DOUBLE, wc.data());
  cam.fx = K(0, 0);
  cam.fy = K(1, 1);
  cam.cx = K(0, 2);
  cam.cy = K(1, 2);
  cam.world_from_cam.matrix() = wc;
  return cam;
}

EpisodeLayout inspect_episode(const OpenDataset& d, int index, hid_t g) {
  const std::string where = d.path + ": /data/" + demo_name(index);
  EpisodeLayout L;
  try {
    for (const char* a : {"task", "condition", "world_idx", "seed", "episode_index", "success", "keypoint_names",
                          "keypoint_dynamic", "camera_names"})
      if (!h5::attr_exists(g, a)) throw Error(where + " is missing attribute '" + std::string(a) + "'");
    L.task = h5::read_attr_string(g, "task");
    L.condition = h5::read_attr_string(g, "condition");
    L.success = h5::read_attr_i64(g, "success") != 0;
    std::vector<std::string> kp_names = h5::read_attr_strings(g, "keypoint_names");
    std::vector<uint8_t> kp_dyn = h5::read_attr_u8s(g, "keypoint_dynamic");
    if (kp_dyn.size() != kp_names.size())
      throw Error(where + " has " + std::to_string(kp_names.size()) + " keypoint_names but " +
                  std::to_string(kp_dyn.size()) + " keypoint_dynamic flags");
    for (size_t k = 0; k < kp_names.size(); ++k) L.keypoints.push_back({kp_names[k], kp_dyn[k] != 0});
    L.K = static_cast<int>(kp_names.size());
    std::vector<std::string> cam_names = h5::read_attr_strings(g, "camera_names");

    std::vector<hsize_t> tdims;
    try {
      tdims = h5::dataset_dims(g, "time");
    } catch (const Error&) {
      throw Error(where + " is missing 'time'");
    }
    if (tdims.size() != 1) throw Error(where + "/time has shape " + h5::dims_to_string(tdims) + ", expected (T)");
    L.T = static_cast<int>(tdims[0]);
    const hsize_t T = tdims[0], K = static_cast<hsize_t>(L.K);
    expect_dims(g, where, "actions", {T, kActionDim});
    expect_dims(g, where, "obs/measured_joint_pos", {T, kStateDim});
    expect_dims(g, where, "obs/measured_joint_vel", {T, kStateDim});
    expect_dims(g, where, "keypoints/world", {T, K, 3});
    if (!cam_names.empty() && !h5::link_exists(g, "cameras")) throw Error(where + " is missing 'cameras'");
    for (const std::string& name : cam_names) {
      Handle cams = h5::open_group(g, "cameras");
      sim::Camera cam = read_camera(cams.get(), where, name);
      expect_dims(g, where, "obs/" + name + "_rgb_image", {T, hsize_t(cam.height), hsize_t(cam.width), 3});
      if (h5::dataset_type_class(g, "obs/" + name + "_rgb_image") != H5T_INTEGER)
        throw Error(where + "/obs/" + name + "_rgb_image is not uint8");
      bool truth = h5::link_exists(g, "keypoints/" + name + "_truth");
      if (truth) expect_dims(g, where, "keypoints/" + name + "_truth", {T, K, 2});
      bool ann = h5::link_exists(g, "keypoints/" + name + "_status");
      if (ann) {
        expect_dims(g, where, "keypoints/" + name + "_status", {T, K});
        expect_dims(g, where, "keypoints/" + name + "_annotated", {T, K, 2});
      }
      L.cameras.push_back(cam);
      L.has_truth.push_back(truth);
      L.has_annotation.push_back(ann);
    }
  } catch (const Error& e) {
    std::string msg = e.what();
    if (msg.rfind(d.path, 0) == 0) throw;
    throw Error(where + ": " + msg);
  }
  return L;
}

Handle open_demo(const OpenDataset& d, int index) {
  if (index < 0 || index >= d.num_episodes)
    throw Error(d.path + ": episode " + std::to_string(index) + " out of range (the dataset has " +
                std::to_string(d.num_episodes) + ")");
  if (!h5::link_exists(d.data.get(), demo_name(index)))
    throw Error(d.path + ": /data/" + demo_name(index) + " is missing (num_episodes = " +
                std::to_string(d.num_episodes) + ")");
  return h5::open_group(d.data.get(), demo_name(index));
}

Episode read_episode_from(const OpenDataset& d, int index) {
  Handle demo = open_demo(d, index);
  hid_t g = demo.get();
  EpisodeLayout L = inspect_episode(d, index, g);
  const std::string where = d.path + ": /data/" + demo_name(index);
  try {
    Episode ep;
    ep.task = L.task;
    ep.condition = L.condition;
    ep.world_idx = static_cast<int>(h5::read_attr_i64(g, "world_idx"));
    // Optional (written since session 5; format_version unchanged).
    if (h5::attr_exists(g, "target_x")) ep.target_x = h5::read_attr_f64(g, "target_x");
    if (h5::attr_exists(g, "target_y")) ep.target_y = h5::read_attr_f64(g, "target_y");
    if (h5::attr_exists(g, "grasp_offset_deg")) ep.grasp_offset_deg = h5::read_attr_f64(g, "grasp_offset_deg");
    ep.seed = h5::read_attr_u64(g, "seed");
    ep.episode_index = static_cast<int>(h5::read_attr_i64(g, "episode_index"));
    ep.success = L.success;
    ep.control_dt = h5::attr_exists(g, "control_dt") ? h5::read_attr_f64(g, "control_dt") : 0.1;
    ep.cameras = L.cameras;
    ep.keypoints = L.keypoints;
    const int T = L.T, K = L.K;
    ep.time.resize(T);
    h5::read_dataset(g, "time", H5T_NATIVE_DOUBLE, ep.time.data());
    ep.actions.resize(T, kActionDim);
    h5::read_dataset(g, "actions", H5T_NATIVE_DOUBLE, ep.actions.data());
    ep.joint_pos.resize(T, kStateDim);
    h5::read_dataset(g, "obs/measured_joint_pos", H5T_NATIVE_DOUBLE, ep.joint_pos.data());
    ep.joint_vel.resize(T, kStateDim);
    h5::read_dataset(g, "obs/measured_joint_vel", H5T_NATIVE_DOUBLE, ep.joint_vel.data());
    ep.keypoints_world.resize(T, 3 * K);
    h5::read_dataset(g, "keypoints/world", H5T_NATIVE_DOUBLE, ep.keypoints_world.data());
    {
      Handle kps = h5::open_group(g, "keypoints");
      if (h5::attr_exists(kps.get(), "annotation")) ep.annotation_provenance = h5::read_attr_string(kps.get(), "annotation");
    }
    bool any_truth = false;
    for (bool b : L.has_truth) any_truth = any_truth || b;
    if (any_truth) ep.camera_keypoints.resize(L.cameras.size());
    for (size_t c = 0; c < L.cameras.size(); ++c) {
      const sim::Camera& cam = L.cameras[c];
      ep.rgb.emplace_back(static_cast<size_t>(T) * cam.width * cam.height * 3);
      h5::read_dataset(g, "obs/" + cam.name + "_rgb_image", H5T_NATIVE_UINT8, ep.rgb.back().data());
      if (!any_truth) continue;
      CameraKeypoints& ck = ep.camera_keypoints[c];
      ck.truth.resize(T, 2 * K);
      if (L.has_truth[c])
        h5::read_dataset(g, "keypoints/" + cam.name + "_truth", H5T_NATIVE_DOUBLE, ck.truth.data());
      if (L.has_annotation[c]) {
        ck.annotated.resize(T, 2 * K);
        ck.status.resize(static_cast<size_t>(T) * K);
        h5::read_dataset(g, "keypoints/" + cam.name + "_annotated", H5T_NATIVE_DOUBLE, ck.annotated.data());
        h5::read_dataset(g, "keypoints/" + cam.name + "_status", H5T_NATIVE_UINT8, ck.status.data());
      }
    }
    // A camera without stored truth gets it from the 3D keypoints.
    for (size_t c = 0; c < L.cameras.size(); ++c)
      if (any_truth && !L.has_truth[c]) {
        Episode tmp;
        tmp.time = ep.time;
        tmp.keypoints = ep.keypoints;
        tmp.keypoints_world = ep.keypoints_world;
        tmp.cameras = {ep.cameras[c]};
        fill_projected_truth(tmp);
        ep.camera_keypoints[c].truth = tmp.camera_keypoints[0].truth;
      }
    return ep;
  } catch (const Error& e) {
    std::string msg = e.what();
    if (msg.rfind(d.path, 0) == 0) throw;
    throw Error(where + ": " + msg);
  }
}

bool process_alive(long pid) { return ::kill(static_cast<pid_t>(pid), 0) == 0 || errno == EPERM; }

}  // namespace

// ---------------------------------------------------------------- DatasetWriter

struct DatasetWriter::Impl {
  std::string path, tmp;
  DatasetWriteOptions options;
  Handle file, data;
  int count = 0;
  int64_t total = 0;
  std::set<std::string> tasks;
  bool committed = false;
};

int remove_stale_temp_files(const std::string& path) {
  fs::path p(path);
  fs::path dir = p.has_parent_path() ? p.parent_path() : fs::path(".");
  const std::string prefix = p.filename().string() + ".tmp.";
  int removed = 0;
  std::error_code ec;
  for (const fs::directory_entry& e : fs::directory_iterator(dir, ec)) {
    const std::string name = e.path().filename().string();
    if (name.rfind(prefix, 0) != 0) continue;
    const std::string pid_str = name.substr(prefix.size());
    if (pid_str.empty() || pid_str.find_first_not_of("0123456789") != std::string::npos) continue;
    long pid = std::stol(pid_str);
    if (pid == ::getpid() || process_alive(pid)) continue;
    if (fs::remove(e.path(), ec)) ++removed;
  }
  return removed;
}

DatasetWriter::DatasetWriter(const std::string& path, const DatasetWriteOptions& options) : impl_(new Impl) {
  h5::silence_errors();
  check_writable_destination(path);
  require(options.deflate_level >= 0 && options.deflate_level <= 9,
          "deflate level " + std::to_string(options.deflate_level) + " is outside 0..9");
  remove_stale_temp_files(path);
  impl_->path = path;
  impl_->tmp = temp_path_for(path);
  impl_->options = options;
  impl_->file = Handle(H5Fcreate(impl_->tmp.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT));
  if (!impl_->file.valid()) throw Error("cannot create '" + impl_->tmp + "' (for '" + path + "')");
  impl_->data = h5::create_group(impl_->file.get(), "data");
  h5::write_attr_string(impl_->data.get(), "format", kFormatName);
  h5::write_attr_i64(impl_->data.get(), "format_version", kDatasetFormatVersion);
  h5::write_attr_string(impl_->data.get(), "creator", "dpga 0.1.0");
}

DatasetWriter::~DatasetWriter() {
  if (impl_ && !impl_->committed) {
    impl_->data.reset();
    impl_->file.reset();
    std::error_code ec;
    fs::remove(impl_->tmp, ec);
  }
}

void DatasetWriter::append(const Episode& ep) {
  require(!impl_->committed, "dataset '" + impl_->path + "' is already committed");
  validate_episode(ep);
  write_episode_group(impl_->data.get(), impl_->count, ep, impl_->options);
  impl_->count++;
  impl_->total += ep.num_steps();
  impl_->tasks.insert(ep.task);
}

void DatasetWriter::commit() {
  require(!impl_->committed, "dataset '" + impl_->path + "' is already committed");
  hid_t data = impl_->data.get();
  h5::write_attr_i64(data, "num_episodes", impl_->count);
  h5::write_attr_i64(data, "total", impl_->total);  // robomimic: total number of samples
  h5::write_attr_string(data, "task", impl_->tasks.size() == 1 ? *impl_->tasks.begin()
                                      : impl_->tasks.empty()   ? ""
                                                               : "mixed");
  impl_->data.reset();
  impl_->file.close_file(impl_->tmp);
  write_atomically(impl_->path, [&](const std::string& tmp) {
    // write_atomically's temporary path is ours (same pid): nothing left to write, only rename.
    if (tmp != impl_->tmp) fs::rename(impl_->tmp, tmp);
  });
  impl_->committed = true;
}

int DatasetWriter::num_appended() const { return impl_->count; }
const std::string& DatasetWriter::temp_path() const { return impl_->tmp; }

// ---------------------------------------------------------------- readers

DatasetInfo read_dataset_info(const std::string& path) {
  OpenDataset d = open_dataset(path);
  DatasetInfo info;
  info.format_version = d.version;
  info.num_episodes = d.num_episodes;
  info.annotated = d.num_episodes > 0;
  std::set<std::string> tasks;
  for (int i = 0; i < d.num_episodes; ++i) {
    Handle demo = open_demo(d, i);
    EpisodeLayout L = inspect_episode(d, i, demo.get());
    info.num_steps.push_back(L.T);
    info.tasks.push_back(L.task);
    info.conditions.push_back(L.condition);
    info.success.push_back(L.success ? 1 : 0);
    bool ann = !L.cameras.empty();
    for (bool b : L.has_annotation) ann = ann && b;
    info.episode_annotated.push_back(ann ? 1 : 0);
    info.annotated = info.annotated && ann;
    tasks.insert(L.task);
    if (i == 0) {
      for (const sim::Camera& c : L.cameras) {
        info.camera_names.push_back(c.name);
        info.camera_sizes.emplace_back(c.width, c.height);
      }
      info.keypoints = L.keypoints;
    }
  }
  info.task = tasks.size() == 1 ? *tasks.begin() : tasks.empty() ? "" : "mixed";
  return info;
}

Episode read_episode(const std::string& path, int index) {
  OpenDataset d = open_dataset(path);
  return read_episode_from(d, index);
}

std::vector<Episode> read_dataset(const std::string& path) {
  OpenDataset d = open_dataset(path);
  std::vector<Episode> eps;
  for (int i = 0; i < d.num_episodes; ++i) eps.push_back(read_episode_from(d, i));
  return eps;
}

void write_dataset(const std::string& path, const std::vector<Episode>& episodes, const DatasetWriteOptions& options) {
  DatasetWriter w(path, options);
  for (const Episode& ep : episodes) w.append(ep);
  w.commit();
}

}  // namespace dpga::data
