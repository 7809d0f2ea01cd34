#include "core/parallel.h"

#include <opencv2/core.hpp>

namespace stereocal {

OpenCvSerialScope::OpenCvSerialScope(bool serial) : saved_(cv::getNumThreads()) {
  if (serial) cv::setNumThreads(1);
}

OpenCvSerialScope::~OpenCvSerialScope() { cv::setNumThreads(saved_); }

}  // namespace stereocal
