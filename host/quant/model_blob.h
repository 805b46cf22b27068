#pragma once
// The .dpga blob on the host: serialise a QuantizedModel (docs/model-format.md), parse and
// validate one (the same checks and order as the target loader), write it atomically, and emit
// the C header for firmware builds.
#include <cstdint>
#include <string>
#include <vector>

#include "quant/quantized_model.h"
#include "util/error.h"

namespace dpga::quant {

// Why a blob was rejected; the values mirror dpga::Status 16..20 of the target.
enum class BlobErrorKind { kTruncated = 16, kBadMagic = 17, kBadVersion = 18, kCrcMismatch = 19, kMalformed = 20 };

class BlobError : public Error {
 public:
  BlobError(BlobErrorKind kind, const std::string& what) : Error(what), kind_(kind) {}
  BlobErrorKind kind() const { return kind_; }

 private:
  BlobErrorKind kind_;
};

// Throws dpga::Error when a value does not fit its section's dtype or the dims are invalid.
std::vector<uint8_t> serialize_blob(const QuantizedModel& m);
// Throws BlobError (truncated / bad magic / bad version / CRC mismatch / malformed).
QuantizedModel parse_blob(const uint8_t* data, size_t size);
QuantizedModel read_blob_file(const std::string& path);
void write_blob_file(const std::string& path, const QuantizedModel& m);  // atomic
// `alignas(16) const uint8_t NAME[] = {...}; #define NAME_BYTES, NAME_ARENA_BYTES` (atomic).
void write_c_header(const std::string& path, const std::string& name, const std::vector<uint8_t>& blob);

}  // namespace dpga::quant
