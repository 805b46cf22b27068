// A tiny self-contained test harness for tests/target: no gtest, no libc I/O, no heap, no float,
// so the same test runs natively, under qemu-user and bare metal under qemu-system-arm. Output
// goes through the port (dpga_port_write); main returns non-zero if any check failed and ends
// with the line "N passed, M failed".
#ifndef DPGA_TESTS_TARGET_HARNESS_H
#define DPGA_TESTS_TARGET_HARNESS_H

#include <stddef.h>
#include <stdint.h>

#include "dpga_port.h"
#include "dpga_shared/crc32.h"
#include "dpga_shared/philox.h"

namespace dpga {
namespace harness {

struct Counts {
  uint32_t passed = 0;
  uint32_t failed = 0;
};
inline Counts& counts() {
  static Counts c;
  return c;
}

// The running CRC-32 of a test's outputs, checked against its committed hash at the end
// (finish_with_hash).
inline uint32_t& output_hash() {
  static uint32_t h = 0;
  return h;
}
inline void hash_bytes(const void* p, size_t n) { output_hash() = crc32_update(output_hash(), p, n); }

// A deterministic test value in [lo, hi]: word 0 of the Philox block (seed, index, stream); each
// test file keeps its own seed, so its data (and hash) stay its own.
inline int32_t philox_draw(uint64_t seed, uint64_t index, uint32_t stream, int32_t lo, int32_t hi) {
  const Philox4x32 b = philox_block(seed, index, stream);
  return lo + static_cast<int32_t>(b.v[0] % static_cast<uint32_t>(hi - lo + 1));
}

inline void print(const char* s) {
  size_t n = 0;
  while (s[n] != 0) ++n;
  dpga_port_write(s, n);
}
inline void print_u32(uint32_t v) {
  char buf[11];
  int n = 0;
  do { buf[10 - n++] = static_cast<char>('0' + v % 10u); v /= 10u; } while (v != 0);
  dpga_port_write(buf + 11 - n, static_cast<size_t>(n));
}
inline void print_u64(uint64_t v) {
  char buf[20];
  int n = 0;
  do { buf[19 - n++] = static_cast<char>('0' + v % 10u); v /= 10u; } while (v != 0);
  dpga_port_write(buf + 20 - n, static_cast<size_t>(n));
}
inline void print_i64(int64_t v) {
  if (v < 0) print("-");
  // Magnitude via unsigned negation so INT64_MIN is fine.
  print_u64(v < 0 ? static_cast<uint64_t>(0) - static_cast<uint64_t>(v) : static_cast<uint64_t>(v));
}
inline void print_hex32(uint32_t v) {
  char buf[10] = {'0', 'x'};
  for (int i = 0; i < 8; ++i) buf[2 + i] = "0123456789abcdef"[(v >> (28 - 4 * i)) & 15u];
  dpga_port_write(buf, 10);
}

inline void check(bool ok, const char* what, const char* file, int line) {
  if (ok) {
    ++counts().passed;
    return;
  }
  ++counts().failed;
  print("FAIL ");
  print(file);
  print(":");
  print_u32(static_cast<uint32_t>(line));
  print(": ");
  print(what);
  print("\n");
}
inline void check_eq(int64_t got, int64_t want, const char* what, const char* file, int line) {
  check(got == want, what, file, line);
  if (got != want) {
    print("  got ");
    print_i64(got);
    print(", want ");
    print_i64(want);
    print("\n");
  }
}
inline void check_hash(uint32_t got, uint32_t want, const char* name) {
  print(name);
  print(" = ");
  print_hex32(got);
  print(got == want ? " (ok)\n" : " (MISMATCH, want ");
  if (got != want) {
    print_hex32(want);
    print(")\n");
  }
  check(got == want, name, "hash", 0);
}

// Prints the summary line and returns the process status.
inline int finish() {
  print_u32(counts().passed);
  print(" passed, ");
  print_u32(counts().failed);
  print(" failed\n");
  return counts().failed == 0 ? 0 : 1;
}

// The end of a hash-checked test's main: on Linux, `BINARY -` (any first argument starting with
// '-') prints `label hash` and exits 0, which is how a new expected hash is taken after a
// deliberate change; otherwise the hash is checked against `want` and the summary printed.
inline int finish_with_hash(int argc, char** argv, const char* label, uint32_t got, uint32_t want,
                            const char* name) {
#if defined(__linux__)
  if (argc > 1 && argv[1][0] == '-') {
    print(label);
    print(" ");
    print_hex32(got);
    print("\n");
    return 0;
  }
#else
  (void)argc;
  (void)argv;
  (void)label;
#endif
  check_hash(got, want, name);
  return finish();
}

}  // namespace harness
}  // namespace dpga

#define DPGA_CHECK(cond) ::dpga::harness::check((cond), #cond, __FILE__, __LINE__)
#define DPGA_CHECK_EQ(got, want) \
  ::dpga::harness::check_eq(static_cast<int64_t>(got), static_cast<int64_t>(want), #got " == " #want, __FILE__, __LINE__)

#endif
