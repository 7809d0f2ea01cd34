// Every file `stereocal eval` and `stereocal compare` write: atomically (a temporary sibling
// renamed into place, core/atomic_file.h), and a failure is a RuntimeFailure naming the file
// (exit 1: the inputs were fine, the output could not be written).
#pragma once

#include <opencv2/core.hpp>
#include <string>

namespace stereocal::eval {

void WriteOutputText(const std::string& path, const std::string& text);
// PNG or PGM, by the extension of `path`.
void WriteOutputImage(const std::string& path, const cv::Mat& image);
// A CV_32F map as PFM (core's WritePfm: little endian, rows bottom-up).
void WriteOutputPfm(const std::string& path, const cv::Mat& map);
void CopyOutputFile(const std::string& from, const std::string& to);

}  // namespace stereocal::eval
