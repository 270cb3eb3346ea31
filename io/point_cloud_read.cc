// PCD (ascii, binary, binary_compressed) and PLY (ascii, binary little and big endian) readers.
// Every count and offset is checked against the bytes at hand before it is used, so a truncated
// or hostile file ends in an InputError naming it, never in a read past the buffer.
#include <algorithm>
#include <bit>
#include <cctype>
#include <charconv>
#include <cmath>
#include <cstring>
#include <sstream>
#include <string>
#include <string_view>
#include <vector>

#include "core/atomic_file.h"
#include "core/error.h"
#include "io/point_cloud_io.h"

namespace ngdf {
namespace {

// The kinds of scalar both formats store.
enum class Scalar { kInt8, kUint8, kInt16, kUint16, kInt32, kUint32, kFloat32, kFloat64 };

int ScalarSize(Scalar s) {
  switch (s) {
    case Scalar::kInt8:
    case Scalar::kUint8:
      return 1;
    case Scalar::kInt16:
    case Scalar::kUint16:
      return 2;
    case Scalar::kInt32:
    case Scalar::kUint32:
    case Scalar::kFloat32:
      return 4;
    case Scalar::kFloat64:
      return 8;
  }
  return 0;
}

template <typename T>
T LoadAs(const char* p, bool swap) {
  T value;
  std::memcpy(&value, p, sizeof(T));
  if (swap) {
    char* bytes = reinterpret_cast<char*>(&value);
    std::reverse(bytes, bytes + sizeof(T));
  }
  return value;
}

double DecodeScalar(const char* p, Scalar s, bool swap) {
  switch (s) {
    case Scalar::kInt8:
      return LoadAs<int8_t>(p, swap);
    case Scalar::kUint8:
      return LoadAs<uint8_t>(p, swap);
    case Scalar::kInt16:
      return LoadAs<int16_t>(p, swap);
    case Scalar::kUint16:
      return LoadAs<uint16_t>(p, swap);
    case Scalar::kInt32:
      return LoadAs<int32_t>(p, swap);
    case Scalar::kUint32:
      return LoadAs<uint32_t>(p, swap);
    case Scalar::kFloat32:
      return LoadAs<float>(p, swap);
    case Scalar::kFloat64:
      return LoadAs<double>(p, swap);
  }
  return 0;
}

std::vector<std::string_view> Tokens(std::string_view line) {
  std::vector<std::string_view> out;
  size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && (line[i] == ' ' || line[i] == '\t' || line[i] == '\r')) ++i;
    const size_t begin = i;
    while (i < line.size() && line[i] != ' ' && line[i] != '\t' && line[i] != '\r') ++i;
    if (i > begin) out.push_back(line.substr(begin, i - begin));
  }
  return out;
}

// Reads the next line from `text` at `pos` (without its newline); false at the end.
bool NextLine(std::string_view text, size_t& pos, std::string_view& line) {
  if (pos >= text.size()) return false;
  const size_t end = text.find('\n', pos);
  line = text.substr(pos, (end == std::string_view::npos ? text.size() : end) - pos);
  pos = end == std::string_view::npos ? text.size() : end + 1;
  return true;
}

int64_t ParseCount(std::string_view token, const std::string& what, int64_t max) {
  int64_t value = -1;
  const auto [end, ec] = std::from_chars(token.data(), token.data() + token.size(), value);
  NGDF_CHECK_INPUT(ec == std::errc() && end == token.data() + token.size() && value >= 0 && value <= max,
                   what << " '" << token << "' is not a count in 0.." << max);
  return value;
}

double ParseNumber(std::string_view token, const std::string& what) {
  double value = 0;
  const auto [end, ec] = std::from_chars(token.data(), token.data() + token.size(), value);
  NGDF_CHECK_INPUT((ec == std::errc() || ec == std::errc::result_out_of_range) && end == token.data() + token.size(),
                   what << ": '" << token.substr(0, 40) << "' is not a number");
  return value;
}

