// PFM: "Pf\n<w> <h>\n<scale>\n" then w*h float32, rows bottom-up; scale < 0 = little endian.
// Written here (a few lines) rather than through OpenCV's PFM codec: the API is std::vector (no
// cv::Mat in core headers), and a truncated or colour file must give an error naming the problem
// (OpenCV's imread just returns an empty Mat). The tests check OpenCV reads our files identically.
#include "core/pfm.h"

#include <cctype>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <utility>

#include "core/error.h"

namespace stereocal {

namespace fs = std::filesystem;

namespace {

// PFM sides above this (a million pixels) are a corrupt header, not an image.
constexpr long kMaxPfmSide = 1 << 20;

bool IsLittleEndianHost() {
  const uint16_t one = 1;
  unsigned char b = 0;
  std::memcpy(&b, &one, 1);
  return b == 1;
}

}  // namespace

void WritePfm(const std::string& path, int width, int height, const std::vector<float>& data) {
  if (width <= 0 || height <= 0 ||
      data.size() != static_cast<size_t>(width) * static_cast<size_t>(height)) {
    throw InputError(path + ": PFM of " + std::to_string(width) + " x " + std::to_string(height) +
                     " needs that many values, got " + std::to_string(data.size()));
  }
  std::error_code ec;
  const fs::path parent = fs::path(path).parent_path();
  if (!parent.empty()) fs::create_directories(parent, ec);
  FILE* f = std::fopen(path.c_str(), "wb");
  if (!f) throw FileError(path, "cannot open for writing");
  const bool little = IsLittleEndianHost();
  std::fprintf(f, "Pf\n%d %d\n%s\n", width, height, little ? "-1.0" : "1.0");
  for (int y = height - 1; y >= 0; --y) {
    std::fwrite(data.data() + static_cast<size_t>(y) * width, sizeof(float), width, f);
  }
  const bool failed = std::ferror(f) != 0;
  if (std::fclose(f) != 0 || failed) throw FileError(path, "write error");
}

std::vector<float> ReadPfm(const std::string& path, int* width, int* height) {
  std::error_code ec;
  if (!fs::exists(path, ec)) throw FileError(path, "file does not exist");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw FileError(path, "cannot open for reading");
  std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  size_t pos = 0;
  auto token = [&]() {
    while (pos < bytes.size() && std::isspace(static_cast<unsigned char>(bytes[pos]))) ++pos;
    const size_t b = pos;
    while (pos < bytes.size() && !std::isspace(static_cast<unsigned char>(bytes[pos]))) ++pos;
    return bytes.substr(b, pos - b);
  };
  const std::string magic = token();
  if (magic == "PF") throw FileError(path, "colour PFM ('PF'); expected one channel ('Pf')");
  if (magic != "Pf") throw FileError(path, "not a PFM file (expected 'Pf' header)");
  const std::string ws = token(), hs = token(), ss = token();
  char* end = nullptr;
  const long w = std::strtol(ws.c_str(), &end, 10);
  const bool w_ok = !ws.empty() && *end == '\0';
  const long h = std::strtol(hs.c_str(), &end, 10);
  const bool h_ok = !hs.empty() && *end == '\0';
  const double scale = std::strtod(ss.c_str(), &end);
  const bool s_ok = !ss.empty() && *end == '\0' && std::isfinite(scale) && scale != 0;
  if (!w_ok || !h_ok || w <= 0 || h <= 0 || w > kMaxPfmSide || h > kMaxPfmSide) {
    throw FileError(path, "invalid PFM size '" + ws + " " + hs + "'");
  }
  if (!s_ok) throw FileError(path, "invalid PFM scale '" + ss + "'");
  ++pos;  // exactly one whitespace character before the raster
  const size_t n = static_cast<size_t>(w) * static_cast<size_t>(h);
  if (pos > bytes.size() || bytes.size() - pos < n * sizeof(float)) {
    throw FileError(path, "truncated PFM: " + std::to_string(w) + " x " + std::to_string(h) +
                              " needs " + std::to_string(n * sizeof(float)) + " data bytes");
  }
  const bool swap = (scale < 0) != IsLittleEndianHost();
  std::vector<float> data(n);
  for (long y = 0; y < h; ++y) {
    // Disk row y is image row h-1-y (PFM is stored bottom-up).
    const char* src = bytes.data() + pos + static_cast<size_t>(y) * w * sizeof(float);
    float* dst = data.data() + static_cast<size_t>(h - 1 - y) * w;
    for (long x = 0; x < w; ++x) {
      unsigned char b[4];
      std::memcpy(b, src + x * sizeof(float), 4);
      if (swap) {
        std::swap(b[0], b[3]);
        std::swap(b[1], b[2]);
      }
      std::memcpy(dst + x, b, 4);
    }
  }
  if (width) *width = static_cast<int>(w);
  if (height) *height = static_cast<int>(h);
  return data;
}

}  // namespace stereocal
