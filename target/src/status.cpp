// Status names for logs.
#include "dpga/dpga.h"

namespace dpga {

const char* status_name(Status status) {
  switch (status) {
    case kOk: return "ok";
    case kErrNullPointer: return "null pointer";
    case kErrInvalidArgument: return "invalid argument";
    case kErrBufferTooSmall: return "buffer too small";
    case kErrNotInitialized: return "not initialized";
    case kErrNoReference: return "no reference frame";
    case kErrSizeMismatch: return "size mismatch";
    case kErrMisaligned: return "misaligned buffer";
    case kErrBlobTruncated: return "model blob truncated";
    case kErrBlobBadMagic: return "model blob bad magic";
    case kErrBlobBadVersion: return "model blob unsupported version";
    case kErrBlobCrcMismatch: return "model blob CRC mismatch";
    case kErrBlobMalformed: return "model blob malformed";
  }
  return "unknown status";
}

}  // namespace dpga
