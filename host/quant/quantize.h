#pragma once
// The quantizer (docs/quantization.md): a float executor of the integer graph's topology
// (channels-last, the float meaning of every integer op of docs/model-format.md §3) that
//   1. calibrates: records the range of every quantized tensor over calibration samples, on the
//      encoder and on EVERY DDIM step of the float sampler (the denoiser's ranges move with t);
//   2. emits: derives every integer parameter (folded BN, int8 per-channel weights, int32
//      biases, multipliers/shifts, LUTs, FiLM step tables, DDIM coefficients, A^+) into a
//      QuantizedModel;
// and the float-vs-integer report (keypoints in px, DDIM actions RMS from the same noise).
#include <algorithm>
#include <cstdint>
#include <functional>
#include <map>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "policy/dp_model.h"
#include "policy/dpga_model.h"
#include "policy/training_data.h"
#include "quant/int_reference.h"
#include "quant/quantized_model.h"

namespace dpga::quant {

// One policy input: To frames (oldest first), each all cameras [C][H][W][3] RGB, raw state.
struct PolicySample {
  std::vector<std::vector<uint8_t>> frames;  // [To] x [C*H*W*3]
  std::vector<double> state;                 // [To * Ds] raw (dataset units)
  // mop-*: the prompt keypoints of each frame, [To][C*K*2] pixels (empty = no markers drawn).
  std::vector<std::vector<double>> marker_px;
};

// A calibrated range: min / max, and with `reservoir_cap` > 0 a uniform reservoir sample of the
// values (deterministic) from which percentile ranges are taken.
struct Range {
  double lo = 1e300, hi = -1e300;
  std::vector<float> kept;
  uint64_t seen = 0, lcg = 0x2545F4914F6CDD1Dull;
  static inline size_t reservoir_cap = 0;
  void add(double v) {
    if (v < lo) lo = v;
    if (v > hi) hi = v;
    if (reservoir_cap == 0) return;
    ++seen;
    if (kept.size() < reservoir_cap) {
      kept.push_back(static_cast<float>(v));
      return;
    }
    lcg = lcg * 6364136223846793005ull + 1442695040888963407ull;
    const uint64_t j = (lcg >> 11) % seen;
    if (j < reservoir_cap) kept[j] = static_cast<float>(v);
  }
  // Narrows [lo, hi] to the (100 - p) / 2 and (100 + p) / 2 percentiles of the kept values.
  void clip_to_percentile(double p);
};
using RangeMap = std::map<uint32_t, Range>;

// Float execution of the graph; with `record` set it records ranges, with `emit` set it writes
// the integer parameters derived from `ranges` into the model.
class FloatGraph {
 public:
  // net: a DpgaNet<float> (keypoint variants) or a DpNet<float> (dp family).
  FloatGraph(policy::PolicyNet<float>& net, const policy::Normalizer& state_norm, const policy::Normalizer& action_norm);

  // Per camera: features [K][E] and keypoints [K][2] (unit coordinates); dp family: the global
  // feature g [E] and no keypoints.
  struct Encoding {
    std::vector<std::vector<float>> features, keypoints;
  };
  Encoding encode(const uint8_t* rgb);
  // Mish(global cond) [Dg]; overrides as in IntReference (unit Q16 coordinates) or nullptr.
  std::vector<float> mish_cond(const Encoding* frames, const double* state_raw, const KeypointOverride* overrides);
  std::vector<float> unet(const std::vector<float>& x, int k, const std::vector<float>& mg);
  // DDIM from the same initial noise as the target (gaussian_q12 / 4096); returns x_0 [Ta][Da].
  std::vector<float> sample(const std::vector<float>& mg, uint64_t seed, std::vector<std::vector<float>>* eps_trace = nullptr);

  RangeMap* record = nullptr;
  QuantizedModel* emit = nullptr;
  const RangeMap* ranges = nullptr;
  // Sensitivity analysis (with `ranges`): the U-Net's tensors whose key `fake` accepts are
  // rounded to their int8 / int16 grid, and its conv weights (key role fmt::kWeights) to their
  // per-channel int8 grid, in otherwise float arithmetic.
  const std::function<bool(uint32_t key)>* fake = nullptr;

  const fmt::Dims& dims() const { return d_; }
  // The U-Net tensors to quantize as int16 (fmt::Dims::unet_wide, kMaxWideTensors bytes).
  void set_wide(const uint8_t* flags) { std::copy(flags, flags + fmt::kMaxWideTensors, d_.unet_wide); }
  // Every U-Net activation int16 (fmt::Dims::unet_s16; the unet_wide flags must be 0).
  void set_unet_s16(bool on) { d_.unet_s16 = on ? 1 : 0; }
  std::vector<int> timesteps() const;

