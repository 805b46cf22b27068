#pragma once
// HDF5 datasets of episodes (layout: docs/dataset.md; readable with h5py).
// Writes are atomic: DatasetWriter streams episodes into a temporary file and renames it onto
// the destination in commit(); a killed process leaves no half-written dataset behind.
// Readers validate the file (format version, required keys, shapes) and throw dpga::Error with
// one clear line for a truncated, foreign or incompatible file.
#include <cstdint>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "data/episode.h"

namespace dpga::data {

constexpr int kDatasetFormatVersion = 1;

struct DatasetInfo {
  int format_version = 0;
  std::string task;            // the episodes' common task, "mixed" when they differ, "" when empty
  int num_episodes = 0;
  std::vector<int> num_steps;  // per episode
  std::vector<std::string> camera_names;
  bool annotated = false;      // every episode has keypoint annotation
  // Per episode (same order as num_steps).
  std::vector<std::string> tasks, conditions;
  std::vector<uint8_t> success;
  std::vector<uint8_t> episode_annotated;
  // Of the first episode (every episode of a recorded dataset shares them).
  std::vector<std::pair<int, int>> camera_sizes;  // (width, height) per camera
  std::vector<KeypointInfo> keypoints;
  int64_t total_steps() const {
    int64_t n = 0;
    for (int t : num_steps) n += t;
    return n;
  }
};

struct DatasetWriteOptions {
  // Deflate level of the image datasets (0 = uncompressed; 1 is the measured sweet spot, see
  // docs/dataset.md). Low-dimensional datasets are stored uncompressed and contiguous.
  int deflate_level = 1;
};

class DatasetWriter {
 public:
  // Checks the destination is writable, removes stale temporary files that dead processes left
  // for the same destination, and creates this process's temporary file.
  explicit DatasetWriter(const std::string& path, const DatasetWriteOptions& options = {});
  ~DatasetWriter();                                 // without commit(): removes the temporary file
  void append(const Episode& ep);
  void commit();  // closes and renames onto the destination
  int num_appended() const;
  const std::string& temp_path() const;
 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

DatasetInfo read_dataset_info(const std::string& path);
Episode read_episode(const std::string& path, int index);
std::vector<Episode> read_dataset(const std::string& path);
// Writes all episodes atomically (used by `dpga annotate` to update a dataset in place).
void write_dataset(const std::string& path, const std::vector<Episode>& episodes,
                   const DatasetWriteOptions& options = {});

// Removes "<path>.tmp.<pid>" files whose process no longer exists; returns how many it removed.
int remove_stale_temp_files(const std::string& path);

}  // namespace dpga::data
