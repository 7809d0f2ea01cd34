#include "eval/output_files.h"

#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <sstream>
#include <vector>

#include "core/atomic_file.h"
#include "core/error.h"
#include "eval/disparity.h"

namespace stereocal::eval {

namespace {

// core's writers report FileError (an input error, exit 2); for an output it is exit 1.
template <typename F>
void AsRuntimeFailure(F&& write) {
  try {
    write();
  } catch (const InputError& e) {
    throw RuntimeFailure(e.what());
  }
}

}  // namespace

void WriteOutputText(const std::string& path, const std::string& text) {
  AsRuntimeFailure([&] { WriteFileAtomic(path, text); });
}

void WriteOutputImage(const std::string& path, const cv::Mat& image) {
  std::vector<uchar> bytes;
  const size_t dot = path.rfind('.');
  if (dot == std::string::npos || !cv::imencode(path.substr(dot), image, bytes))
    throw RuntimeFailure(path + ": cannot encode the image");
  WriteOutputText(path, std::string(bytes.begin(), bytes.end()));
}

void WriteOutputPfm(const std::string& path, const cv::Mat& map) {
  AsRuntimeFailure([&] { WritePfmMat(path, map); });
}

void CopyOutputFile(const std::string& from, const std::string& to) {
  std::ifstream in(from, std::ios::binary);
  std::ostringstream bytes;
  bytes << in.rdbuf();
  if (!in) throw RuntimeFailure(from + ": cannot read (to copy it to " + to + ")");
  WriteOutputText(to, bytes.str());
}

}  // namespace stereocal::eval
