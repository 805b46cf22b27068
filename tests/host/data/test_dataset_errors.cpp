// Bad input to the dataset reader/writer: each case gives one clear dpga::Error line.
#include <gtest/gtest.h>
#include <hdf5.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>

#include "data/dataset.h"
#include "synthetic_episode.h"
#include "util/error.h"

namespace fs = std::filesystem;
using namespace dpga::data;

namespace {

class DatasetErrors : public ::testing::Test {
 protected:
  void SetUp() override {
    dir = fs::temp_directory_path() / ("dpga_data_err_" + std::to_string(::getpid()));
    fs::remove_all(dir);
    fs::create_directories(dir);
    good = (dir / "good.hdf5").string();
    synth::SyntheticOptions o;
    o.steps = 6;
    write_dataset(good, {synth::make_synthetic_episode(o), synth::make_synthetic_episode(o)});
  }
  void TearDown() override { fs::remove_all(dir); }

  // Copy of the good file, modified through the HDF5 C API.
  std::string modified(const std::string& name, const std::function<void(hid_t file)>& edit) {
    const std::string p = (dir / name).string();
    fs::copy_file(good, p, fs::copy_options::overwrite_existing);
    hid_t f = H5Fopen(p.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
    EXPECT_GE(f, 0);
    edit(f);
    H5Fclose(f);
    return p;
  }

  // The message of the error that reading `path` throws (fails the test when nothing throws).
  static std::string read_error(const std::string& path) {
    try {
      read_dataset(path);
    } catch (const dpga::Error& e) {
      std::string m = e.what();
      EXPECT_EQ(m.find('\n'), std::string::npos) << "one line: " << m;
      return m;
    }
    ADD_FAILURE() << "reading " << path << " did not throw";
    return "";
  }

  fs::path dir;
  std::string good;
};

void replace_dataset(hid_t file, const char* path, std::vector<hsize_t> dims) {
  H5Ldelete(file, path, H5P_DEFAULT);
  hid_t space = H5Screate_simple(static_cast<int>(dims.size()), dims.data(), nullptr);
  hid_t ds = H5Dcreate2(file, path, H5T_NATIVE_DOUBLE, space, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
  ASSERT_GE(ds, 0);
  H5Dclose(ds);
  H5Sclose(space);
}

void set_int_attr(hid_t file, const char* obj, const char* name, int64_t v) {
  hid_t g = H5Oopen(file, obj, H5P_DEFAULT);
  H5Adelete(g, name);
  hid_t space = H5Screate(H5S_SCALAR);
  hid_t a = H5Acreate2(g, name, H5T_NATIVE_INT64, space, H5P_DEFAULT, H5P_DEFAULT);
  H5Awrite(a, H5T_NATIVE_INT64, &v);
  H5Aclose(a);
  H5Sclose(space);
  H5Oclose(g);
}

}  // namespace

TEST_F(DatasetErrors, MissingFile) {
  EXPECT_EQ(read_error((dir / "nope.hdf5").string()), "cannot open '" + (dir / "nope.hdf5").string() + "': no such file");
}

TEST_F(DatasetErrors, NotHdf5) {
  const std::string p = (dir / "text.hdf5").string();
  { std::ofstream(p) << "this is not an HDF5 file\n"; }
  EXPECT_EQ(read_error(p), "not an HDF5 file or truncated: " + p);
  EXPECT_THROW(read_dataset_info(p), dpga::Error);
}

TEST_F(DatasetErrors, TruncatedCopyOfARealFile) {
  const uintmax_t size = fs::file_size(good);
  for (uintmax_t keep : {size / 2, size - 1, uintmax_t(4096), uintmax_t(100), uintmax_t(3)}) {
    const std::string p = (dir / ("trunc_" + std::to_string(keep) + ".hdf5")).string();
    fs::copy_file(good, p, fs::copy_options::overwrite_existing);
    fs::resize_file(p, keep);
    EXPECT_EQ(read_error(p), "not an HDF5 file or truncated: " + p) << "kept " << keep << " of " << size << " bytes";
    EXPECT_THROW(read_dataset_info(p), dpga::Error);
  }
}

TEST_F(DatasetErrors, ForeignHdf5) {
  const std::string p = (dir / "foreign.h5").string();
  hid_t f = H5Fcreate(p.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
  hid_t g = H5Gcreate2(f, "observations", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
  H5Gclose(g);
  H5Fclose(f);
  EXPECT_EQ(read_error(p), "not a dpga dataset (no /data group / format_version): " + p);
  // A robomimic-like /data group without our format_version is foreign too.
  const std::string q = modified("robomimic.hdf5", [](hid_t file) {
    hid_t d = H5Gopen2(file, "data", H5P_DEFAULT);
    H5Adelete(d, "format_version");
    H5Gclose(d);
  });
  EXPECT_EQ(read_error(q), "not a dpga dataset (no /data group / format_version): " + q);
}

TEST_F(DatasetErrors, WrongVersion) {
  const std::string p = modified("v99.hdf5", [](hid_t f) { set_int_attr(f, "/data", "format_version", 99); });
  EXPECT_EQ(read_error(p), p + ": dataset format version 99 is not supported (this build reads version 1)");
}

TEST_F(DatasetErrors, MissingKeys) {
  struct Case {
    const char* link;
    const char* expect;
  };
  for (Case c : {Case{"/data/demo_1/obs/front_rgb_image", "/data/demo_1 is missing 'obs/front_rgb_image'"},
                 Case{"/data/demo_0/actions", "/data/demo_0 is missing 'actions'"},
                 Case{"/data/demo_0/time", "/data/demo_0 is missing 'time'"},
                 Case{"/data/demo_0/obs", "/data/demo_0 is missing 'obs/measured_joint_pos'"},
                 Case{"/data/demo_1", "/data/demo_1 is missing (num_episodes = 2)"},
                 Case{"/data/demo_0/cameras/front", "/data/demo_0 is missing 'cameras/front'"}}) {
    const std::string p = modified("missing.hdf5", [&](hid_t f) { ASSERT_GE(H5Ldelete(f, c.link, H5P_DEFAULT), 0); });
    EXPECT_EQ(read_error(p), p + ": " + c.expect);
  }
  const std::string p = modified("noattr.hdf5", [](hid_t f) {
    hid_t g = H5Gopen2(f, "/data/demo_0", H5P_DEFAULT);
    H5Adelete(g, "keypoint_names");
    H5Gclose(g);
  });
  EXPECT_EQ(read_error(p), p + ": /data/demo_0 is missing attribute 'keypoint_names'");
}

TEST_F(DatasetErrors, InconsistentShapes) {
  std::string p = modified("shape1.hdf5", [](hid_t f) { replace_dataset(f, "/data/demo_0/actions", {5, 7}); });
  EXPECT_EQ(read_error(p), p + ": /data/demo_0/actions has shape 5x7, expected 6x7");
  p = modified("shape2.hdf5", [](hid_t f) { replace_dataset(f, "/data/demo_1/obs/measured_joint_vel", {6, 6}); });
  EXPECT_EQ(read_error(p), p + ": /data/demo_1/obs/measured_joint_vel has shape 6x6, expected 6x7");
  p = modified("shape3.hdf5", [](hid_t f) { replace_dataset(f, "/data/demo_0/obs/front_rgb_image", {6, 96, 127, 3}); });
  EXPECT_EQ(read_error(p), p + ": /data/demo_0/obs/front_rgb_image has shape 6x96x127x3, expected 6x96x128x3");
  p = modified("shape4.hdf5", [](hid_t f) { replace_dataset(f, "/data/demo_0/keypoints/world", {6, 3, 3}); });
  EXPECT_EQ(read_error(p), p + ": /data/demo_0/keypoints/world has shape 6x3x3, expected 6x2x3");
  p = modified("shape5.hdf5", [](hid_t f) { set_int_attr(f, "/data/demo_0/cameras/front", "width", 0); });
  EXPECT_EQ(read_error(p), p + ": /data/demo_0/cameras/front has an invalid image size 0x96");
  p = modified("count.hdf5", [](hid_t f) { set_int_attr(f, "/data", "num_episodes", 3); });
  EXPECT_EQ(read_error(p), p + ": /data/demo_2 is missing (num_episodes = 3)");
}

TEST_F(DatasetErrors, EpisodeOutOfRange) {
  try {
    read_episode(good, 2);
    FAIL();
  } catch (const dpga::Error& e) {
    EXPECT_EQ(std::string(e.what()), good + ": episode 2 out of range (the dataset has 2)");
  }
}

TEST_F(DatasetErrors, UnwritableDestination) {
  EXPECT_THROW(DatasetWriter((dir / "no_such_dir" / "d.hdf5").string()), dpga::Error);
  EXPECT_THROW(DatasetWriter(dir.string()), dpga::Error);  // a directory
  if (::geteuid() != 0) {  // root writes anywhere
    fs::create_directories(dir / "ro");
    fs::permissions(dir / "ro", fs::perms::owner_read | fs::perms::owner_exec);
    EXPECT_THROW(DatasetWriter((dir / "ro" / "d.hdf5").string()), dpga::Error);
    fs::permissions(dir / "ro", fs::perms::owner_all);
  }
}

TEST_F(DatasetErrors, InvalidEpisodesAreRejectedOnAppend) {
  synth::SyntheticOptions o;
  o.steps = 4;
  const Episode base = synth::make_synthetic_episode(o);
  auto append_error = [&](const std::function<void(Episode&)>& edit) {
    Episode ep = base;
    edit(ep);
    DatasetWriter w((dir / "bad.hdf5").string());
    try {
      w.append(ep);
    } catch (const dpga::Error& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_EQ(append_error([](Episode& e) { e.time.clear(); }), "episode has no steps (time is empty)");
  EXPECT_EQ(append_error([](Episode& e) { e.joint_pos.resize(4, 6); }), "episode field 'joint_pos' is 4x6, expected 4x7");
  EXPECT_EQ(append_error([](Episode& e) { e.rgb[0].resize(10); }),
            "camera 'front' has 10 image bytes, expected T*H*W*3 = 147456");
  EXPECT_EQ(append_error([](Episode& e) { e.cameras[0].name = "a/b"; }), "camera name 'a/b' is not usable as an HDF5 key");
  EXPECT_EQ(append_error([](Episode& e) { e.keypoints_world.resize(4, 3); }),
            "episode field 'keypoints_world' is 4x3, expected 4x6");
  EXPECT_EQ(append_error([](Episode& e) { e.task.clear(); }), "episode has no task name");
  EXPECT_FALSE(fs::exists(dir / "bad.hdf5"));
}