// Points kept: the finite ones, in file order.
struct PointSink {
  std::vector<float> xyz;
  int64_t non_finite = 0;
  void Add(double x, double y, double z) {
    if (!std::isfinite(x) || !std::isfinite(y) || !std::isfinite(z) || std::abs(x) > 3e38 || std::abs(y) > 3e38 ||
        std::abs(z) > 3e38) {
      ++non_finite;
      return;
    }
    xyz.insert(xyz.end(), {float(x), float(y), float(z)});
  }
  LoadedCloud Finish() {
    LoadedCloud cloud;
    cloud.points = Eigen::Map<const PointsF>(xyz.data(), Eigen::Index(xyz.size() / 3), 3);
    cloud.non_finite = non_finite;
    return cloud;
  }
};

// ---------------------------------------------------------------------------------------------
// PCD

struct PcdField {
  std::string name;
  int size = 4;
  char type = 'F';
  int64_t count = 1;
  int64_t offset = 0;  // bytes into one point (binary) or values into one line (ascii)
  Scalar scalar = Scalar::kFloat32;
};

struct PcdHeader {
  std::vector<PcdField> fields;
  int64_t width = -1, height = 1, points = -1;
  std::string data;
  int64_t point_bytes = 0, point_values = 0;
  int xyz[3] = {-1, -1, -1};
};

Scalar PcdScalar(const PcdField& f, const std::string& name) {
  if (f.type == 'F' && f.size == 4) return Scalar::kFloat32;
  if (f.type == 'F' && f.size == 8) return Scalar::kFloat64;
  if (f.type == 'I' && f.size == 1) return Scalar::kInt8;
  if (f.type == 'I' && f.size == 2) return Scalar::kInt16;
  if (f.type == 'I' && f.size == 4) return Scalar::kInt32;
  if (f.type == 'U' && f.size == 1) return Scalar::kUint8;
  if (f.type == 'U' && f.size == 2) return Scalar::kUint16;
  if (f.type == 'U' && f.size == 4) return Scalar::kUint32;
  if ((f.type == 'I' || f.type == 'U') && f.size == 8) return Scalar::kFloat64;  // read as 8 raw bytes, never x/y/z
  throw InputError(name + ": PCD field '" + f.name + "' has TYPE " + std::string(1, f.type) + " SIZE " +
                   std::to_string(f.size) + ", expected F 4|8, I 1|2|4|8 or U 1|2|4|8");
}

void ApplyPcdLine(const std::vector<std::string_view>& t, PcdHeader& h, const std::string& name) {
  const std::string key(t[0]);
  const size_t n = t.size() - 1;
  auto need_fields = [&] {
    NGDF_CHECK_INPUT(!h.fields.empty() && n == h.fields.size(),
                     name << ": PCD " << key << " has " << n << " entries for " << h.fields.size() << " FIELDS");
  };
  if (key == "FIELDS") {
    NGDF_CHECK_INPUT(n >= 1 && n <= 1024, name << ": PCD FIELDS lists " << n << " fields, expected 1..1024");
    h.fields.assign(n, PcdField{});
    for (size_t i = 0; i < n; ++i) h.fields[i].name = std::string(t[i + 1]);
  } else if (key == "SIZE") {
    need_fields();
    for (size_t i = 0; i < n; ++i) h.fields[i].size = int(ParseCount(t[i + 1], name + ": PCD SIZE", 8));
  } else if (key == "TYPE") {
    need_fields();
    for (size_t i = 0; i < n; ++i) {
      NGDF_CHECK_INPUT(t[i + 1].size() == 1, name << ": PCD TYPE '" << t[i + 1] << "' is not one of F, I, U");
      h.fields[i].type = t[i + 1][0];
    }
  } else if (key == "COUNT") {
    need_fields();
    for (size_t i = 0; i < n; ++i) h.fields[i].count = ParseCount(t[i + 1], name + ": PCD COUNT", 1 << 20);
  } else if (key == "WIDTH" && n == 1) {
    h.width = ParseCount(t[1], name + ": PCD WIDTH", kMaxCloudFilePoints);
  } else if (key == "HEIGHT" && n == 1) {
    h.height = ParseCount(t[1], name + ": PCD HEIGHT", kMaxCloudFilePoints);
  } else if (key == "POINTS" && n == 1) {
    h.points = ParseCount(t[1], name + ": PCD POINTS", kMaxCloudFilePoints);
  } else if (key == "DATA" && n == 1) {
    h.data = std::string(t[1]);
  } else if (key != "VERSION" && key != "VIEWPOINT") {
    throw InputError(name + ": PCD header line '" + key + "' is not a PCD header key (or has the wrong arity)");
  }
}

