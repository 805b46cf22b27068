#include "util/atomic_file.h"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>

#include "util/error.h"

namespace dpga {
namespace fs = std::filesystem;

std::string temp_path_for(const std::string& dest) {
  return dest + ".tmp." + std::to_string(::getpid());
}

void check_writable_destination(const std::string& dest) {
  fs::path p(dest);
  fs::path dir = p.has_parent_path() ? p.parent_path() : fs::path(".");
  std::error_code ec;
  if (!fs::is_directory(dir, ec))
    throw Error("cannot write '" + dest + "': directory '" + dir.string() + "' does not exist");
  if (::access(dir.c_str(), W_OK) != 0)
    throw Error("cannot write '" + dest + "': directory '" + dir.string() + "' is not writable");
  if (fs::is_directory(p, ec)) throw Error("cannot write '" + dest + "': it is a directory");
}

static void fsync_path(const std::string& path) {
  int fd = ::open(path.c_str(), O_RDONLY);
  if (fd >= 0) {
    ::fsync(fd);
    ::close(fd);
  }
}

void write_atomically(const std::string& dest, const std::function<void(const std::string&)>& write) {
  check_writable_destination(dest);
  const std::string tmp = temp_path_for(dest);
  try {
    write(tmp);
    fsync_path(tmp);
    if (std::rename(tmp.c_str(), dest.c_str()) != 0)
      throw Error("cannot rename '" + tmp + "' to '" + dest + "': " + std::strerror(errno));
    fs::path dir = fs::path(dest).has_parent_path() ? fs::path(dest).parent_path() : fs::path(".");
    fsync_path(dir.string());
  } catch (...) {
    std::error_code ec;
    fs::remove(tmp, ec);
    throw;
  }
}

void write_file_atomically(const std::string& dest, const std::vector<uint8_t>& bytes) {
  write_atomically(dest, [&](const std::string& tmp) {
    std::ofstream f(tmp, std::ios::binary | std::ios::trunc);
    if (!f) throw Error("cannot open '" + tmp + "' for writing");
    f.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
    f.flush();
    if (!f) throw Error("write to '" + tmp + "' failed (disk full?)");
  });
}

void write_file_atomically(const std::string& dest, const std::string& text) {
  write_file_atomically(dest, std::vector<uint8_t>(text.begin(), text.end()));
}

std::vector<uint8_t> read_file_bytes(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  if (!f) throw Error("cannot open '" + path + "'");
  return std::vector<uint8_t>((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
}

}  // namespace dpga
