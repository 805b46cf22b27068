#!/usr/bin/env bash
# CMAKE_CROSSCOMPILING_EMULATOR of every toolchain: runs a cross-built test under its emulator.
# If the emulator is missing the test is skipped (exit 77, ctest SKIP_RETURN_CODE) with the reason;
# under CI (env CI set) a skip is a failure.
tool=$1
if ! command -v "$tool" >/dev/null 2>&1; then
  echo "SKIP: emulator '$tool' not found (scripts/setup installs qemu-user / qemu-system-arm)"
  if [ -n "${CI:-}" ]; then
    echo "FAIL: CI is set, so a skipped cross test counts as a failure"
    exit 1
  fi
  exit 77
fi
exec "$@"
