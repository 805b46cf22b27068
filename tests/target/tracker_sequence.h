// The built-in tracker sequence shared by tests/target/test_tracker.cpp and the host: 128x96
// frames of the example scene moving (0.75, -0.40) px per frame, a grid of 35 points tracked
// through 6 frames with the default config. The CRC32 of every output (positions, statuses,
// errors; little-endian) must equal kTrackerSequenceHash on every architecture.
#ifndef DPGA_TESTS_TARGET_TRACKER_SEQUENCE_H
#define DPGA_TESTS_TARGET_TRACKER_SEQUENCE_H

#include <stdint.h>

#include "dpga/dpga.h"
#include "dpga_example_scene.h"
#include "dpga_shared/crc32.h"
#include "dpga_shared/little_endian.h"

namespace dpga {
namespace vectors {

constexpr int32_t kSeqWidth = 128, kSeqHeight = 96, kSeqFrames = 6, kSeqPoints = 35;
constexpr int32_t kSeqVx = 192, kSeqVy = -102;  // Q8 px per frame

struct TrackerSequenceResult {
  uint32_t hash;
  int32_t tracked;        // point-frames with kTrackOk
  int32_t within_tenth;   // of those, how many are within 0.1 px of the truth (both axes)
  Status status;
};

// Static buffers so the bare-metal stack stays small.
inline TrackerSequenceResult run_tracker_sequence() {
  static uint8_t frame[kSeqWidth * kSeqHeight];
  static uint8_t state[48 * 1024];
  TrackerSequenceResult r{0, 0, 0, kOk};
  const TrackerConfig cfg = tracker_default_config(kSeqWidth, kSeqHeight);
  Tracker tracker;
  if (tracker_state_size(cfg) > sizeof state) {
    r.status = kErrBufferTooSmall;
    return r;
  }
  r.status = tracker_init(&tracker, cfg, state, sizeof state);
  if (r.status != kOk) return r;
  TrackPoint pts[kSeqPoints], truth[kSeqPoints];
  for (int32_t i = 0; i < kSeqPoints; ++i) {
    // 7 x 5 grid, off-integer positions.
    pts[i].x = (20 + 14 * (i % 7)) * 65536 + 13107 * (i % 3);
    pts[i].y = (18 + 15 * (i / 7)) * 65536 + 21845 * (i % 2);
    truth[i] = pts[i];
  }
  example::render_frame(frame, kSeqWidth, kSeqHeight, 0, 0);
  r.status = tracker_set_reference(&tracker, frame, kSeqWidth);
  if (r.status != kOk) return r;
  for (int32_t f = 1; f <= kSeqFrames; ++f) {
    example::render_frame(frame, kSeqWidth, kSeqHeight, kSeqVx * f, kSeqVy * f);
    uint8_t st[kSeqPoints];
    int32_t err[kSeqPoints];
    r.status = tracker_track(&tracker, frame, kSeqWidth, pts, pts, st, err, kSeqPoints);
    if (r.status != kOk) return r;
    for (int32_t i = 0; i < kSeqPoints; ++i) {
      uint8_t bytes[13];
      le::write_i32(bytes, pts[i].x);
      le::write_i32(bytes + 4, pts[i].y);
      bytes[8] = st[i];
      le::write_i32(bytes + 9, err[i]);
      r.hash = crc32_update(r.hash, bytes, sizeof bytes);
      if (st[i] != kTrackOk) continue;
      ++r.tracked;
      const int32_t tx = truth[i].x + kSeqVx * f * 256, ty = truth[i].y + kSeqVy * f * 256;
      const int32_t ex = pts[i].x - tx, ey = pts[i].y - ty;
      if (ex < 6554 && ex > -6554 && ey < 6554 && ey > -6554) ++r.within_tenth;
    }
  }
  return r;
}

constexpr uint32_t kTrackerSequenceHash = 0xbdaaf342u;  // x86-64, see test_tracker.cpp --print

}  // namespace vectors
}  // namespace dpga

#endif
