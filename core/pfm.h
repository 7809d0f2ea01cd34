// PFM (float32, one channel), the suite's one reader and writer of it: truth depth maps
// (truth/depth/), eval's disparity maps, regress ground truths. Row 0 is the top image row in
// memory (PFM stores bottom-up; converted here).
#pragma once

#include <string>
#include <vector>

namespace stereocal {

// Little endian; InputError when data does not hold width * height values, FileError naming
// `path` when it cannot be written.
void WritePfm(const std::string& path, int width, int height, const std::vector<float>& data);

// FileError naming `path` for a missing, colour, truncated or malformed file.
std::vector<float> ReadPfm(const std::string& path, int* width, int* height);

}  // namespace stereocal
