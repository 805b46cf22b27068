// The tracker on the built-in sequence: it tracks (sanity against the known motion) and its
// output hash is the x86-64 golden value on every architecture (bit-exactness under qemu).
// Then a degenerate sequence in a deep pyramid (docs/fixed-point.md §6, the guess clamp): every
// result stays within +-2^29, some reach that bound, and the outputs are the same on a second run
// and on every architecture. --print (Linux builds) prints both hashes, which is how the constants
// were made.
#include "harness.h"
#include "tracker_sequence.h"

namespace {

// 320x224, window 3, max_level 7 (7 levels), texture and residual checks off: the config whose
// saturated 2048 px steps at the 5x4 top level were doubled past int32 before the guess clamp.
constexpr int32_t kDegWidth = 320, kDegHeight = 224, kDegFrames = 6, kDegPoints = 9 * 7, kDegProbes = 12 * 9;
constexpr int32_t kGuessBound = 1 << 29;
constexpr uint32_t kDegenerateHash = 0x2fdbff22u;  // x86-64, see --print

struct DegenerateResult {
  uint32_t hash;
  int32_t beyond_bound;  // coordinates outside +-2^29: must be 0
  int32_t at_bound;      // coordinates exactly at +-2^29 (the clamp engaged)
  int32_t bad_status;    // statuses that are not a TrackStatus
  dpga::Status status;
};

// Frame t: an almost straight edge (even t) or stripes (odd t, parabolic lobes approximating a
// sine of period 11 px) along a slightly slanted axis moving 0.43 px a frame, so every window's
// gradient matrix is nearly rank one.
void degenerate_frame(uint8_t* frame, int32_t t) {
  const int32_t period = 11 * 256, half = period / 2;  // Q8 px
  for (int32_t y = 0; y < kDegHeight; ++y)
    for (int32_t x = 0; x < kDegWidth; ++x) {
      const int32_t edge_q8 = (230 * (256 * x - 110 * t)) / 256 + (y * 13 * 256) / 1000;
      int32_t v;
      if (t % 2 != 0) {
        int32_t phase = edge_q8 % period;
        if (phase < 0) phase += period;
        const int64_t u = phase < half ? phase : phase - half;
        const int32_t lobe = static_cast<int32_t>(4 * u * (half - u) * 90 / (int64_t{half} * half));
        v = phase < half ? 128 + lobe : 128 - lobe;
      } else {
        v = (edge_q8 > kDegWidth / 2 * 256 ? 200 : 40) + y / 50;
      }
      frame[y * kDegWidth + x] = static_cast<uint8_t>(v);
    }
}

// nx x ny grid from `margin` px outside the image to `margin` px beyond it, off-integer.
void grid_points(int32_t nx, int32_t ny, int32_t margin, dpga::TrackPoint* out) {
  for (int32_t j = 0; j < ny; ++j)
    for (int32_t i = 0; i < nx; ++i) {
      dpga::TrackPoint& p = out[j * nx + i];
      p.x = (-margin + (kDegWidth - 1 + 2 * margin) * i / (nx - 1)) * 65536 + (9001 * (i + 3 * j)) % 65536;
      p.y = (-margin + (kDegHeight - 1 + 2 * margin) * j / (ny - 1)) * 65536 + (17777 * (j + 5 * i)) % 65536;
    }
}

DegenerateResult run_degenerate_sequence() {
  static uint8_t frame[kDegWidth * kDegHeight];
  static uint8_t state[200 * 1024];
  DegenerateResult r{0, 0, 0, 0, dpga::kOk};
  dpga::TrackerConfig cfg = dpga::tracker_default_config(kDegWidth, kDegHeight);
  cfg.window = 3;
  cfg.max_level = 7;
  cfg.min_eig_q20 = 0;
  cfg.max_error_q8 = 0;
  if (dpga::tracker_state_size(cfg) > sizeof state) {
    r.status = dpga::kErrBufferTooSmall;
    return r;
  }
  dpga::Tracker tracker;
  r.status = dpga::tracker_init(&tracker, cfg, state, sizeof state);
  if (r.status != dpga::kOk) return r;
  // Tracks (9 x 7, 14 px margin) follow their own outputs; probes (12 x 9, 40 px margin) start
  // afresh from the same positions on every frame.
  dpga::TrackPoint pts[kDegPoints], probes[kDegProbes];
  grid_points(9, 7, 14, pts);
  grid_points(12, 9, 40, probes);
  degenerate_frame(frame, 0);
  r.status = dpga::tracker_set_reference(&tracker, frame, kDegWidth);
  if (r.status != dpga::kOk) return r;
  for (int32_t f = 1; f < kDegFrames; ++f) {
    degenerate_frame(frame, f);
    dpga::TrackPoint in[kDegPoints + kDegProbes], out[kDegPoints + kDegProbes];
    for (int32_t i = 0; i < kDegPoints; ++i) in[i] = pts[i];
    for (int32_t i = 0; i < kDegProbes; ++i) in[kDegPoints + i] = probes[i];
    uint8_t st[kDegPoints + kDegProbes];
    int32_t err[kDegPoints + kDegProbes];
    r.status = dpga::tracker_track(&tracker, frame, kDegWidth, in, out, st, err, kDegPoints + kDegProbes);
    if (r.status != dpga::kOk) return r;
    for (int32_t i = 0; i < kDegPoints + kDegProbes; ++i) {
      uint8_t bytes[13];
      dpga::le::write_i32(bytes, out[i].x);
      dpga::le::write_i32(bytes + 4, out[i].y);
      bytes[8] = st[i];
      dpga::le::write_i32(bytes + 9, err[i]);
      r.hash = dpga::crc32_update(r.hash, bytes, sizeof bytes);
      const int32_t coords[2] = {out[i].x, out[i].y};
      for (const int32_t v : coords) {
        if (v > kGuessBound || v < -kGuessBound) ++r.beyond_bound;
        if (v == kGuessBound || v == -kGuessBound) ++r.at_bound;
      }
      if (st[i] > dpga::kTrackLostHighError) ++r.bad_status;
    }
    for (int32_t i = 0; i < kDegPoints; ++i) pts[i] = out[i];
  }
  return r;
}

}  // namespace

