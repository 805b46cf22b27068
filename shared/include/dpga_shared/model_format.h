// The .dpga model blob layout, shared by the host writer (host/quant) and the target loader.
// docs/model-format.md is the specification; this header is its machine-readable half: the
// header field offsets, the section ids and, in for_each_section(), the complete list of
// sections a model of given dimensions must contain, with element type and count. Writer and
// loader both iterate that list, so they cannot disagree on what a model holds.
//
// Dependency-free (stdint/stddef only), no heap, no floating point: usable on the target.
#ifndef DPGA_SHARED_MODEL_FORMAT_H
#define DPGA_SHARED_MODEL_FORMAT_H

#include <stddef.h>
#include <stdint.h>

#include "dpga_shared/little_endian.h"

namespace dpga {
namespace fmt {

constexpr uint32_t kMagic = 0x41475044u;  // "DPGA" little-endian
constexpr uint32_t kVersion = 4;     // 2: dp family (variants 4-6, spatial_keypoints) | per-tensor int16 U-Net; 3: both + DDIM noise S; 4: + int16 U-Net (unet_s16)
constexpr uint32_t kMinVersion = 3;  // older blobs have 4 DDIM coefficients per step: re-quantize them; a v3 blob has unet_s16 = 0
constexpr uint32_t kHeaderBytes = 1024;   // fixed header, section table follows at this offset
constexpr uint32_t kAlign = 16;           // every section offset is a multiple of 16
constexpr uint32_t kCrcStart = 16;        // CRC-32 covers bytes [16, blob_bytes)

// Limits (the loader rejects larger values as malformed).
constexpr int32_t kMaxCameras = 4;
constexpr int32_t kMaxKeypoints = 4;      // per camera
constexpr int32_t kMaxStages = 4;
constexpr int32_t kMaxBlocksPerStage = 4;
constexpr int32_t kMaxUnetLevels = 4;
constexpr int32_t kMaxDdimSteps = 16;
// Per DDIM step, int64 Q32: A = 1/sqrt(ab_t), B = sqrt(1-ab_t)/sqrt(ab_t), C = sqrt(ab_prev),
// D = sqrt(1 - ab_prev - sigma^2), S = sigma (0 for eta = 0); docs/model-format.md.
constexpr int32_t kDdimCoeffs = 5;
constexpr int32_t kMaxAttnLayers = 8;
constexpr int32_t kNameBytes = 16;        // NUL-padded names
constexpr int32_t kTaskNameBytes = 32;
constexpr int32_t kMaxWideTensors = 128;  // U-Net tensors with an int8/int16 choice (header bytes)
constexpr int32_t kMaxSpatialKeypoints = 64;  // dp family: spatial-softmax channels

enum Variant : int32_t {
  kVariantDefault = 0, kVariantCoord = 1, kVariantNoRouting = 2, kVariantNoAttnSup = 3,
  // The dp family (format version 2): GlobalEnc per camera, no keypoint head; mop-* draw markers
  // at the prompt keypoints on the image before the encoder.
  kVariantDp = 4, kVariantMopBox = 5, kVariantMopPoint = 6,
};
constexpr bool is_global_family(int32_t variant) { return variant >= kVariantDp && variant <= kVariantMopPoint; }
constexpr bool draws_markers(int32_t variant) { return variant == kVariantMopBox || variant == kVariantMopPoint; }

// Element types of sections.
enum DType : uint32_t { kI8 = 1, kU8 = 2, kI16 = 3, kU16 = 4, kI32 = 5, kI64 = 6 };
inline uint32_t dtype_bytes(uint32_t t) {
  return t == kI8 || t == kU8 ? 1u : t == kI16 || t == kU16 ? 2u : t == kI32 ? 4u : t == kI64 ? 8u : 0u;
}

// ---- header byte offsets (all fields little-endian int32 unless noted) ----------------------
namespace off {
constexpr uint32_t kMagic = 0, kVersion = 4, kBlobBytes = 8, kCrc = 12;
constexpr uint32_t kHeaderBytes = 16, kSectionCount = 20, kArenaBytes = 24, kVariant = 28;
constexpr uint32_t kCameras = 32, kImageWidth = 36, kImageHeight = 40, kKeypoints = 44;
constexpr uint32_t kObsHorizon = 48, kActionHorizon = 52, kActionExecute = 56, kStateDim = 60;
constexpr uint32_t kActionDim = 64, kStages = 68, kStageWidths = 72 /* [4] */, kBlocksPerStage = 88;
constexpr uint32_t kDModel = 92, kHeads = 96, kFfnDim = 100, kEncoderLayers = 104, kDecoderLayers = 108;
constexpr uint32_t kUnetLevels = 112, kDownDims = 116 /* [4] */, kKernelSize = 132, kGroups = 136;
constexpr uint32_t kStepEmbedDim = 140, kDdimSteps = 144, kTrainSteps = 148, kDdimTimesteps = 152 /* [16] */;
constexpr uint32_t kSeedStream = 216;   // Philox stream of the initial DDIM noise (see spec)
constexpr uint32_t kSpatialKeypoints = 220;  // dp family: spatial-softmax channels (0 otherwise; v2)
constexpr uint32_t kUnetS16 = 224;  // v4: 1 = every U-Net activation is int16 (unet_wide all 0), 0 = int8 + unet_wide
constexpr uint32_t kTaskName = 256;     // char[32]
constexpr uint32_t kCameraNames = 288;  // char[4][16]
constexpr uint32_t kIntrinsics = 352;   // int32[4][4]: fx, fy, cx, cy in Q16 pixels
constexpr uint32_t kKeypointNames = 416;  // char[4 cameras][4 keypoints][16]
constexpr uint32_t kKeypointDynamic = 672;  // uint8[4][4], 1 = dynamic (tracked), 0 = static
constexpr uint32_t kUnetWide = 896;  // uint8[128]: 1 = U-Net activation tensor t is int16 (unet::wide_*)
}  // namespace off

// Section table entry (16 bytes, at kHeaderBytes + 16 i): id, dtype, offset, bytes (uint32 each).
constexpr uint32_t kSectionEntryBytes = 16;

// ---- the model dimensions (parsed header) ----------------------------------------------------
struct Dims {
  int32_t variant, cameras, image_width, image_height, keypoints;
  int32_t obs_horizon, action_horizon, action_execute, state_dim, action_dim;
  int32_t stages, stage_widths[kMaxStages], blocks_per_stage;
  int32_t d_model, heads, ffn_dim, encoder_layers, decoder_layers;
  int32_t unet_levels, down_dims[kMaxUnetLevels], kernel_size, groups, step_embed_dim;
  int32_t ddim_steps, train_steps, ddim_timesteps[kMaxDdimSteps];
  // Per U-Net activation tensor t: 1 = int16 (symmetric, zero point 0), 0 = int8. Tensor 2i is
  // the output of norm chain i's GroupNorm, 2i + 1 that of its Mish (unet::norm_chain_layer).
  uint8_t unet_wide[kMaxWideTensors];
  int32_t spatial_keypoints;  // dp family only (0 for the keypoint variants)
  // 1: the whole U-Net computes on int16 activations (symmetric, zero point 0; int8 weights,
  // int64 conv bias), model-format.md §3.4 "int16 U-Net"; unet_wide is then all 0.
  int32_t unet_s16;
  // derived
  int32_t feature_rows() const { return image_height / (4 << (stages - 1)); }
  int32_t feature_cols() const { return image_width / (4 << (stages - 1)); }
  int32_t tokens() const { return feature_rows() * feature_cols(); }
  int32_t z_width() const { return variant == kVariantCoord ? 2 : d_model; }
  // Conditioning vectors per camera: one per keypoint, or one global feature (dp family).
  int32_t cond_vectors() const { return is_global_family(variant) ? 1 : keypoints; }
  int32_t cond_step_width() const { return cameras * cond_vectors() * z_width() + state_dim; }
  int32_t cond_dim() const { return obs_horizon * cond_step_width(); }  // Dg (global cond)
  int32_t res_blocks() const { return 2 * unet_levels + 2 + 2 * (unet_levels - 1); }
};

inline Dims read_dims(const uint8_t* h) {
  Dims d;
  auto g = [h](uint32_t o) { return le::read_i32(h + o); };
  d.variant = g(off::kVariant); d.cameras = g(off::kCameras); d.image_width = g(off::kImageWidth);
  d.image_height = g(off::kImageHeight); d.keypoints = g(off::kKeypoints); d.obs_horizon = g(off::kObsHorizon);
  d.action_horizon = g(off::kActionHorizon); d.action_execute = g(off::kActionExecute);
  d.state_dim = g(off::kStateDim); d.action_dim = g(off::kActionDim); d.stages = g(off::kStages);
  for (int i = 0; i < kMaxStages; ++i) d.stage_widths[i] = g(off::kStageWidths + 4 * i);
  d.blocks_per_stage = g(off::kBlocksPerStage); d.d_model = g(off::kDModel); d.heads = g(off::kHeads);
  d.ffn_dim = g(off::kFfnDim); d.encoder_layers = g(off::kEncoderLayers); d.decoder_layers = g(off::kDecoderLayers);
  d.unet_levels = g(off::kUnetLevels);
  for (int i = 0; i < kMaxUnetLevels; ++i) d.down_dims[i] = g(off::kDownDims + 4 * i);
  d.kernel_size = g(off::kKernelSize); d.groups = g(off::kGroups); d.step_embed_dim = g(off::kStepEmbedDim);
  d.ddim_steps = g(off::kDdimSteps); d.train_steps = g(off::kTrainSteps);
  for (int i = 0; i < kMaxDdimSteps; ++i) d.ddim_timesteps[i] = g(off::kDdimTimesteps + 4 * i);
  for (int i = 0; i < kMaxWideTensors; ++i) d.unet_wide[i] = h[off::kUnetWide + i];
  d.spatial_keypoints = g(off::kSpatialKeypoints);
  d.unet_s16 = g(off::kUnetS16);
  return d;
}

inline void write_dims(const Dims& d, uint8_t* h) {
  auto s = [h](uint32_t o, int32_t v) { le::write_i32(h + o, v); };
  s(off::kVariant, d.variant); s(off::kCameras, d.cameras); s(off::kImageWidth, d.image_width);
  s(off::kImageHeight, d.image_height); s(off::kKeypoints, d.keypoints); s(off::kObsHorizon, d.obs_horizon);
  s(off::kActionHorizon, d.action_horizon); s(off::kActionExecute, d.action_execute);
  s(off::kStateDim, d.state_dim); s(off::kActionDim, d.action_dim); s(off::kStages, d.stages);
  for (int i = 0; i < kMaxStages; ++i) s(off::kStageWidths + 4 * i, d.stage_widths[i]);
  s(off::kBlocksPerStage, d.blocks_per_stage); s(off::kDModel, d.d_model); s(off::kHeads, d.heads);
  s(off::kFfnDim, d.ffn_dim); s(off::kEncoderLayers, d.encoder_layers); s(off::kDecoderLayers, d.decoder_layers);
  s(off::kUnetLevels, d.unet_levels);
  for (int i = 0; i < kMaxUnetLevels; ++i) s(off::kDownDims + 4 * i, d.down_dims[i]);
  s(off::kKernelSize, d.kernel_size); s(off::kGroups, d.groups); s(off::kStepEmbedDim, d.step_embed_dim);
  s(off::kDdimSteps, d.ddim_steps); s(off::kTrainSteps, d.train_steps);
  for (int i = 0; i < kMaxDdimSteps; ++i) s(off::kDdimTimesteps + 4 * i, d.ddim_timesteps[i]);
  for (int i = 0; i < kMaxWideTensors; ++i) h[off::kUnetWide + i] = d.unet_wide[i];
  s(off::kSpatialKeypoints, d.spatial_keypoints);
  s(off::kUnetS16, d.unet_s16);
}

// Structural validity of the dimensions (the loader's check before anything else); true = ok.
inline bool dims_valid(const Dims& d) {
  if (d.variant < 0 || d.variant > kVariantMopPoint) return false;
  const bool global = is_global_family(d.variant);
  if (d.cameras < 1 || d.cameras > kMaxCameras || d.keypoints < 1 || d.keypoints > kMaxKeypoints) return false;
  if (d.stages < 1 || d.stages > kMaxStages || d.blocks_per_stage < 1 || d.blocks_per_stage > kMaxBlocksPerStage)
    return false;
  const int32_t stride = 4 << (d.stages - 1);
  if (d.image_width < stride || d.image_height < stride || d.image_width > 1024 || d.image_height > 1024) return false;
  if (d.image_width % stride || d.image_height % stride) return false;
  for (int i = 0; i < d.stages; ++i)
    if (d.stage_widths[i] < 1 || d.stage_widths[i] > 512) return false;
  if (d.d_model < 2 || d.d_model > 512) return false;
  if (global) {  // no transformer: its sizes are 0; the spatial softmax has 1..64 channels
    if (d.heads != 0 || d.ffn_dim != 0 || d.encoder_layers != 0 || d.decoder_layers != 0) return false;
    if (d.spatial_keypoints < 1 || d.spatial_keypoints > kMaxSpatialKeypoints) return false;
  } else {
    if (d.heads < 1 || d.d_model % d.heads || d.ffn_dim < 1 || d.ffn_dim > 2048) return false;
    if (d.encoder_layers < 0 || d.encoder_layers > kMaxAttnLayers || d.decoder_layers < 1 ||
        d.decoder_layers > kMaxAttnLayers)
      return false;
    if (d.spatial_keypoints != 0) return false;
  }
  if (d.obs_horizon < 1 || d.obs_horizon > 4 || d.state_dim < 1 || d.state_dim > 32 || d.action_dim < 1 ||
      d.action_dim > 32)
    return false;
  if (d.unet_levels < 2 || d.unet_levels > kMaxUnetLevels || d.kernel_size < 1 || d.kernel_size % 2 == 0 ||
      d.kernel_size > 9 || d.groups < 1 || d.step_embed_dim < 1)
    return false;
  for (int i = 0; i < d.unet_levels; ++i)
    if (d.down_dims[i] < 1 || d.down_dims[i] > 512 || d.down_dims[i] % d.groups) return false;
  if (d.action_horizon < 1 || d.action_horizon > 256 || d.action_horizon % (1 << (d.unet_levels - 1))) return false;
  if (d.action_execute < 1 || d.action_execute > d.action_horizon) return false;
  if (d.ddim_steps < 1 || d.ddim_steps > kMaxDdimSteps || d.train_steps < d.ddim_steps || d.train_steps > 10000)
    return false;
  for (int i = 0; i < d.ddim_steps; ++i)
    if (d.ddim_timesteps[i] < 0 || d.ddim_timesteps[i] >= d.train_steps) return false;
  if (d.cond_dim() > 2048) return false;
  if (d.action_dim == d.down_dims[0]) return false;  // the first block's residual must be a conv (int16 input)
  // int8/int16 flags: 0 or 1 for the model's tensors, 0 beyond them; all 0 in an int16 U-Net.
  if (d.unet_s16 != 0 && d.unet_s16 != 1) return false;
  const int32_t wide_tensors = d.unet_s16 ? 0 : 2 * (2 * d.res_blocks() + 1);
  for (int i = 0; i < kMaxWideTensors; ++i)
    if (d.unet_wide[i] > (i < wide_tensors ? 1 : 0)) return false;
  return true;
}

// ---- section ids ---------------------------------------------------------------------------
// id = (component << 16) | (layer << 4) | role. Components: 1 + c = encoder of camera c,
// kUnet = the denoiser, kGlobal = everything else. Layer numbers within a component are given
// by the functions below (docs/model-format.md §4 lists them with their semantics).
enum Role : uint32_t {
  kParams = 0,   // int32 parameter record (layout per layer kind, spec §5)
  kWeights = 1,  // int8 weights (int32 for the override pseudoinverse)
  kBias = 2,     // int32 bias (int64 for int16-input convolutions)
  kMult = 3,     // int32 requantization multipliers
  kShift = 4,    // int32 requantization shifts
  kTable = 5,    // look-up table / per-step table
  kGamma = 6,    // int16 norm gamma
  kConst = 7,    // constant activation (int8) or normalizer vectors
  kExtra = 8,    // second vector where a layer needs one (normalizer)
  kExtra2 = 9,
  kExtra3 = 10,
};
constexpr uint32_t kUnet = 0xA, kGlobal = 0xB;
constexpr uint32_t section_id(uint32_t component, uint32_t layer, uint32_t role) {
  return (component << 16) | (layer << 4) | role;
}

// Encoder layer numbers (component 1 + camera).
namespace enc {
constexpr uint32_t kStem = 1;
constexpr uint32_t block_base(uint32_t b) { return 2 + 4 * b; }  // + 0 conv1, 1 conv2, 2 downsample, 3 add
constexpr uint32_t kBlockConv1 = 0, kBlockConv2 = 1, kBlockDown = 2, kBlockAdd = 3;
inline uint32_t after_backbone(const Dims& d) { return block_base(uint32_t(d.stages * d.blocks_per_stage)); }
// after_backbone + ... (dp family: the GlobalEnc layers below instead)
constexpr uint32_t kInputProj = 0, kPos = 1, kMemoryPos = 2, kQueryPos = 3, kDecoderNorm = 4, kHead = 5,
                   kOverride = 6, kFeatureMish = 7;
// dp family, after_backbone + ...: pool 1x1 conv (Cb -> Nk), spatial softmax (exp table + expectation
// record {mult, shift, out_zp}), linear (2 Nk -> E) = the global feature g, Mish table g -> cond.
constexpr uint32_t kPoolConv = 0, kSpatialSoftmax = 1, kGlobalLinear = 2, kGlobalMish = 3;
inline uint32_t encoder_layer_base(const Dims& d, uint32_t l) { return after_backbone(d) + 8 + 16 * l; }
inline uint32_t decoder_layer_base(const Dims& d, uint32_t l) {
  return after_backbone(d) + 8 + 16 * uint32_t(d.encoder_layers) + 32 * l;
}
// Attention sub-layer offsets (from a layer base or, for the decoder's cross-attention, base + 10).
constexpr uint32_t kAttnQ = 1, kAttnK = 2, kAttnV = 3, kAttnScores = 4, kAttnSoftmax = 5, kAttnPV = 6, kAttnOut = 7;
// Encoder layer: 0 add(src,pos), 1..7 self-attn, 8 add res, 9 norm1, 10 linear1, 11 linear2, 12 add, 13 norm2.
// Decoder layer: 0 add(tgt,qpos), 1..7 self-attn, 8 add res, 9 norm1, 10 add(n1,qpos), 11..17 cross-attn
//                (k from memory_pos, v from memory), 18 add res, 19 norm2, 20 linear1, 21 linear2, 22 add, 23 norm3.
}  // namespace enc

// U-Net layer numbers (component kUnet).
namespace unet {
constexpr uint32_t res_base(uint32_t r) { return 16 * r; }
// + 0 block0 conv, 1 block0 norm, 2 block0 mish, 3 film (cond linear + step table), 4 block1 conv,
//   5 block1 norm, 6 block1 mish, 7 residual conv (only when in != out), 8 add
constexpr uint32_t kB0Conv = 0, kB0Norm = 1, kB0Mish = 2, kFilm = 3, kB1Conv = 4, kB1Norm = 5, kB1Mish = 6,
                   kResConv = 7, kResAdd = 8;
inline uint32_t tail_base(const Dims& d) { return res_base(uint32_t(d.res_blocks())); }
// tail_base + i: downsample i (i < levels-1); + 8 + j upsample j; + 16 + j concat j;
// + 24 final block conv, 25 final norm, 26 final mish, 27 final 1x1 conv (eps).
constexpr uint32_t kDown = 0, kUp = 8, kConcat = 16, kFinalConv = 24, kFinalNorm = 25, kFinalMish = 26, kEpsConv = 27;
// Residual block r: input / output channels (graph order: down 2 per level, mid 2, up 2 per up level).
inline void res_channels(const Dims& d, int32_t r, int32_t* in, int32_t* out, int32_t* len) {
  const int32_t L = d.unet_levels, Ta = d.action_horizon;
  if (r < 2 * L) {
    const int32_t lvl = r / 2;
    *out = d.down_dims[lvl];
    *in = (r % 2 == 0) ? (lvl == 0 ? d.action_dim : d.down_dims[lvl - 1]) : d.down_dims[lvl];
    *len = Ta >> lvl;
  } else if (r < 2 * L + 2) {
    *in = *out = d.down_dims[L - 1];
    *len = Ta >> (L - 1);
  } else {
    const int32_t j = (r - 2 * L - 2) / 2;
    const int32_t dd = d.down_dims[L - 1 - j], dn = d.down_dims[L - 2 - j];
    *out = dn;
    *in = ((r - 2 * L - 2) % 2 == 0) ? 2 * dd : dn;
    *len = Ta >> (L - 1 - j);
  }
}
// Norm chains (conv -> GroupNorm -> Mish): chain 2r = block0 of residual block r, 2r + 1 = its
// block1, 2 R = the final block. Their GroupNorm and Mish outputs are the tensors with an int8 /
// int16 choice (Dims::unet_wide): everything between a conv's accumulator and the next conv's
// input that is not itself a conv input. Consumers: block0 -> FiLM, block1 -> the residual add
// (in1), final -> the eps conv.
inline int32_t norm_chains(const Dims& d) { return 2 * d.res_blocks() + 1; }
inline uint32_t norm_chain_layer(const Dims& d, int32_t i) {  // layer number of chain i's GroupNorm
  if (i == 2 * d.res_blocks()) return tail_base(d) + kFinalNorm;
  return res_base(uint32_t(i / 2)) + (i % 2 == 0 ? kB0Norm : kB1Norm);
}
inline bool norm_wide(const Dims& d, int32_t chain) { return d.unet_wide[2 * chain] != 0; }
inline bool mish_wide(const Dims& d, int32_t chain) { return d.unet_wide[2 * chain + 1] != 0; }
// (In an int16 U-Net, Dims::unet_s16, every tensor is int16 and these flags are 0.)
}  // namespace unet

// Global layer numbers (component kGlobal).
namespace glob {
constexpr uint32_t kDdim = 0;        // kTable int64 [steps][4] Q32 coefficients
constexpr uint32_t kNormalizer = 1;  // kConst/kExtra/kExtra2/kExtra3: state mid, state inv-half, action mid, action half
constexpr uint32_t kStateCond = 2;   // kParams {M, s, zp}, kTable int8[256] (state int8 -> Mish)
constexpr uint32_t kMishCond = 3;    // kParams {zp_mg, 0}
constexpr uint32_t kCoordCond = 4;   // coord variant only: kParams {M, s, zp}, kTable int8[256]
}  // namespace glob

// Parameter record lengths (int32 elements) per layer kind.
constexpr uint32_t kConvParams = 4;     // in_zp, out_zp, act_min, act_max
constexpr uint32_t kAddParams = 12;     // zp1, m1, s1, zp2, m2, s2, left_shift, m_out, s_out, zp_out, act_min, act_max
constexpr uint32_t kNormParams = 6;     // in_zp, eps_n2 low 32, eps_n2 high 32, out_zp, act_min, act_max
constexpr uint32_t kScoresParams = 5;   // zp_q, zp_k, mult, shift, out_zp
constexpr uint32_t kPVParams = 4;       // zp_v, mult, shift, out_zp
constexpr uint32_t kFilmParams = 4;     // h_zp, mult, shift, out_zp
constexpr uint32_t kConcatParams = 8;   // zp_a, m_a, s_a, zp_b, m_b, s_b, zp_out, 0
constexpr uint32_t kHeadParams = 1;     // in_zp
constexpr uint32_t kOverrideParams = 1; // out_zp (= the features' zero point)
constexpr uint32_t kConvertParams = 3;  // mult, shift, out_zp
constexpr uint32_t kExpectParams = 3;   // spatial-softmax expectation: mult, shift, out_zp

// Calls f(id, dtype, count) for every section of a model with dimensions d, in ascending id
// order. A blob holds exactly these sections (no more, no fewer), each with exactly `count`
// elements of `dtype`.
template <typename Fn>
void for_each_section(const Dims& d, Fn&& f) {
  auto conv = [&](uint32_t comp, uint32_t layer, int32_t out_c, int32_t weights, bool bias64) {
    f(section_id(comp, layer, kParams), kI32, kConvParams);
    f(section_id(comp, layer, kWeights), kI8, uint32_t(weights));
    f(section_id(comp, layer, kBias), bias64 ? kI64 : kI32, uint32_t(out_c));
    f(section_id(comp, layer, kMult), kI32, uint32_t(out_c));
    f(section_id(comp, layer, kShift), kI32, uint32_t(out_c));
  };
  auto add = [&](uint32_t comp, uint32_t layer) { f(section_id(comp, layer, kParams), kI32, kAddParams); };
  auto norm = [&](uint32_t comp, uint32_t layer, int32_t c) {
    f(section_id(comp, layer, kParams), kI32, kNormParams);
    f(section_id(comp, layer, kBias), kI32, uint32_t(c));
    f(section_id(comp, layer, kMult), kI32, uint32_t(c));
    f(section_id(comp, layer, kShift), kI32, uint32_t(c));
    f(section_id(comp, layer, kGamma), kI16, uint32_t(c));
  };
  auto lut8 = [&](uint32_t comp, uint32_t layer) { f(section_id(comp, layer, kTable), kI8, 256u); };
  // Mish of U-Net norm chain i: int8 in/out 256 x int8; int8 in, int16 out 256 x int16; int16 in:
  // 513 x int16 (interpolated, docs/fixed-point.md), entries in the output type's range.
  auto mish = [&](uint32_t layer, int32_t chain) {
    if (d.unet_s16 || unet::norm_wide(d, chain)) f(section_id(kUnet, layer, kTable), kI16, 513u);
    else if (unet::mish_wide(d, chain)) f(section_id(kUnet, layer, kTable), kI16, 256u);
    else lut8(kUnet, layer);
  };
  const int32_t E = d.d_model, F = d.ffn_dim, L = d.tokens(), K = d.keypoints;
  auto attention = [&](uint32_t comp, uint32_t base) {
    conv(comp, base + enc::kAttnQ, E, E * E, false);
    conv(comp, base + enc::kAttnK, E, E * E, false);
    conv(comp, base + enc::kAttnV, E, E * E, false);
    f(section_id(comp, base + enc::kAttnScores, kParams), kI32, kScoresParams);
    f(section_id(comp, base + enc::kAttnSoftmax, kTable), kU16, 256u);
    f(section_id(comp, base + enc::kAttnPV, kParams), kI32, kPVParams);
    conv(comp, base + enc::kAttnOut, E, E * E, false);
  };
  // Encoders.
  for (int32_t c = 0; c < d.cameras; ++c) {
    const uint32_t comp = uint32_t(1 + c);
    conv(comp, enc::kStem, d.stage_widths[0], d.stage_widths[0] * 7 * 7 * 3, false);
    int32_t in = d.stage_widths[0];
    for (int32_t s = 0; s < d.stages; ++s)
      for (int32_t b = 0; b < d.blocks_per_stage; ++b) {
        const int32_t out = d.stage_widths[s];
        const bool down = (s > 0 && b == 0) || in != out;
        const uint32_t base = enc::block_base(uint32_t(s * d.blocks_per_stage + b));
        conv(comp, base + enc::kBlockConv1, out, out * 9 * in, false);
        conv(comp, base + enc::kBlockConv2, out, out * 9 * out, false);
        if (down) conv(comp, base + enc::kBlockDown, out, out * in, false);
        add(comp, base + enc::kBlockAdd);
        in = out;
      }
    const uint32_t ab = enc::after_backbone(d);
    if (is_global_family(d.variant)) {
      const int32_t nk = d.spatial_keypoints;
      conv(comp, ab + enc::kPoolConv, nk, nk * in, false);
      f(section_id(comp, ab + enc::kSpatialSoftmax, kParams), kI32, kExpectParams);
      f(section_id(comp, ab + enc::kSpatialSoftmax, kTable), kU16, 256u);
      conv(comp, ab + enc::kGlobalLinear, E, E * 2 * nk, false);
      lut8(comp, ab + enc::kGlobalMish);
      continue;
    }
    conv(comp, ab + enc::kInputProj, E, E * in, false);
    f(section_id(comp, ab + enc::kPos, kConst), kI8, uint32_t(L * E));
    add(comp, ab + enc::kMemoryPos);
    f(section_id(comp, ab + enc::kQueryPos, kConst), kI8, uint32_t(K * E));
    norm(comp, ab + enc::kDecoderNorm, E);
    f(section_id(comp, ab + enc::kHead, kParams), kI32, kHeadParams);
    f(section_id(comp, ab + enc::kHead, kWeights), kI8, uint32_t(2 * E));
    f(section_id(comp, ab + enc::kHead, kBias), kI32, 2u);
    f(section_id(comp, ab + enc::kHead, kMult), kI32, 2u);
    f(section_id(comp, ab + enc::kHead, kShift), kI32, 2u);
    f(section_id(comp, ab + enc::kOverride, kParams), kI32, kOverrideParams);
    f(section_id(comp, ab + enc::kOverride, kWeights), kI32, uint32_t(E * 2));
    f(section_id(comp, ab + enc::kOverride, kBias), kI32, 2u);
    if (d.variant != kVariantCoord) lut8(comp, ab + enc::kFeatureMish);
    for (int32_t l = 0; l < d.encoder_layers; ++l) {
      const uint32_t b = enc::encoder_layer_base(d, uint32_t(l));
      add(comp, b + 0);
      attention(comp, b);
      add(comp, b + 8);
      norm(comp, b + 9, E);
      conv(comp, b + 10, F, F * E, false);
      conv(comp, b + 11, E, E * F, false);
      add(comp, b + 12);
      norm(comp, b + 13, E);
    }
    for (int32_t l = 0; l < d.decoder_layers; ++l) {
      const uint32_t b = enc::decoder_layer_base(d, uint32_t(l));
      add(comp, b + 0);
      attention(comp, b);
      add(comp, b + 8);
      norm(comp, b + 9, E);
      add(comp, b + 10);
      attention(comp, b + 10);
      add(comp, b + 18);
      norm(comp, b + 19, E);
      conv(comp, b + 20, F, F * E, false);
      conv(comp, b + 21, E, E * F, false);
      add(comp, b + 22);
      norm(comp, b + 23, E);
    }
  }
  // U-Net.
  const int32_t R = d.res_blocks(), Dg = d.cond_dim(), k = d.kernel_size;
  for (int32_t r = 0; r < R; ++r) {
    int32_t in, out, len;
    unet::res_channels(d, r, &in, &out, &len);
    const uint32_t b = unet::res_base(uint32_t(r));
    const bool s16_in = (r == 0) || d.unet_s16;  // the first block reads the int16 sample x_t
    conv(kUnet, b + unet::kB0Conv, out, out * k * in, s16_in);
    norm(kUnet, b + unet::kB0Norm, out);
    mish(b + unet::kB0Mish, 2 * r);
    f(section_id(kUnet, b + unet::kFilm, kParams), kI32, kFilmParams);
    f(section_id(kUnet, b + unet::kFilm, kWeights), kI8, uint32_t(2 * out * Dg));
    f(section_id(kUnet, b + unet::kFilm, kMult), kI32, uint32_t(2 * out));
    f(section_id(kUnet, b + unet::kFilm, kShift), kI32, uint32_t(2 * out));
    f(section_id(kUnet, b + unet::kFilm, kTable), kI32, uint32_t(d.ddim_steps * 2 * out));
    conv(kUnet, b + unet::kB1Conv, out, out * k * out, d.unet_s16 != 0);
    norm(kUnet, b + unet::kB1Norm, out);
    mish(b + unet::kB1Mish, 2 * r + 1);
    if (in != out) conv(kUnet, b + unet::kResConv, out, out * in, s16_in);
    add(kUnet, b + unet::kResAdd);
  }
  const uint32_t t = unet::tail_base(d);
  for (int32_t i = 0; i + 1 < d.unet_levels; ++i)
    conv(kUnet, t + unet::kDown + uint32_t(i), d.down_dims[i], d.down_dims[i] * 3 * d.down_dims[i], d.unet_s16 != 0);
  for (int32_t j = 0; j + 1 < d.unet_levels; ++j) {
    const int32_t dn = d.down_dims[d.unet_levels - 2 - j];
    conv(kUnet, t + unet::kUp + uint32_t(j), dn, dn * 4 * dn, d.unet_s16 != 0);
  }
  for (int32_t j = 0; j + 1 < d.unet_levels; ++j)
    f(section_id(kUnet, t + unet::kConcat + uint32_t(j), kParams), kI32, kConcatParams);
  const int32_t d0 = d.down_dims[0];
  conv(kUnet, t + unet::kFinalConv, d0, d0 * k * d0, d.unet_s16 != 0);
  norm(kUnet, t + unet::kFinalNorm, d0);
  mish(t + unet::kFinalMish, 2 * R);
  // An int16 final Mish makes the eps conv an int16-input conv (int64 bias).
  conv(kUnet, t + unet::kEpsConv, d.action_dim, d.action_dim * d0, d.unet_s16 || unet::mish_wide(d, 2 * R));
  // Globals.
  f(section_id(kGlobal, glob::kDdim, kTable), kI64, uint32_t(kDdimCoeffs * d.ddim_steps));
  f(section_id(kGlobal, glob::kNormalizer, kConst), kI32, uint32_t(d.state_dim));
  f(section_id(kGlobal, glob::kNormalizer, kExtra), kI32, uint32_t(d.state_dim));
  f(section_id(kGlobal, glob::kNormalizer, kExtra2), kI32, uint32_t(d.action_dim));
  f(section_id(kGlobal, glob::kNormalizer, kExtra3), kI32, uint32_t(d.action_dim));
  f(section_id(kGlobal, glob::kStateCond, kParams), kI32, kConvertParams);
  f(section_id(kGlobal, glob::kStateCond, kTable), kI8, 256u);
  f(section_id(kGlobal, glob::kMishCond, kParams), kI32, 2u);
  if (d.variant == kVariantCoord) {
    f(section_id(kGlobal, glob::kCoordCond, kParams), kI32, kConvertParams);
    f(section_id(kGlobal, glob::kCoordCond, kTable), kI8, 256u);
  }
}

// Arena bytes a model needs (written into the header by the exporter; the target refuses a
// smaller arena). A generous plan, each term rounded up to 16 (docs/model-format.md §7):
//   encoder:     stem output + 3 x the largest post-pool activation (int8)
//   transformer: 10 L E + L F + 3 L^2 (int8 tokens, FFN hidden, one head's scores + Q15 probs)
//   features:    obs_horizon x cameras x keypoints x (E + 8) (cached encodings of To frames)
//   U-Net:       3 x 2 Ta Da (x, eps, x0 int16) + sum_l (Ta >> l) d_l (skips) + 6 x max(len x 2 ch)
//                (skips and the 6 work buffers x 2 in an int16 U-Net, unet_s16)
//                + 4 x sum_r 2 out_r (FiLM accumulators int32) + 4 x max(len x ch) (conv-transpose
//                scratch int32) + 4 x Dg (cond)
// The encoder and the U-Net phases do not overlap in time, but the sum is reserved (simplicity).
inline uint32_t round16(uint32_t x) { return (x + 15u) & ~15u; }
inline uint32_t arena_bytes(const Dims& d) {
  const uint32_t H = uint32_t(d.image_height), W = uint32_t(d.image_width);
  const uint32_t stem = round16((H / 2) * (W / 2) * uint32_t(d.stage_widths[0]));
  uint32_t largest = 0;
  for (int32_t s = 0; s < d.stages; ++s) {
    const uint32_t a = (H >> (2 + s)) * (W >> (2 + s)) * uint32_t(d.stage_widths[s]);
    if (a > largest) largest = a;
  }
  const uint32_t L = uint32_t(d.tokens()), E = uint32_t(d.d_model), F = uint32_t(d.ffn_dim);
  uint32_t total = stem + 3 * round16(largest);
  total += round16(10 * L * E) + round16(L * F) + round16(3 * L * L);
  total += round16(uint32_t(d.obs_horizon * d.cameras * d.keypoints) * (E + 8));
  const uint32_t Ta = uint32_t(d.action_horizon), Da = uint32_t(d.action_dim);
  total += 3 * round16(2 * Ta * Da);
  uint32_t skips = 0, widest = 0, film = 0;
  for (int32_t l = 0; l < d.unet_levels; ++l) {
    skips += (Ta >> l) * uint32_t(d.down_dims[l]);
    const uint32_t w = (Ta >> l) * 2u * uint32_t(d.down_dims[l]);
    if (w > widest) widest = w;
  }
  for (int32_t r = 0; r < d.res_blocks(); ++r) {
    int32_t in, out, len;
    unet::res_channels(d, r, &in, &out, &len);
    film += 2u * uint32_t(out);
  }
  const uint32_t act = d.unet_s16 ? 2u : 1u;  // bytes per U-Net activation
  total += round16(act * skips) + 6 * round16(act * widest) + round16(4 * film) + round16(4 * widest) +
           round16(4 * uint32_t(d.cond_dim()));
  return total;
}

// Noise: the initial DDIM sample x_T [Ta][Da] (Q12) is gaussian_fill_q12(x, Ta * Da, seed,
// kNoiseStream, 0) with the caller's 64-bit seed; DDIM step k (0 = first) with a noise coefficient
// S_k != 0 draws its z [Ta][Da] as gaussian_fill_q12(z, Ta * Da, seed, kNoiseStream, (k + 1) Ta Da),
// i.e. the same stream continued.
constexpr uint32_t kNoiseStream = 0x44444D31u;  // "1MDD"

}  // namespace fmt
}  // namespace dpga

#endif  // DPGA_SHARED_MODEL_FORMAT_H
