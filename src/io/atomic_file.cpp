#include "hord/atomic_file.hpp"

#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cstring>
#include <filesystem>
#include <random>

namespace hord {

namespace {
std::string temp_name(const std::string& path, const std::string& temp_suffix) {
  static thread_local std::mt19937_64 rng{std::random_device{}()};
  char buf[32];
  std::snprintf(buf, sizeof buf, ".tmp-%08llx", static_cast<unsigned long long>(rng() & 0xffffffffu));
  if (temp_suffix.empty()) return path + buf;
  // Hidden, next to the target, and ending in exactly `temp_suffix`.
  const auto slash = path.find_last_of('/');
  const std::size_t name_at = slash == std::string::npos ? 0 : slash + 1;
  std::string stem = path.substr(name_at);
  if (stem.size() >= temp_suffix.size() &&
      std::equal(temp_suffix.begin(), temp_suffix.end(), stem.end() - static_cast<std::ptrdiff_t>(temp_suffix.size()),
                 [](char a, char b) {
                   return std::tolower(static_cast<unsigned char>(a)) == std::tolower(static_cast<unsigned char>(b));
                 }))
    stem.resize(stem.size() - temp_suffix.size());
  return path.substr(0, name_at) + "." + stem + buf + temp_suffix;
}
}  // namespace

Result<void> write_atomically(const std::string& path,
                              const std::function<Result<void>(const std::string&)>& write,
                              const std::string& temp_suffix) {
  const std::string tmp = temp_name(path, temp_suffix);
  Result<void> r = catch_failure(path, [&] { return write(tmp); });
  if (!r) {
    std::error_code ec;
    std::filesystem::remove(tmp, ec);
    return r;
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0) {
    const std::string why = std::strerror(errno);
    std::error_code ec;
    std::filesystem::remove(tmp, ec);
    return Error{path + ": cannot create file: " + why};
  }
  return {};
}

OutFile::OutFile(const std::string& path) : path_(path) {
  f_ = std::fopen(path.c_str(), "wb");
  if (!f_) throw Failure(std::string("cannot open for writing: ") + std::strerror(errno));
}

OutFile::~OutFile() {
  if (f_) std::fclose(f_);
}

void OutFile::write(const void* data, std::size_t bytes) {
  if (bytes && std::fwrite(data, 1, bytes, f_) != bytes)
    throw Failure(std::string("write failed: ") + std::strerror(errno));
}

void OutFile::close() {
  if (!f_) return;
  const bool bad = std::fflush(f_) != 0 || std::ferror(f_);
  const int err = errno;
  std::fclose(f_);
  f_ = nullptr;
  if (bad) throw Failure(std::string("write failed: ") + std::strerror(err));
}

}  // namespace hord