void FinishPcdHeader(PcdHeader& h, const std::string& name) {
  NGDF_CHECK_INPUT(!h.fields.empty(), name << ": PCD header has no FIELDS");
  NGDF_CHECK_INPUT(h.data == "ascii" || h.data == "binary" || h.data == "binary_compressed",
                   name << ": PCD DATA '" << h.data << "', expected ascii, binary or binary_compressed");
  if (h.points < 0) {
    NGDF_CHECK_INPUT(h.width >= 0, name << ": PCD header has neither POINTS nor WIDTH");
    NGDF_CHECK_INPUT(h.height == 0 || h.width <= kMaxCloudFilePoints / h.height,
                     name << ": PCD WIDTH x HEIGHT exceeds " << kMaxCloudFilePoints << " points");
    h.points = h.width * h.height;
  }
  for (size_t i = 0; i < h.fields.size(); ++i) {
    PcdField& f = h.fields[i];
    f.scalar = PcdScalar(f, name);
    f.offset = h.data == "ascii" ? h.point_values : h.point_bytes;
    h.point_bytes += int64_t(f.size) * f.count;
    h.point_values += f.count;
    for (int axis = 0; axis < 3; ++axis)
      if (f.name == std::string(1, char('x' + axis))) h.xyz[axis] = int(i);
  }
  for (int axis = 0; axis < 3; ++axis) {
    NGDF_CHECK_INPUT(h.xyz[axis] >= 0, name << ": PCD FIELDS has no '" << char('x' + axis) << "'");
    const PcdField& f = h.fields[size_t(h.xyz[axis])];
    NGDF_CHECK_INPUT(f.type == 'F' && f.count == 1,
                     name << ": PCD field '" << f.name << "' must be TYPE F with COUNT 1");
  }
}

void ReadPcdAscii(std::string_view body, const PcdHeader& h, PointSink& sink, const std::string& name) {
  size_t pos = 0;
  std::string_view line;
  int64_t read = 0;
  while (read < h.points && NextLine(body, pos, line)) {
    const auto t = Tokens(line);
    if (t.empty()) continue;
    NGDF_CHECK_INPUT(int64_t(t.size()) == h.point_values,
                     name << ": PCD point " << read << " has " << t.size() << " values, expected " << h.point_values);
    double v[3];
    for (int axis = 0; axis < 3; ++axis)
      v[axis] =
          ParseNumber(t[size_t(h.fields[size_t(h.xyz[axis])].offset)], name + ": PCD point " + std::to_string(read));
    sink.Add(v[0], v[1], v[2]);
    ++read;
  }
  NGDF_CHECK_INPUT(read == h.points, name << ": PCD has " << read << " points, its header says " << h.points);
}

void ReadPcdBinary(std::string_view body, const PcdHeader& h, PointSink& sink, const std::string& name) {
  NGDF_CHECK_INPUT(h.point_bytes == 0 || int64_t(body.size()) / h.point_bytes >= h.points,
                   name << ": PCD binary data has " << body.size() << " bytes, " << h.points << " points of "
                        << h.point_bytes << " bytes need " << h.points * h.point_bytes);
  for (int64_t i = 0; i < h.points; ++i) {
    const char* point = body.data() + i * h.point_bytes;
    double v[3];
    for (int axis = 0; axis < 3; ++axis) {
      const PcdField& f = h.fields[size_t(h.xyz[axis])];
      v[axis] = DecodeScalar(point + f.offset, f.scalar, false);
    }
    sink.Add(v[0], v[1], v[2]);
  }
}

