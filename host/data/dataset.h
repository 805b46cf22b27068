#pragma once
// HDF5 datasets of episodes (layout: docs/dataset.md; readable with h5py).
// Writes are atomic: DatasetWriter streams episodes into a temporary file and renames it onto
// the destination in commit(); a killed process leaves no half-written dataset behind.
// Readers validate the file (format version, required keys, shapes) and throw dpga::Error with
// one clear line for a truncated, foreign or incompatible file.
#include <memory>
#include <string>
#include <vector>

#include "data/episode.h"

namespace dpga::data {

constexpr int kDatasetFormatVersion = 1;

struct DatasetInfo {
  int format_version = 0;
  std::string task;
  int num_episodes = 0;
  std::vector<int> num_steps;  // per episode
  std::vector<std::string> camera_names;
  bool annotated = false;      // every episode has keypoint annotation
};

class DatasetWriter {
 public:
  explicit DatasetWriter(const std::string& path);  // checks the destination is writable
  ~DatasetWriter();                                 // without commit(): removes the temporary file
  void append(const Episode& ep);
  void commit();  // closes and renames onto the destination
 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

DatasetInfo read_dataset_info(const std::string& path);
Episode read_episode(const std::string& path, int index);
std::vector<Episode> read_dataset(const std::string& path);
// Writes all episodes atomically (used by `dpga annotate` to update a dataset in place).
void write_dataset(const std::string& path, const std::vector<Episode>& episodes);

}  // namespace dpga::data
