// mrcal's optimization_inputs as its cameramodel.py _serialize_optimization_inputs writes them:
// np.savez_compressed of the dict (None stored as ''), then base64.b85encode.
//
// Written here rather than through python3-mrcal because stereocal_core starts no process and
// libmrcal has no writer for this blob (its C cameramodel writer leaves it out). The pieces are
// small: a .npy is a fixed header plus the little-endian array bytes, an .npz is a zip of them
// (deflated by zlib, CRC32 from zlib), base85 is Python's alphabet over big-endian 4-byte words.
#include <zlib.h>

#include <algorithm>
#include <cstdint>
#include <cstring>
#include <stdexcept>
#include <string>
#include <vector>

#include "core/calibration_io.h"
#include "core/error.h"

namespace stereocal {
namespace {

void PutLe(std::string* out, uint64_t v, int bytes) {
  for (int i = 0; i < bytes; ++i) out->push_back(static_cast<char>((v >> (8 * i)) & 0xff));
}

// UTF-8 to the UTF-32 code points numpy's '<U' arrays hold; an invalid sequence is an error
// (numpy would refuse it too).
std::vector<uint32_t> CodePoints(const std::string& s) {
  std::vector<uint32_t> out;
  for (size_t i = 0; i < s.size();) {
    const auto c = static_cast<unsigned char>(s[i]);
    const int n = c < 0x80           ? 1
                  : (c >> 5) == 0x6  ? 2
                  : (c >> 4) == 0xe  ? 3
                  : (c >> 3) == 0x1e ? 4
                                     : 0;
    if (n == 0 || i + n > s.size()) throw InputError("'" + s + "': not valid UTF-8");
    uint32_t cp = n == 1 ? c : c & (0x7f >> n);
    for (int k = 1; k < n; ++k) cp = (cp << 6) | (static_cast<unsigned char>(s[i + k]) & 0x3f);
    out.push_back(cp);
    i += n;
  }
  return out;
}

// numpy's repr of a shape: "()", "(3,)", "(3, 6)".
std::string ShapeText(const std::vector<size_t>& shape) {
  if (shape.size() == 1) return "(" + std::to_string(shape[0]) + ",)";
  std::string s;
  for (size_t d : shape) s += (s.empty() ? "" : ", ") + std::to_string(d);
  return "(" + s + ")";
}

size_t ElementCount(const std::vector<size_t>& shape) {
  size_t n = 1;
  for (size_t d : shape) n *= d;
  return n;
}

// The array bytes and numpy's dtype descriptor of one value.
std::string NpyData(const NpyValue& v, std::string* descr) {
  std::string data;
  switch (v.type) {
    case NpyValue::Type::kFloat64:
      *descr = "<f8";
      for (double x : v.f64) {
        uint64_t bits;
        std::memcpy(&bits, &x, sizeof(bits));
        PutLe(&data, bits, 8);
      }
      return data;
    case NpyValue::Type::kInt32:
      *descr = "<i4";
      for (int32_t x : v.i32) PutLe(&data, static_cast<uint32_t>(x), 4);
      return data;
    case NpyValue::Type::kBool:
      *descr = "|b1";
      for (bool x : v.b) data.push_back(x ? 1 : 0);
      return data;
    case NpyValue::Type::kString:
    case NpyValue::Type::kNone: {
      // None is stored as '' (a one-character string array), as mrcal does.
      const std::vector<std::string> strings =
          v.type == NpyValue::Type::kNone ? std::vector<std::string>{""} : v.strings;
      std::vector<std::vector<uint32_t>> cps;
      size_t width = 1;
      for (const std::string& s : strings) {
        cps.push_back(CodePoints(s));
        width = std::max(width, cps.back().size());
      }
      *descr = "<U" + std::to_string(width);
      for (const auto& cp : cps)
        for (size_t i = 0; i < width; ++i) PutLe(&data, i < cp.size() ? cp[i] : 0, 4);
      return data;
    }
  }
  return data;
}

// One .npy file (format 1.0): magic, header length, the header dict padded with spaces so the
// data starts at a multiple of 64 bytes, then the data.
std::string NpyFile(const NpyValue& v) {
  std::string descr;
  const std::string data = NpyData(v, &descr);
  const std::vector<size_t> shape =
      v.type == NpyValue::Type::kNone ? std::vector<size_t>{} : v.shape;
  std::string header =
      "{'descr': '" + descr + "', 'fortran_order': False, 'shape': " + ShapeText(shape) + ", }";
  const size_t unpadded = 10 + header.size() + 1;
  header.append((64 - unpadded % 64) % 64, ' ');
  header += '\n';
  std::string out("\x93NUMPY\x01\x00", 8);  // magic, version 1.0
  PutLe(&out, header.size(), 2);
  return out + header + data;
}

// Raw deflate (no zlib header), the zip method 8.
std::string Deflate(const std::string& in) {
  z_stream z{};
  if (deflateInit2(&z, Z_BEST_COMPRESSION, Z_DEFLATED, -MAX_WBITS, 8, Z_DEFAULT_STRATEGY) != Z_OK)
    throw RuntimeFailure("zlib: deflateInit2 failed");
  std::string out(deflateBound(&z, in.size()), '\0');
  z.next_in = reinterpret_cast<Bytef*>(const_cast<char*>(in.data()));
  z.avail_in = static_cast<uInt>(in.size());
  z.next_out = reinterpret_cast<Bytef*>(out.data());
  z.avail_out = static_cast<uInt>(out.size());
  const int rc = deflate(&z, Z_FINISH);
  out.resize(z.total_out);
  deflateEnd(&z);
  if (rc != Z_STREAM_END) throw RuntimeFailure("zlib: deflate did not finish");
  return out;
}

// A zip archive of the named files (deflated), as np.savez_compressed writes it.
std::string ZipArchive(const std::vector<std::pair<std::string, std::string>>& files) {
  std::string body, central;
  for (const auto& [name, content] : files) {
    const std::string packed = Deflate(content);
    const uLong crc = crc32(0L, reinterpret_cast<const Bytef*>(content.data()),
                            static_cast<uInt>(content.size()));
    std::string common;  // version needed .. name length, shared by both headers
    PutLe(&common, 20, 2);
    PutLe(&common, 0, 2);     // flags
    PutLe(&common, 8, 2);     // deflate
    PutLe(&common, 0, 2);     // time
    PutLe(&common, 0x21, 2);  // date 1980-01-01
    PutLe(&common, crc, 4);
    PutLe(&common, packed.size(), 4);
    PutLe(&common, content.size(), 4);
    PutLe(&common, name.size(), 2);
    PutLe(&common, 0, 2);  // extra length
    const size_t offset = body.size();
    PutLe(&body, 0x04034b50, 4);
    body += common + name + packed;
    PutLe(&central, 0x02014b50, 4);
    PutLe(&central, 20, 2);  // version made by
    central += common;
    PutLe(&central, 0, 2);  // comment length
    PutLe(&central, 0, 2);  // disk
    PutLe(&central, 0, 2);  // internal attributes
    PutLe(&central, 0, 4);  // external attributes
    PutLe(&central, offset, 4);
    central += name;
  }
  std::string end;
  PutLe(&end, 0x06054b50, 4);
  PutLe(&end, 0, 4);  // disk numbers
  PutLe(&end, files.size(), 2);
  PutLe(&end, files.size(), 2);
  PutLe(&end, central.size(), 4);
  PutLe(&end, body.size(), 4);
  PutLe(&end, 0, 2);  // comment length
  return body + central + end;
}

// Python's base64.b85encode (no padding): each big-endian 4-byte word as 5 digits, most
// significant first; a final partial word is zero-padded and keeps n + 1 digits.
std::string Base85(const std::string& in) {
  static const char kDigits[] =
      "0123456789ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz!#$%&()*+-;<=>?@^_`{|}~";
  std::string out;
  for (size_t i = 0; i < in.size(); i += 4) {
    const size_t n = std::min<size_t>(4, in.size() - i);
    uint32_t word = 0;
    for (size_t k = 0; k < 4; ++k)
      word = (word << 8) | (k < n ? static_cast<unsigned char>(in[i + k]) : 0u);
    char digits[5];
    for (int k = 4; k >= 0; --k) {
      digits[k] = kDigits[word % 85];
      word /= 85;
    }
    out.append(digits, n + 1);
  }
  return out;
}

void CheckShape(const std::string& key, const NpyValue& v) {
  const size_t n = ElementCount(v.shape);
  const size_t have = v.type == NpyValue::Type::kFloat64  ? v.f64.size()
                      : v.type == NpyValue::Type::kInt32  ? v.i32.size()
                      : v.type == NpyValue::Type::kBool   ? v.b.size()
                      : v.type == NpyValue::Type::kString ? v.strings.size()
                                                          : n;
  if (have != n)
    throw std::logic_error("optimization_inputs '" + key + "': " + std::to_string(have) +
                           " values for shape " + ShapeText(v.shape));
}

}  // namespace

// Aggregate order: type, shape, f64, i32, b, strings.
NpyValue NpyValue::Float64(std::vector<double> values, std::vector<size_t> shape) {
  return {Type::kFloat64, std::move(shape), std::move(values), {}, {}, {}};
}
NpyValue NpyValue::Int32(std::vector<int32_t> values, std::vector<size_t> shape) {
  return {Type::kInt32, std::move(shape), {}, std::move(values), {}, {}};
}
NpyValue NpyValue::Scalar(double value) { return Float64({value}, {}); }
NpyValue NpyValue::Bool(bool value) { return {Type::kBool, {}, {}, {}, {value}, {}}; }
NpyValue NpyValue::String(std::string value) {
  return {Type::kString, {}, {}, {}, {}, {std::move(value)}};
}
NpyValue NpyValue::Strings(std::vector<std::string> values) {
  const size_t n = values.size();
  return {Type::kString, {n}, {}, {}, {}, std::move(values)};
}
NpyValue NpyValue::None() { return {}; }

std::string SerializeMrcalOptimizationInputs(const MrcalOptimizationInputs& inputs) {
  std::vector<std::pair<std::string, std::string>> files;
  for (const auto& [key, value] : inputs) {
    CheckShape(key, value);
    files.emplace_back(key + ".npy", NpyFile(value));
  }
  return Base85(ZipArchive(files));
}

}  // namespace stereocal
