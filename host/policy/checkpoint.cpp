#include "policy/checkpoint.h"

#include <cstring>
#include <fstream>

#include "util/atomic_file.h"
#include "util/error.h"
#include "util/hash.h"

namespace dpga::policy {

const NamedTensor* Checkpoint::find(const std::string& name) const {
  for (const NamedTensor& t : tensors)
    if (t.name == name) return &t;
  return nullptr;
}

const NamedTensor& Checkpoint::at(const std::string& name) const {
  const NamedTensor* t = find(name);
  require(t != nullptr, "checkpoint has no tensor '" + name + "'");
  return *t;
}

namespace {
constexpr char kMagic[8] = {'D', 'P', 'G', 'A', 'C', 'K', 'P', 'T'};

template <typename T>
void put(std::vector<uint8_t>& out, T v) {
  const auto* p = reinterpret_cast<const uint8_t*>(&v);
  out.insert(out.end(), p, p + sizeof(T));
}

struct Cursor {
  const std::vector<uint8_t>& buf;
  size_t pos = 0, end = 0;
  const std::string& path;
  void need(size_t n) const {
    require(n <= end - pos, "checkpoint '" + path + "' is truncated or corrupt");
  }
  template <typename T>
  T get() {
    need(sizeof(T));
    T v;
    std::memcpy(&v, buf.data() + pos, sizeof(T));
    pos += sizeof(T);
    return v;
  }
};
}  // namespace

void save_checkpoint(const std::string& path, const Checkpoint& ckpt) {
  std::vector<uint8_t> out;
  size_t total = 64;
  for (const NamedTensor& t : ckpt.tensors) total += 32 + t.name.size() + 8 * t.dims.size() + 4 * t.data.size();
  out.reserve(total);
  out.insert(out.end(), kMagic, kMagic + 8);
  put<uint32_t>(out, kCheckpointVersion);
  const std::string meta = ckpt.meta.dump();
  put<uint64_t>(out, meta.size());
  out.insert(out.end(), meta.begin(), meta.end());
  put<uint64_t>(out, ckpt.tensors.size());
  for (const NamedTensor& t : ckpt.tensors) {
    uint64_t n = 1;
    for (uint64_t d : t.dims) n *= d;
    require(n == t.data.size(), "checkpoint tensor '" + t.name + "': dims do not match its data");
    put<uint32_t>(out, static_cast<uint32_t>(t.name.size()));
    out.insert(out.end(), t.name.begin(), t.name.end());
    put<uint32_t>(out, static_cast<uint32_t>(t.dims.size()));
    for (uint64_t d : t.dims) put<uint64_t>(out, d);
    const auto* p = reinterpret_cast<const uint8_t*>(t.data.data());
    out.insert(out.end(), p, p + 4 * t.data.size());
  }
  put<uint64_t>(out, fnv1a64(kFnv64Offset, out.data(), out.size()));
  write_file_atomically(path, out);
}

Checkpoint load_checkpoint(const std::string& path) {
  const std::vector<uint8_t> buf = read_file_bytes(path);
  require(buf.size() >= 8 + 4 + 8 + 8 + 8 && std::memcmp(buf.data(), kMagic, 8) == 0,
          "'" + path + "' is not a dpga checkpoint");
  uint64_t stored;
  std::memcpy(&stored, buf.data() + buf.size() - 8, 8);
  require(fnv1a64(kFnv64Offset, buf.data(), buf.size() - 8) == stored,
          "checkpoint '" + path + "' is truncated or corrupt (checksum mismatch)");
  Cursor c{buf, 8, buf.size() - 8, path};
  const uint32_t version = c.get<uint32_t>();
  require(version == kCheckpointVersion, "checkpoint '" + path + "' has format version " + std::to_string(version) +
                                             ", this build reads " + std::to_string(kCheckpointVersion));
  Checkpoint ck;
  const uint64_t meta_len = c.get<uint64_t>();
  c.need(meta_len);
  try {
    ck.meta = nlohmann::json::parse(buf.begin() + c.pos, buf.begin() + c.pos + meta_len);
  } catch (const nlohmann::json::exception&) {
    throw Error("checkpoint '" + path + "' has corrupt metadata");
  }
  c.pos += meta_len;
  const uint64_t n = c.get<uint64_t>();
  for (uint64_t i = 0; i < n; ++i) {
    NamedTensor t;
    const uint32_t name_len = c.get<uint32_t>();
    c.need(name_len);
    t.name.assign(reinterpret_cast<const char*>(buf.data() + c.pos), name_len);
    c.pos += name_len;
    const uint32_t ndim = c.get<uint32_t>();
    require(ndim <= 8, "checkpoint '" + path + "' is corrupt (tensor rank)");
    uint64_t count = 1;
    for (uint32_t d = 0; d < ndim; ++d) {
      t.dims.push_back(c.get<uint64_t>());
      count *= t.dims.back();
    }
    require(count <= (c.end - c.pos) / 4, "checkpoint '" + path + "' is truncated or corrupt");
    t.data.resize(count);
    std::memcpy(t.data.data(), buf.data() + c.pos, 4 * count);
    c.pos += 4 * count;
    ck.tensors.push_back(std::move(t));
  }
  require(c.pos == c.end, "checkpoint '" + path + "' has trailing bytes");
  return ck;
}

}  // namespace dpga::policy
