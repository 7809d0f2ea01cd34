#include "zhang/board.h"

#include <cmath>
#include <sstream>

#include "core/error.h"

namespace stereocal::zhang {
namespace {

// A tag spacing this close to 1 is 1 as typed ("1", "1.0"): the tags' corners then fall on one
// regular grid of pitch square_m.
constexpr double kRegularSpacingTolerance = 1e-9;

std::vector<std::string> Split(const std::string& s, char sep) {
  std::vector<std::string> out;
  std::stringstream ss(s);
  std::string item;
  while (std::getline(ss, item, sep)) out.push_back(item);
  return out;
}

double ParsePositive(const std::string& text, const std::string& what, const std::string& all) {
  try {
    size_t used = 0;
    const double v = std::stod(what, &used);
    if (used == what.size() && v > 0 && std::isfinite(v)) return v;
  } catch (const std::exception&) {
  }
  throw InputError("--board " + all + ": '" + what + "' is not a positive number (" + text + ")");
}

}  // namespace

BoardSpec BoardSpec::Parse(const std::string& text) {
  const std::vector<std::string> parts = Split(text, ':');
  const std::string usage =
      "expected chessboard:COLSxROWS:SQUARE_M or apriltag-grid:COLSxROWS:SIZE_M:SPACING[:FAMILY]";
  if (parts.size() < 3) throw InputError("--board " + text + ": " + usage);
  BoardSpec spec;
  if (parts[0] == "chessboard") {
    spec.type = Type::kChessboard;
    if (parts.size() != 3) throw InputError("--board " + text + ": " + usage);
  } else if (parts[0] == "apriltag-grid" || parts[0] == "apriltag") {
    spec.type = Type::kAprilTagGrid;
    if (parts.size() != 4 && parts.size() != 5) throw InputError("--board " + text + ": " + usage);
  } else {
    throw InputError("--board " + text + ": unknown board type '" + parts[0] + "'; " + usage);
  }
  const std::vector<std::string> dims = Split(parts[1], 'x');
  if (dims.size() != 2) throw InputError("--board " + text + ": size must be COLSxROWS");
  try {
    size_t u0 = 0, u1 = 0;
    spec.cols = std::stoi(dims[0], &u0);
    spec.rows = std::stoi(dims[1], &u1);
    if (u0 != dims[0].size() || u1 != dims[1].size()) throw std::invalid_argument("");
  } catch (const std::exception&) {
    throw InputError("--board " + text + ": size must be COLSxROWS with integers");
  }
  spec.square_m = ParsePositive("square/tag size in metres", parts[2], text);
  if (spec.type == Type::kAprilTagGrid) {
    spec.tag_spacing = ParsePositive("tag spacing (gap / tag size)", parts[3], text);
    if (parts.size() == 5) spec.family = parts[4];
  }
  spec.Check();
  return spec;
}

BoardSpec BoardSpec::FromTarget(const BoardTarget& target) {
  BoardSpec spec;
  if (target.type == "chessboard") {
    spec.type = Type::kChessboard;
  } else if (target.type == "apriltag-grid") {
    spec.type = Type::kAprilTagGrid;
  } else {
    throw InputError("session.yaml: target.type '" + target.type +
                     "' is not chessboard or apriltag-grid");
  }
  spec.cols = target.cols;
  spec.rows = target.rows;
  spec.square_m = target.square_m;
  spec.tag_spacing = target.tag_spacing;
  spec.family = target.family;
  spec.Check();
  return spec;
}

void BoardSpec::Check() const {
  const std::string name = ToString();
  if (type == Type::kChessboard && (cols < 2 || rows < 2))
    throw InputError("board " + name + ": a chessboard needs at least 2x2 inner corners");
  if (type == Type::kAprilTagGrid && (cols < 1 || rows < 1 || cols * rows < 2))
    throw InputError("board " + name + ": an AprilTag grid needs at least 2 tags");
  if (!(square_m > 0)) throw InputError("board " + name + ": square/tag size must be > 0");
  if (type == Type::kAprilTagGrid && !(tag_spacing > 0))
    throw InputError("board " + name + ": tag spacing must be > 0");
  if (type == Type::kAprilTagGrid && family != "tag36h11" && family != "tag25h9" &&
      family != "tag16h5" && family != "tagStandard41h12")
    throw InputError("board " + name + ": unsupported AprilTag family '" + family + "'");
}

std::string BoardSpec::ToString() const {
  std::ostringstream s;
  s.precision(10);
  if (type == Type::kChessboard) {
    s << "chessboard:" << cols << "x" << rows << ":" << square_m;
  } else {
    s << "apriltag-grid:" << cols << "x" << rows << ":" << square_m << ":" << tag_spacing << ":"
      << family;
  }
  return s.str();
}

std::vector<Eigen::Vector3d> BoardSpec::ObjectPoints() const {
  std::vector<Eigen::Vector3d> points;
  points.reserve(NumPoints());
  if (type == Type::kChessboard) {
    for (int i = 0; i < rows; ++i)
      for (int j = 0; j < cols; ++j) points.emplace_back(j * square_m, i * square_m, 0.0);
    return points;
  }
  // Tag (r, c) has id r*cols + c, its outer corner at ((c (1+g)) s, (r (1+g)) s). libapriltag
  // reports corners counter-clockwise in the tag's own image frame (x right, y down as printed):
  // bottom-left, bottom-right, top-right, top-left, which in board coordinates (x right, y down,
  // z into the board) are (0,s), (s,s), (s,0), (0,0) relative to the tag's top-left corner.
  const double pitch = square_m * (1.0 + tag_spacing);
  const double offsets[4][2] = {{0, 1}, {1, 1}, {1, 0}, {0, 0}};
  for (int r = 0; r < rows; ++r)
    for (int c = 0; c < cols; ++c)
      for (const auto& o : offsets)
        points.emplace_back(c * pitch + o[0] * square_m, r * pitch + o[1] * square_m, 0.0);
  return points;
}

bool BoardSpec::IsRegularGrid() const {
  return type == Type::kChessboard || std::abs(tag_spacing - 1.0) < kRegularSpacingTolerance;
}
int BoardSpec::GridWidth() const { return type == Type::kChessboard ? cols : 2 * cols; }
int BoardSpec::GridHeight() const { return type == Type::kChessboard ? rows : 2 * rows; }
double BoardSpec::GridSpacing() const { return square_m; }

int BoardSpec::GridIndex(int index) const {
  if (type == Type::kChessboard) return index;
  const Eigen::Vector3d p = ObjectPoints()[index];
  const int j = static_cast<int>(std::lround(p.x() / square_m));
  const int i = static_cast<int>(std::lround(p.y() / square_m));
  return i * GridWidth() + j;
}

}  // namespace stereocal::zhang
