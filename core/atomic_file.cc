#include "core/atomic_file.h"

#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstring>
#include <fstream>

#include "core/error.h"

namespace stereocal {

namespace fs = std::filesystem;

fs::path NormalizedPath(const std::string& path) {
  fs::path p = fs::path(path).lexically_normal();
  if (p.filename().empty() && p.has_parent_path()) p = p.parent_path();
  return p;
}

std::string TempSiblingPath(const fs::path& target) {
  static std::atomic<unsigned> counter{0};
  const fs::path parent = target.parent_path().empty() ? fs::path(".") : target.parent_path();
  return (parent / ("." + target.filename().string() + ".tmp-" + std::to_string(::getpid()) + "-" +
                    std::to_string(counter++)))
      .string();
}

void WriteFileAtomicWith(const std::string& path,
                         const std::function<void(const std::string& tmp_path)>& write) {
  const fs::path target = NormalizedPath(path);
  std::error_code ec;
  if (!target.parent_path().empty() && !fs::is_directory(target.parent_path(), ec)) {
    fs::create_directories(target.parent_path(), ec);
    if (ec) throw FileError(path, "cannot create the parent folder: " + ec.message());
  }
  const std::string tmp = TempSiblingPath(target);
  try {
    write(tmp);
  } catch (...) {
    fs::remove(tmp, ec);
    throw;
  }
  fs::rename(tmp, target, ec);
  if (ec) {
    std::error_code ec2;
    fs::remove(tmp, ec2);
    throw FileError(path, "cannot rename the temporary file into place: " + ec.message());
  }
}

void WriteFileAtomic(const std::string& path, const std::string& bytes) {
  WriteFileAtomicWith(path, [&](const std::string& tmp) {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) throw FileError(path, std::string("cannot write: ") + std::strerror(errno));
    out << bytes;
    out.close();
    if (!out) throw FileError(path, "write failed (disk full?)");
  });
}

void CheckOverwrite(const std::string& path, bool force) {
  std::error_code ec;
  if (fs::exists(path, ec) && !force) throw OverwriteRefused(path);
  if (fs::is_directory(path, ec)) throw FileError(path, "is a directory, expected a file name");
}

void WriteTextFileAtomic(const std::string& path, const std::string& text, bool force) {
  CheckOverwrite(path, force);
  WriteFileAtomic(path, text);
}

}  // namespace stereocal
