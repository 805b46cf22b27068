#include "quant/model_blob.h"

#include <cctype>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <iterator>
#include <sstream>

#include "dpga_shared/crc32.h"
#include "dpga_shared/little_endian.h"
#include "util/atomic_file.h"

namespace dpga::quant {

namespace {

bool fits(uint32_t dtype, int64_t v) {
  switch (dtype) {
    case fmt::kI8: return v >= -128 && v <= 127;
    case fmt::kU8: return v >= 0 && v <= 255;
    case fmt::kI16: return v >= -32768 && v <= 32767;
    case fmt::kU16: return v >= 0 && v <= 65535;
    case fmt::kI32: return v >= INT32_MIN && v <= INT32_MAX;
    case fmt::kI64: return true;
  }
  return false;
}

void put(uint8_t* p, uint32_t dtype, int64_t v) {
  switch (dtype) {
    case fmt::kI8: case fmt::kU8: p[0] = static_cast<uint8_t>(v); break;
    case fmt::kI16: case fmt::kU16: le::write_u16(p, static_cast<uint16_t>(v)); break;
    case fmt::kI32: le::write_u32(p, static_cast<uint32_t>(v)); break;
    default: le::write_u64(p, static_cast<uint64_t>(v)); break;
  }
}

int64_t get(const uint8_t* p, uint32_t dtype) {
  switch (dtype) {
    case fmt::kI8: return static_cast<int8_t>(p[0]);
    case fmt::kU8: return p[0];
    case fmt::kI16: return le::read_i16(p);
    case fmt::kU16: return le::read_u16(p);
    case fmt::kI32: return le::read_i32(p);
    default: return le::read_i64(p);
  }
}

void put_name(uint8_t* p, const std::string& s, size_t cap, const char* what) {
  require(s.size() < cap, std::string("model blob: ") + what + " '" + s + "' longer than " +
                              std::to_string(cap - 1) + " bytes");
  std::memcpy(p, s.data(), s.size());
}

std::string get_name(const uint8_t* p, size_t cap) {
  size_t n = 0;
  while (n < cap && p[n]) ++n;
  return std::string(reinterpret_cast<const char*>(p), n);
}

[[noreturn]] void fail(BlobErrorKind k, const std::string& what) { throw BlobError(k, "model blob: " + what); }

bool mult_ok(int64_t m) { return m == 0 || (m >= (int64_t{1} << 30) && m <= INT32_MAX); }

// The parameter-range checks of docs/model-format.md §1 (so no malformed value reaches the
// arithmetic): multipliers in {0} or [2^30, 2^31), shifts in [-31, 30] ([-31, 14] where
// requantize64 reads them), clamps ordered, DDIM coefficients below 2^46, ADD left shift <= 24.
void validate_parameters(const QuantizedModel& m) {
  auto bad = [](uint32_t id, const char* what) { fail(BlobErrorKind::kMalformed, "section " + section_name(id) + ": " + what); };
  auto ms = [&](uint32_t id, int64_t mult, int64_t shift, int max_shift) {
    if (!mult_ok(mult)) bad(id, "multiplier out of range");
    if (shift < -31 || shift > max_shift) bad(id, "shift out of range");
  };
  for (const auto& [id, sec] : m.sections) {
    const uint32_t layer_id = id & ~0xFu, role = id & 0xF;
    const auto& v = sec.values;
    auto has = [&](uint32_t r) { return m.sections.count(layer_id | r) != 0; };
    const bool s16_conv = has(fmt::kBias) && m.sections.at(layer_id | fmt::kBias).dtype == fmt::kI64;
    if (role == fmt::kMult)
      for (int64_t x : v)
        if (!mult_ok(x)) bad(id, "multiplier out of range");
    if (role == fmt::kShift)
      for (int64_t x : v)
        if (x < -31 || x > (s16_conv ? 14 : 30)) bad(id, "shift out of range");
    if (role == fmt::kTable && sec.dtype == fmt::kI64)  // DDIM coefficients
      for (int64_t x : v)
        if (x <= -(int64_t{1} << 46) || x >= (int64_t{1} << 46)) bad(id, "DDIM coefficient out of range");
    if (role == fmt::kTable && sec.dtype == fmt::kU16 && v[0] != 32768)  // softmax: the max term is exactly 1
      bad(id, "softmax table must start with 32768");
    // Bounds that keep the int64 products of the override and the normalizer exact.
    const uint32_t comp = id >> 16, layer = (id >> 4) & 0xFFF;
    if (comp == fmt::kGlobal && layer == fmt::glob::kNormalizer)
      for (int64_t x : v)
        if (x < -(int64_t{1} << 30) || x > (int64_t{1} << 30) || (role == fmt::kExtra && (x < -(1 << 24) || x > (1 << 24))))
          bad(id, "normalizer value out of range");
    if (comp >= 1 && comp <= uint32_t(fmt::kMaxCameras) && role == fmt::kBias && sec.dtype == fmt::kI32 && v.size() == 2 &&
        !has(fmt::kMult))  // override b (Q16)
      for (int64_t x : v)
        if (x < -(1 << 24) || x > (1 << 24)) bad(id, "override offset out of range");
    if (role != fmt::kParams) continue;
    const bool s16_unet = m.dims.unet_s16 != 0 && comp == fmt::kUnet;  // every U-Net activation int16
    if (v.size() == fmt::kConvParams && has(fmt::kWeights) && !has(fmt::kTable)) {  // conv / linear
      const bool s16_out = v[2] < -128 || v[3] > 127;
      const int64_t lo = s16_out ? -32768 : -128, hi = s16_out ? 32767 : 127;
      if (v[2] > v[3] || v[2] < lo || v[3] > hi || v[1] < lo || v[1] > hi) bad(id, "bad output clamp");
      if (v[0] < -128 || v[0] > 127) bad(id, "bad input zero point");
    } else if (v.size() == fmt::kAddParams) {
      ms(id, v[1], v[2], 30);
      ms(id, v[4], v[5], 30);
      ms(id, v[7], v[8], 30);
      if (v[6] < 0 || v[6] > 24) bad(id, "bad left shift");
      const int64_t lo = s16_unet ? -32768 : -128, hi = s16_unet ? 32767 : 127;
      if (v[10] > v[11] || v[10] < lo || v[11] > hi) bad(id, "bad output clamp");
    } else if (v.size() == fmt::kNormParams && has(fmt::kGamma)) {
      bool s16_out = s16_unet;  // a U-Net GroupNorm chosen int16 (Dims::unet_wide, unet_s16)
      if (comp == fmt::kUnet && !s16_unet)
        for (int i = 0; i < fmt::unet::norm_chains(m.dims); ++i)
          if (fmt::unet::norm_chain_layer(m.dims, i) == layer) s16_out = fmt::unet::norm_wide(m.dims, i);
      const int64_t lo = s16_out ? -32768 : -128, hi = s16_out ? 32767 : 127;
      if (v[4] > v[5] || v[4] < lo || v[5] > hi) bad(id, "bad output clamp");
      if (s16_out && v[3] != 0) bad(id, "an int16 norm output has zero point 0");
      if (v[2] < 0 || v[2] >= (1 << 16)) bad(id, "epsilon out of range (0 <= eps_n2 < 2^48)");
    } else if (v.size() == fmt::kScoresParams) {
      ms(id, v[2], v[3], 30);
    } else if (v.size() == fmt::kPVParams && !has(fmt::kWeights)) {
      ms(id, v[1], v[2], 30);
    } else if (v.size() == fmt::kFilmParams && has(fmt::kTable)) {
      ms(id, v[1], v[2], 30);
    } else if (v.size() == fmt::kConcatParams) {
      ms(id, v[1], v[2], 30);
      ms(id, v[4], v[5], 30);
    } else if (v.size() == fmt::kConvertParams) {
      ms(id, v[0], v[1], 30);
    }
  }
}

}  // namespace

std::vector<uint8_t> serialize_blob(const QuantizedModel& m) {
  require(fmt::dims_valid(m.dims), "model blob: the model dimensions are invalid");
  struct Entry {
    uint32_t id, dtype, offset, bytes;
  };
  std::vector<Entry> table;
  fmt::for_each_section(m.dims, [&](uint32_t id, uint32_t dtype, uint32_t count) {
    auto it = m.sections.find(id);
    require(it != m.sections.end(), "model blob: section " + section_name(id) + " missing");
    require(it->second.dtype == dtype && it->second.values.size() == count,
            "model blob: section " + section_name(id) + " has the wrong type or size");
    table.push_back({id, dtype, 0, count * fmt::dtype_bytes(dtype)});
  });
  require(table.size() == m.sections.size(), "model blob: the model holds sections the format does not list");
  uint32_t pos = fmt::round16(fmt::kHeaderBytes + fmt::kSectionEntryBytes * static_cast<uint32_t>(table.size()));
  for (auto& e : table) {
    e.offset = pos;
    pos = fmt::round16(pos + e.bytes);
  }
  const uint32_t total = table.empty() ? pos : table.back().offset + table.back().bytes;
  std::vector<uint8_t> b(total, 0);
  uint8_t* h = b.data();
  le::write_u32(h + fmt::off::kMagic, fmt::kMagic);
  le::write_u32(h + fmt::off::kVersion, fmt::kVersion);
  le::write_u32(h + fmt::off::kBlobBytes, total);
  le::write_i32(h + fmt::off::kHeaderBytes, fmt::kHeaderBytes);
  le::write_i32(h + fmt::off::kSectionCount, static_cast<int32_t>(table.size()));
  le::write_u32(h + fmt::off::kArenaBytes, fmt::arena_bytes(m.dims));
  fmt::write_dims(m.dims, h);
  le::write_u32(h + fmt::off::kSeedStream, fmt::kNoiseStream);
  put_name(h + fmt::off::kTaskName, m.task, fmt::kTaskNameBytes, "task name");
  const int C = m.dims.cameras, K = m.dims.keypoints;
  for (int c = 0; c < C; ++c) {
    if (c < static_cast<int>(m.camera_names.size()))
      put_name(h + fmt::off::kCameraNames + 16 * c, m.camera_names[c], 16, "camera name");
    if (c < static_cast<int>(m.intrinsics_q16.size()))
      for (int i = 0; i < 4; ++i) le::write_i32(h + fmt::off::kIntrinsics + 16 * c + 4 * i, m.intrinsics_q16[c][i]);
    for (int k = 0; k < K; ++k) {
      const size_t ck = static_cast<size_t>(c) * K + k;
      if (ck < m.keypoint_names.size())
        put_name(h + fmt::off::kKeypointNames + 16 * (4 * c + k), m.keypoint_names[ck], 16, "keypoint name");
      if (ck < m.keypoint_dynamic.size()) h[fmt::off::kKeypointDynamic + 4 * c + k] = m.keypoint_dynamic[ck] ? 1 : 0;
    }
  }
  for (size_t i = 0; i < table.size(); ++i) {
    const Entry& e = table[i];
    uint8_t* t = h + fmt::kHeaderBytes + fmt::kSectionEntryBytes * i;
    le::write_u32(t, e.id);
    le::write_u32(t + 4, e.dtype);
    le::write_u32(t + 8, e.offset);
    le::write_u32(t + 12, e.bytes);
    const auto& vals = m.sections.at(e.id).values;
    const uint32_t w = fmt::dtype_bytes(e.dtype);
    for (size_t j = 0; j < vals.size(); ++j) {
      require(fits(e.dtype, vals[j]), "model blob: section " + section_name(e.id) + " element " + std::to_string(j) +
                                          " = " + std::to_string(vals[j]) + " does not fit its type");
      put(h + e.offset + w * j, e.dtype, vals[j]);
    }
  }
  le::write_u32(h + fmt::off::kCrc, crc32(h + fmt::kCrcStart, total - fmt::kCrcStart));
  return b;
}

QuantizedModel parse_blob(const uint8_t* data, size_t size) {
  if (size < 16) fail(BlobErrorKind::kTruncated, "shorter than 16 bytes");
  if (le::read_u32(data + fmt::off::kMagic) != fmt::kMagic) fail(BlobErrorKind::kBadMagic, "bad magic (not a .dpga model)");
  const uint32_t version = le::read_u32(data + fmt::off::kVersion);
  if (version < fmt::kMinVersion || version > fmt::kVersion)
    fail(BlobErrorKind::kBadVersion, "format version " + std::to_string(version) + ", this build reads " +
                                         std::to_string(fmt::kMinVersion) + " to " + std::to_string(fmt::kVersion));
  const uint32_t total = le::read_u32(data + fmt::off::kBlobBytes);
  if (size < total) fail(BlobErrorKind::kTruncated, "truncated: " + std::to_string(size) + " of " + std::to_string(total) + " bytes");
  if (total < fmt::kHeaderBytes) fail(BlobErrorKind::kTruncated, "shorter than its header");
  const uint32_t count = le::read_u32(data + fmt::off::kSectionCount);
  if (uint64_t(count) * fmt::kSectionEntryBytes + fmt::kHeaderBytes > total)
    fail(BlobErrorKind::kTruncated, "shorter than its section table");
  const uint32_t crc = crc32(data + fmt::kCrcStart, total - fmt::kCrcStart);
  if (crc != le::read_u32(data + fmt::off::kCrc)) fail(BlobErrorKind::kCrcMismatch, "CRC mismatch (corrupted)");
  if (le::read_u32(data + fmt::off::kHeaderBytes) != fmt::kHeaderBytes) fail(BlobErrorKind::kMalformed, "bad header size");
  QuantizedModel m;
  m.dims = fmt::read_dims(data);
  if (!fmt::dims_valid(m.dims)) fail(BlobErrorKind::kMalformed, "invalid model dimensions");
  if (le::read_u32(data + fmt::off::kArenaBytes) != fmt::arena_bytes(m.dims))
    fail(BlobErrorKind::kMalformed, "arena size differs from the format's");
  m.allocate(m.dims);
  if (count != m.sections.size()) fail(BlobErrorKind::kMalformed, "wrong section count");
  m.task = get_name(data + fmt::off::kTaskName, fmt::kTaskNameBytes);
  const int C = m.dims.cameras, K = m.dims.keypoints;
  for (int c = 0; c < C; ++c) {
    m.camera_names[c] = get_name(data + fmt::off::kCameraNames + 16 * c, 16);
    for (int i = 0; i < 4; ++i) m.intrinsics_q16[c][i] = le::read_i32(data + fmt::off::kIntrinsics + 16 * c + 4 * i);
    for (int k = 0; k < K; ++k) {
      m.keypoint_names[c * K + k] = get_name(data + fmt::off::kKeypointNames + 16 * (4 * c + k), 16);
      m.keypoint_dynamic[c * K + k] = data[fmt::off::kKeypointDynamic + 4 * c + k];
    }
  }
  uint32_t prev_end = fmt::kHeaderBytes + fmt::kSectionEntryBytes * count;
  size_t i = 0;
  for (auto& [id, sec] : m.sections) {
    const uint8_t* t = data + fmt::kHeaderBytes + fmt::kSectionEntryBytes * i++;
    const uint32_t eid = le::read_u32(t), dtype = le::read_u32(t + 4), offset = le::read_u32(t + 8),
                   bytes = le::read_u32(t + 12);
    const std::string name = section_name(id);
    if (eid != id || dtype != sec.dtype) fail(BlobErrorKind::kMalformed, "section " + std::to_string(i - 1) + " is not " + name);
    const uint64_t want = uint64_t(sec.values.size()) * fmt::dtype_bytes(dtype);
    if (bytes != want) fail(BlobErrorKind::kMalformed, "section " + name + " has the wrong size");
    if (offset % fmt::kAlign || offset < prev_end || uint64_t(offset) + bytes > total)
      fail(BlobErrorKind::kMalformed, "section " + name + " is misplaced");
    prev_end = offset + bytes;
    const uint32_t w = fmt::dtype_bytes(dtype);
    for (size_t j = 0; j < sec.values.size(); ++j) sec.values[j] = get(data + offset + w * j, dtype);
  }
  validate_parameters(m);
  return m;
}

QuantizedModel read_blob_file(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  require(f.good(), "cannot open model '" + path + "'");
  std::vector<uint8_t> b((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
  return parse_blob(b.data(), b.size());
}

void write_blob_file(const std::string& path, const QuantizedModel& m) { write_file_atomically(path, serialize_blob(m)); }

void write_c_header(const std::string& path, const std::string& name, const std::vector<uint8_t>& blob) {
  require(!name.empty() && (std::isalpha(static_cast<unsigned char>(name[0])) || name[0] == '_'),
          "header name '" + name + "' is not a C identifier");
  for (char ch : name)
    require(std::isalnum(static_cast<unsigned char>(ch)) || ch == '_', "header name '" + name + "' is not a C identifier");
  require(blob.size() >= fmt::kHeaderBytes, "write_c_header: not a model blob");
  std::ostringstream o;
  o << "// Generated by dpga quantize: a .dpga model blob (docs/model-format.md). Do not edit.\n"
    << "#pragma once\n#include <stdint.h>\n\n"
    << "#define " << name << "_BYTES " << blob.size() << "u\n"
    << "#define " << name << "_ARENA_BYTES " << le::read_u32(blob.data() + fmt::off::kArenaBytes) << "u\n\n"
    << "alignas(16) const uint8_t " << name << "[] = {\n";
  char buf[8];
  for (size_t i = 0; i < blob.size(); ++i) {
    std::snprintf(buf, sizeof buf, "%u,", blob[i]);
    o << buf << ((i % 24 == 23) ? "\n" : "");
  }
  o << "\n};\n";
  write_file_atomically(path, o.str());
}

}  // namespace dpga::quant