// LZF (liblzf's format, which PCL's binary_compressed uses); false on any malformed run.
bool LzfDecompress(std::string_view in, std::vector<char>& out) {
  size_t ip = 0, op = 0;
  while (ip < in.size()) {
    const unsigned ctrl = static_cast<unsigned char>(in[ip++]);
    if (ctrl < 32) {
      const size_t length = ctrl + 1;
      if (ip + length > in.size() || op + length > out.size()) return false;
      std::memcpy(out.data() + op, in.data() + ip, length);
      ip += length;
      op += length;
      continue;
    }
    size_t length = ctrl >> 5;
    if (length == 7) {
      if (ip >= in.size()) return false;
      length += static_cast<unsigned char>(in[ip++]);
    }
    if (ip >= in.size()) return false;
    const size_t back = ((ctrl & 0x1f) << 8) + static_cast<unsigned char>(in[ip++]) + 1;
    length += 2;
    if (back > op || op + length > out.size()) return false;
    for (size_t k = 0; k < length; ++k, ++op) out[op] = out[op - back];
  }
  return op == out.size();
}

void ReadPcdCompressed(std::string_view body, const PcdHeader& h, PointSink& sink, const std::string& name) {
  NGDF_CHECK_INPUT(body.size() >= 8, name << ": PCD binary_compressed data is shorter than its 8-byte size header");
  const uint32_t compressed = LoadAs<uint32_t>(body.data(), false);
  const uint32_t uncompressed = LoadAs<uint32_t>(body.data() + 4, false);
  NGDF_CHECK_INPUT(compressed <= body.size() - 8,
                   name << ": PCD binary_compressed says " << compressed << " bytes, the file has " << body.size() - 8);
  NGDF_CHECK_INPUT(h.point_bytes == 0 || (int64_t(uncompressed) % h.point_bytes == 0 &&
                                          int64_t(uncompressed) / h.point_bytes == h.points),
                   name << ": PCD binary_compressed holds " << uncompressed << " bytes, " << h.points << " points of "
                        << h.point_bytes << " bytes need " << h.points * h.point_bytes);
  // LZF expands at most 264 bytes per 3-byte back reference.
  NGDF_CHECK_INPUT(uint64_t(uncompressed) <= 90 * uint64_t(compressed) + 64,
                   name << ": PCD binary_compressed claims " << uncompressed << " bytes from " << compressed
                        << ", more than LZF can expand to");
  std::vector<char> raw(uncompressed);
  NGDF_CHECK_INPUT(LzfDecompress(body.substr(8, compressed), raw),
                   name << ": PCD binary_compressed data is not valid LZF of " << uncompressed << " bytes");
  // Field by field: all points' x, then all y, ...
  for (int64_t i = 0; i < h.points; ++i) {
    double v[3];
    for (int axis = 0; axis < 3; ++axis) {
      const PcdField& f = h.fields[size_t(h.xyz[axis])];
      v[axis] = DecodeScalar(raw.data() + f.offset * h.points + i * f.size, f.scalar, false);
    }
    sink.Add(v[0], v[1], v[2]);
  }
}

LoadedCloud ParsePcd(std::string_view bytes, const std::string& name) {
  PcdHeader h;
  size_t pos = 0;
  std::string_view line;
  while (h.data.empty()) {
    NGDF_CHECK_INPUT(NextLine(bytes, pos, line), name << ": PCD header ends before its DATA line");
    const auto t = Tokens(line);
    if (t.empty() || t[0][0] == '#') continue;
    ApplyPcdLine(t, h, name);
  }
  FinishPcdHeader(h, name);
  PointSink sink;
  const std::string_view body = bytes.substr(pos);
  if (h.data == "ascii")
    ReadPcdAscii(body, h, sink, name);
  else if (h.data == "binary")
    ReadPcdBinary(body, h, sink, name);
  else
    ReadPcdCompressed(body, h, sink, name);
  return sink.Finish();
}

// ---------------------------------------------------------------------------------------------
// PLY

struct PlyProperty {
  std::string name;
  Scalar type = Scalar::kFloat32;
  bool list = false;
  Scalar count_type = Scalar::kUint8;
};

struct PlyElement {
  std::string name;
  int64_t count = 0;
  std::vector<PlyProperty> properties;
};

enum class PlyFormat { kAscii, kLittle, kBig };

