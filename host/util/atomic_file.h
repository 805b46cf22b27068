#pragma once
// Atomic output: everything the tools persist (datasets, checkpoints, models) is written to a
// temporary file beside the destination and renamed over it only once complete and flushed, so
// a killed process leaves either the old file or the new one, never half of one.
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

namespace dpga {

// Temporary path used for `dest` ("<dest>.tmp.<pid>"), in the same directory so rename is atomic.
std::string temp_path_for(const std::string& dest);

// Checks that `dest`'s directory exists and is writable; throws dpga::Error with a clear line.
void check_writable_destination(const std::string& dest);

// Calls write(tmp_path) and then fsyncs and renames tmp_path onto dest. On any exception the
// temporary file is removed and the exception rethrown; dest is untouched.
void write_atomically(const std::string& dest, const std::function<void(const std::string& tmp)>& write);

// Convenience: atomically writes a byte buffer / a string.
void write_file_atomically(const std::string& dest, const std::vector<uint8_t>& bytes);
void write_file_atomically(const std::string& dest, const std::string& text);

// Reads a whole file; throws dpga::Error if it cannot be opened.
std::vector<uint8_t> read_file_bytes(const std::string& path);

}  // namespace dpga
