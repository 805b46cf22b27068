#pragma once
// Episode videos with keypoints drawn (used by `dpga record --video DIR` and `dpga eval`).
#include <string>

#include "data/episode.h"

namespace dpga::data {

// Writes one video of camera `cam` of the episode to `path` (.mp4 or .avi, chosen by the
// extension), upscaled for viewing, with the truth keypoints drawn as circles and, where the
// episode is annotated, the annotated/tracked keypoints as x-marks (lost ones in grey).
void write_episode_video(const Episode& ep, int cam, const std::string& path, int fps = 10);

}  // namespace dpga::data