int main(int argc, char** argv) {
  const dpga::vectors::TrackerSequenceResult r = dpga::vectors::run_tracker_sequence();
  const DegenerateResult d = run_degenerate_sequence();
#if defined(__linux__)
  if (argc > 1 && argv[1][0] == '-') {
    dpga::harness::print("tracker sequence ");
    dpga::harness::print_hex32(r.hash);
    dpga::harness::print("\ndegenerate sequence ");
    dpga::harness::print_hex32(d.hash);
    dpga::harness::print("\n");
    return 0;
  }
#else
  (void)argc;
  (void)argv;
#endif
  DPGA_CHECK_EQ(r.status, dpga::kOk);
  // Every point stays in view and tracked; >= 90 % are within 0.1 px of the truth.
  DPGA_CHECK_EQ(r.tracked, dpga::vectors::kSeqPoints * dpga::vectors::kSeqFrames);
  DPGA_CHECK(r.within_tenth * 10 >= r.tracked * 9);
  dpga::harness::print("tracked ");
  dpga::harness::print_u32(static_cast<uint32_t>(r.tracked));
  dpga::harness::print(", within 0.1 px ");
  dpga::harness::print_u32(static_cast<uint32_t>(r.within_tenth));
  dpga::harness::print("\n");
  dpga::harness::check_hash(r.hash, dpga::vectors::kTrackerSequenceHash, "tracker_sequence_hash");

  DPGA_CHECK_EQ(d.status, dpga::kOk);
  DPGA_CHECK_EQ(d.beyond_bound, 0);
  DPGA_CHECK_EQ(d.bad_status, 0);
  DPGA_CHECK(d.at_bound > 0);  // the sequence does reach the clamp
  dpga::harness::print("degenerate: ");
  dpga::harness::print_u32(static_cast<uint32_t>(d.at_bound));
  dpga::harness::print(" coordinates at +-2^29\n");
  const DegenerateResult again = run_degenerate_sequence();
  DPGA_CHECK_EQ(again.hash, d.hash);
  dpga::harness::check_hash(d.hash, kDegenerateHash, "tracker_degenerate_hash");
  return dpga::harness::finish();
}