Scalar PlyScalar(std::string_view t, const std::string& name) {
  static const std::pair<const char*, Scalar> kNames[] = {
      {"char", Scalar::kInt8},      {"int8", Scalar::kInt8},       {"uchar", Scalar::kUint8},
      {"uint8", Scalar::kUint8},    {"short", Scalar::kInt16},     {"int16", Scalar::kInt16},
      {"ushort", Scalar::kUint16},  {"uint16", Scalar::kUint16},   {"int", Scalar::kInt32},
      {"int32", Scalar::kInt32},    {"uint", Scalar::kUint32},     {"uint32", Scalar::kUint32},
      {"float", Scalar::kFloat32},  {"float32", Scalar::kFloat32}, {"double", Scalar::kFloat64},
      {"float64", Scalar::kFloat64}};
  for (const auto& [text, scalar] : kNames)
    if (t == text) return scalar;
  throw InputError(name + ": PLY property type '" + std::string(t.substr(0, 40)) + "' is not a PLY scalar type");
}

void ApplyPlyLine(const std::vector<std::string_view>& t, std::vector<PlyElement>& elements, PlyFormat& format,
                  bool& have_format, const std::string& name) {
  if (t[0] == "comment" || t[0] == "obj_info") return;
  if (t[0] == "format" && t.size() == 3) {
    NGDF_CHECK_INPUT(
        t[1] == "ascii" || t[1] == "binary_little_endian" || t[1] == "binary_big_endian",
        name << ": PLY format '" << t[1] << "', expected ascii, binary_little_endian or binary_big_endian");
    format =
        t[1] == "ascii" ? PlyFormat::kAscii : (t[1] == "binary_little_endian" ? PlyFormat::kLittle : PlyFormat::kBig);
    have_format = true;
  } else if (t[0] == "element" && t.size() == 3) {
    NGDF_CHECK_INPUT(elements.size() < 64, name << ": PLY header declares more than 64 elements");
    elements.push_back(
        PlyElement{std::string(t[1]), ParseCount(t[2], name + ": PLY element count", kMaxCloudFilePoints), {}});
  } else if (t[0] == "property" && !elements.empty() && elements.back().properties.size() < 1024) {
    PlyProperty p;
    if (t.size() == 5 && t[1] == "list") {
      p.list = true;
      p.count_type = PlyScalar(t[2], name);
      NGDF_CHECK_INPUT(p.count_type != Scalar::kFloat32 && p.count_type != Scalar::kFloat64,
                       name << ": PLY list count type must be an integer type");
      p.type = PlyScalar(t[3], name);
      p.name = std::string(t[4]);
    } else {
      NGDF_CHECK_INPUT(t.size() == 3, name << ": PLY property line needs 'property TYPE NAME'");
      p.type = PlyScalar(t[1], name);
      p.name = std::string(t[2]);
    }
    elements.back().properties.push_back(p);
  } else {
    throw InputError(name + ": PLY header line '" + std::string(t[0].substr(0, 40)) +
                     "' is not format, element, property (after an element), comment or end_header");
  }
}

// Reads PLY values in order from the body, binary or ascii.
class PlyCursor {
 public:
  PlyCursor(std::string_view body, PlyFormat format, std::string name)
      : body_(body), format_(format), name_(std::move(name)) {}
  double Next(Scalar type) {
    if (format_ == PlyFormat::kAscii) {
      while (pos_ < body_.size() && std::isspace(static_cast<unsigned char>(body_[pos_]))) ++pos_;
      const size_t begin = pos_;
      while (pos_ < body_.size() && !std::isspace(static_cast<unsigned char>(body_[pos_]))) ++pos_;
      NGDF_CHECK_INPUT(pos_ > begin, name_ << ": PLY data ends before the header's elements do");
      return ParseNumber(body_.substr(begin, pos_ - begin), name_ + ": PLY value");
    }
    const size_t size = size_t(ScalarSize(type));
    NGDF_CHECK_INPUT(pos_ + size <= body_.size(), name_ << ": PLY data ends before the header's elements do");
    const double value = DecodeScalar(body_.data() + pos_, type,
                                      (format_ == PlyFormat::kBig) == (std::endian::native == std::endian::little));
    pos_ += size;
    return value;
  }