 private:
  struct Impl;
  policy::ConditionalUnet1D<float>& unet_net();
  Encoding encode_global(const uint8_t* rgb);
  policy::PolicyNet<float>& net_;
  policy::DpgaNet<float>* kp_net_;  // exactly one of the two is set
  policy::DpNet<float>* dp_net_;
  policy::Normalizer sn_, an_;
  fmt::Dims d_;
};

// Dimensions of a policy model (its config + variant); throws for variants without a format (act).
fmt::Dims dims_of(const policy::PolicyConfig& cfg, policy::Variant variant);

// The int8 / int16 choice of the U-Net's GroupNorm and Mish outputs (docs/quantization.md §1,
// "int8 vs int16"). With select_samples > 0 the quantizer measures, on that many calibration
// samples (each its own initial noise), the integer-vs-float RMS of the final DDIM sample with
// every candidate tensor int16 alone, then adds candidates greedily, best first, keeping each
// only if it lowers the RMS of the set, until max_tensors are int16.
struct WideOptions {
  int select_samples = 0;        // 0: no search (all int8, or `fixed`)
  int max_tensors = fmt::kMaxWideTensors;
  std::vector<uint8_t> fixed;    // non-empty: exactly these flags, no search (tests, experiments)
  bool unet_s16 = false;         // the whole U-Net int16 instead (no per-tensor choice)
};
struct WideCandidate {
  int tensor = 0;                // index into fmt::Dims::unet_wide
  std::string name;              // "norm r3.b1", "mish final", ...
  int64_t elements = 0;          // per U-Net evaluation
  double rms_alone = 0;          // action RMS with only this tensor int16
  bool chosen = false;
};
struct WideReport {
  int samples = 0;
  double rms_int8 = 0, rms_chosen = 0;  // on the selection samples
  std::vector<WideCandidate> candidates;
  nlohmann::json to_json() const;
};

// Where the integer U-Net's error comes from: the float sampler with one class of U-Net tensors
// rounded to its integer grid at a time (the rest float), action RMS against the plain float
// sampler from the same noise, on `samples` (their condition float). Classes: "conv outputs",
// "norm outputs", "mish outputs", "film outputs", "residual sums", "concat + resample",
// "conv weights", "condition" (Mish(cond) rounded), "all" of them together, and "all but X"
// (what an exact X would leave).
struct SensitivityRow {
  std::string tensors;
  double action_rms = 0;
};
std::vector<SensitivityRow> unet_sensitivity(policy::PolicyNet<float>& net, const policy::Normalizer& state_norm,
                                             const policy::Normalizer& action_norm, const RangeMap& ranges,
                                             const std::vector<PolicySample>& samples, uint64_t seed,
                                             const fmt::Dims& model_dims);  // its int8 / int16 choice

// `range_percentile` < 100 clips every activation range to the central percentile of its
// calibration values (100 = min / max).
QuantizedModel quantize_model(policy::PolicyNet<float>& net, const policy::Normalizer& state_norm,
                              const policy::Normalizer& action_norm, const std::vector<PolicySample>& calibration,
                              const std::string& task, double range_percentile = 100.0,
                              const WideOptions& wide = {}, WideReport* wide_report = nullptr,
                              RangeMap* ranges_out = nullptr);

struct QuantReport {
  int samples = 0;
  double kp_mean_px = 0, kp_max_px = 0;      // |int - float| keypoint distance, pixels
  double action_rms = 0, action_max = 0;     // normalized units, same initial noise
  double eps_rms_first = 0;                  // first DDIM step eps RMS (Q12 units / 4096)
  // Where the action error comes from (only with the calibration ranges; -1 = not measured):
  // the float sampler run on the dequantized integer condition vs on the float condition (the
  // encoder + conditioning share; the rest is the integer U-Net / sampler), and the condition's
  // own |int - float| RMS in float units, split into the image part (features / coordinates /
  // global feature) and the state part, with the condition's int8 step.
  double action_rms_from_cond = -1;
  double cond_rms_image = -1, cond_rms_state = -1, cond_step = -1;
  nlohmann::json to_json() const;
};

QuantReport compare_float_int(policy::PolicyNet<float>& net, const policy::Normalizer& state_norm,
                              const policy::Normalizer& action_norm, const QuantizedModel& model,
                              const std::vector<PolicySample>& samples, uint64_t seed,
                              const RangeMap* calibration_ranges = nullptr);

// mop-*: the sample's frame o for camera c with its markers drawn (host/policy/markers.h); the
// plain frame for other variants or without marker positions.
std::vector<uint8_t> frame_with_markers(const fmt::Dims& d, const PolicySample& s, int o);

// Synthetic frames (smooth gradients + random rectangles) for models without a dataset.
std::vector<PolicySample> synthetic_samples(const fmt::Dims& d, int count, uint64_t seed);

// Raw state [Ds] (double) -> Q16 int32, saturated.
std::vector<int32_t> state_to_q16(const std::vector<double>& state);

}  // namespace dpga::quant
