#pragma once
// PNG output for contact sheets, previews and debugging (atomic: temp file + rename).
#include <cstdint>
#include <string>
#include <vector>

namespace dpga::data {

// Writes an RGB image (height x width x 3, row-major) as PNG to `path`, atomically.
void save_png(const std::string& path, const std::vector<uint8_t>& rgb, int width, int height);
void save_png(const std::string& path, const uint8_t* rgb, int width, int height);

// Reads a PNG (or any image OpenCV decodes) as RGB; throws dpga::Error when it cannot.
std::vector<uint8_t> load_image_rgb(const std::string& path, int& width, int& height);

}  // namespace dpga::data