 private:
  std::string_view body_;
  PlyFormat format_;
  std::string name_;
  size_t pos_ = 0;
};

void ReadPlyElement(const PlyElement& element, PlyCursor& cursor, PointSink* sink, const std::string& name) {
  int xyz[3] = {-1, -1, -1};
  for (size_t p = 0; p < element.properties.size(); ++p)
    for (int axis = 0; axis < 3; ++axis)
      if (!element.properties[p].list && element.properties[p].name == std::string(1, char('x' + axis)))
        xyz[axis] = int(p);
  if (sink)
    for (int axis = 0; axis < 3; ++axis)
      NGDF_CHECK_INPUT(xyz[axis] >= 0,
                       name << ": PLY vertex element has no scalar property '" << char('x' + axis) << "'");
  for (int64_t i = 0; i < element.count; ++i) {
    double v[3] = {0, 0, 0};
    for (size_t p = 0; p < element.properties.size(); ++p) {
      const PlyProperty& property = element.properties[p];
      if (property.list) {
        const double n = cursor.Next(property.count_type);
        NGDF_CHECK_INPUT(n >= 0 && n <= 1 << 20, name << ": PLY list of " << n << " entries (expected 0..2^20)");
        for (int64_t k = 0; k < int64_t(n); ++k) cursor.Next(property.type);
        continue;
      }
      const double value = cursor.Next(property.type);
      for (int axis = 0; axis < 3; ++axis)
        if (int(p) == xyz[axis]) v[axis] = value;
    }
    if (sink) sink->Add(v[0], v[1], v[2]);
  }
}

LoadedCloud ParsePly(std::string_view bytes, const std::string& name) {
  size_t pos = 0;
  std::string_view line;
  NGDF_CHECK_INPUT(NextLine(bytes, pos, line) && Tokens(line).size() == 1 && Tokens(line)[0] == "ply",
                   name << ": not a PLY file (no 'ply' first line)");
  std::vector<PlyElement> elements;
  PlyFormat format = PlyFormat::kAscii;
  bool have_format = false;
  for (;;) {
    NGDF_CHECK_INPUT(NextLine(bytes, pos, line), name << ": PLY header ends before end_header");
    const auto t = Tokens(line);
    if (t.empty()) continue;
    if (t[0] == "end_header") break;
    ApplyPlyLine(t, elements, format, have_format, name);
  }
  NGDF_CHECK_INPUT(have_format, name << ": PLY header has no format line");
  PlyCursor cursor(bytes.substr(pos), format, name);
  PointSink sink;
  for (const PlyElement& element : elements) {
    const bool vertex = element.name == "vertex";
    ReadPlyElement(element, cursor, vertex ? &sink : nullptr, name);
    if (vertex) return sink.Finish();
  }
  throw InputError(name + ": PLY header has no vertex element");
}

}  // namespace

LoadedCloud ParsePointCloud(std::string_view bytes, CloudFileFormat format, const std::string& name) {
  return format == CloudFileFormat::kPcd ? ParsePcd(bytes, name) : ParsePly(bytes, name);
}

LoadedCloud LoadPointCloud(const std::filesystem::path& path) {
  const std::string extension = path.extension().string();
  NGDF_CHECK_INPUT(extension == ".pcd" || extension == ".ply", path.string()
                                                                   << ": a point cloud file needs a .pcd or .ply name");
  std::error_code error;
  const auto size = std::filesystem::file_size(path, error);
  NGDF_CHECK_INPUT(!error, path.string() << ": cannot read the point cloud (" << error.message() << ")");
  NGDF_CHECK_INPUT(size <= kMaxCloudFileBytes, path.string() << ": " << size << " bytes, more than the "
                                                             << kMaxCloudFileBytes << " a point cloud file may have");
  const std::string bytes = ReadFileToString(path);
  return ParsePointCloud(bytes, extension == ".pcd" ? CloudFileFormat::kPcd : CloudFileFormat::kPly, path.string());
}

}  // namespace ngdf
