#include "lvi/io/ply.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <fstream>
#include <sstream>

#include "binary_fields.hpp"
#include "text.hpp"

namespace lvi::io {

using detail::FieldType;
using detail::PointAttr;

namespace {

FieldType plyType(std::string_view s) {
  if (s == "char" || s == "int8") return FieldType::kI8;
  if (s == "uchar" || s == "uint8") return FieldType::kU8;
  if (s == "short" || s == "int16") return FieldType::kI16;
  if (s == "ushort" || s == "uint16") return FieldType::kU16;
  if (s == "int" || s == "int32") return FieldType::kI32;
  if (s == "uint" || s == "uint32") return FieldType::kU32;
  if (s == "float" || s == "float32") return FieldType::kF32;
  if (s == "double" || s == "float64") return FieldType::kF64;
  return FieldType::kInvalid;
}

struct PlyProperty {
  std::string name;
  FieldType type = FieldType::kInvalid;
  bool is_list = false;
  FieldType count_type = FieldType::kInvalid;
};

struct PlyElement {
  std::string name;
  std::size_t count = 0;
  std::vector<PlyProperty> props;
  bool fixedSize() const {
    for (const auto& p : props)
      if (p.is_list) return false;
    return true;
  }
  std::size_t stride() const {
    std::size_t s = 0;
    for (const auto& p : props) s += static_cast<std::size_t>(detail::fieldSize(p.type));
    return s;
  }
};

// Builds a point from attribute values; returns false when it is not finite.
bool makePoint(const double* vals, LidarPoint& pt) {
  pt.p = Eigen::Vector3f(static_cast<float>(vals[0]), static_cast<float>(vals[1]),
                         static_cast<float>(vals[2]));
  pt.intensity = static_cast<float>(vals[3]);
  pt.time = static_cast<float>(vals[4]);
  pt.ring = static_cast<std::uint16_t>(vals[5] >= 0.0 && vals[5] < 65536.0 ? vals[5] : 0.0);
  return pt.isFinite();
}

}  // namespace

Expected<PointCloud> readPly(const std::filesystem::path& path, CloudReadStats* stats) {
  if (!detail::hostIsLittleEndian()) return Status::Unsupported("readPly: big-endian hosts are not supported");
  auto file = detail::readBinaryFile(path);
  if (!file) return file.status();
  const std::vector<char>& buf = *file;
  const std::string name = path.string();

  // Header: text lines up to and including "end_header".
  detail::BufferLines lines(buf);
  auto nextLine = [&lines](std::string_view& line) { return lines.next(line); };
  std::string_view line;
  if (!nextLine(line) || detail::trim(line) != "ply")
    return Status::ParseError(name + ":1: not a PLY file (first line is not 'ply')");
  bool ascii = false;
  bool have_format = false;
  double stamp = 0.0;
  std::vector<PlyElement> elements;
  bool ended = false;
  while (nextLine(line)) {
    const auto f = detail::splitWhitespace(line);
    if (f.empty()) continue;
    const std::string here = detail::where(path, lines.line_no);
    if (f[0] == "format") {
      if (f.size() < 2) return Status::ParseError(here + ": 'format' without a value");
      if (f[1] == "ascii") ascii = true;
      else if (f[1] == "binary_little_endian") ascii = false;
      else if (f[1] == "binary_big_endian")
        return Status::Unsupported(here + ": binary_big_endian PLY is not supported (convert to little endian or ascii)");
      else return Status::ParseError(here + ": unknown PLY format '" + std::string(f[1]) + "'");
      have_format = true;
    } else if (f[0] == "comment") {
      if (f.size() >= 3 && f[1] == "stamp") {
        double s = 0.0;
        if (detail::parseDouble(f[2], s) && std::isfinite(s)) stamp = s;
      }
    } else if (f[0] == "obj_info") {
      continue;
    } else if (f[0] == "element") {
      if (f.size() != 3) return Status::ParseError(here + ": expected 'element <name> <count>'");
      std::int64_t n = 0;
      if (!detail::parseInt64(f[2], n) || n < 0 || n > (std::int64_t{1} << 40))
        return Status::ParseError(here + ": bad element count '" + std::string(f[2]) + "'");
      elements.push_back({std::string(f[1]), static_cast<std::size_t>(n), {}});
    } else if (f[0] == "property") {
      if (elements.empty()) return Status::ParseError(here + ": 'property' before any 'element'");
      PlyProperty p;
      if (f.size() == 5 && f[1] == "list") {
        p.is_list = true;
        p.count_type = plyType(f[2]);
        p.type = plyType(f[3]);
        p.name = std::string(f[4]);
        if (p.count_type == FieldType::kInvalid || p.type == FieldType::kInvalid)
          return Status::ParseError(here + ": unknown list property type");
      } else if (f.size() == 3) {
        p.type = plyType(f[1]);
        p.name = std::string(f[2]);
        if (p.type == FieldType::kInvalid)
          return Status::ParseError(here + ": unknown property type '" + std::string(f[1]) + "'");
      } else {
        return Status::ParseError(here + ": expected 'property <type> <name>'");
      }
      elements.back().props.push_back(p);
    } else if (f[0] == "end_header") {
      ended = true;
      break;
    } else {
      return Status::ParseError(here + ": unknown header keyword '" + std::string(f[0]) + "'");
    }
  }
  if (!ended) return Status::ParseError(name + ": header has no 'end_header' line");
  if (!have_format) return Status::ParseError(name + ": header has no 'format' line");

  std::size_t vi = elements.size();
  for (std::size_t i = 0; i < elements.size(); ++i)
    if (elements[i].name == "vertex") { vi = i; break; }
  if (vi == elements.size()) return Status::ParseError(name + ": no 'element vertex' in the header");
  const PlyElement& vertex = elements[vi];
  std::vector<PointAttr> attr(vertex.props.size());
  bool has_xyz[3] = {false, false, false};
  for (std::size_t k = 0; k < vertex.props.size(); ++k) {
    attr[k] = detail::attrFromName(vertex.props[k].name);
    if (attr[k] <= PointAttr::kZ) has_xyz[static_cast<int>(attr[k])] = true;
    if (vertex.props[k].is_list)
      return Status::Unsupported(name + ": list property '" + vertex.props[k].name + "' in vertex element");
  }
  if (!has_xyz[0] || !has_xyz[1] || !has_xyz[2])
    return Status::ParseError(name + ": vertex element lacks one of the properties x, y, z");

  PointCloud cloud;
  cloud.stamp = stamp;
  // Never trust a header's count for an allocation: every vertex takes at least 2 bytes.
  cloud.reserve(std::min(vertex.count, (buf.size() - lines.pos) / 2 + 1));
  CloudReadStats st;
  st.points_in_file = vertex.count;
  double vals[6];

  if (ascii) {
    // Skip the lines of elements before the vertex element.
    for (std::size_t e = 0; e < vi; ++e)
      for (std::size_t i = 0; i < elements[e].count; ++i)
        if (!nextLine(line))
          return Status::DataLoss(name + ": file ends inside element '" + elements[e].name + "'");
    std::vector<double> v;
    for (std::size_t i = 0; i < vertex.count; ++i) {
      if (!nextLine(line))
        return Status::DataLoss(name + ": file ends after " + std::to_string(i) + " of " +
                                std::to_string(vertex.count) + " vertices");
      const auto f = detail::splitWhitespace(line);
      if (f.size() < vertex.props.size())
        return Status::ParseError(detail::where(path, lines.line_no) + ": expected " +
                                  std::to_string(vertex.props.size()) + " values, got " +
                                  std::to_string(f.size()));
      std::fill(vals, vals + 6, 0.0);
      for (std::size_t k = 0; k < vertex.props.size(); ++k) {
        if (attr[k] == PointAttr::kOther) continue;
        double x = 0.0;
        if (!detail::parseDouble(f[k], x))
          return Status::ParseError(detail::where(path, lines.line_no) + ": '" + std::string(f[k]) +
                                    "' is not a number");
        vals[static_cast<int>(attr[k])] = x;
      }
      LidarPoint pt;
      if (makePoint(vals, pt)) cloud.push_back(pt);
      else ++st.dropped_non_finite;
    }
  } else {
    std::size_t off = lines.pos;
    for (std::size_t e = 0; e < vi; ++e) {
      if (!elements[e].fixedSize())
        return Status::Unsupported(name + ": binary element '" + elements[e].name +
                                   "' with list properties before the vertex element");
      const std::size_t st_e = elements[e].stride();
      if (st_e > 0 && elements[e].count > (buf.size() - std::min(off, buf.size())) / st_e)
        return Status::DataLoss(name + ": binary data truncated inside element '" + elements[e].name + "'");
      off += elements[e].count * st_e;
    }
    const std::size_t stride = vertex.stride();
    if (off > buf.size() || (buf.size() - off) / stride < vertex.count)
      return Status::DataLoss(name + ": binary data truncated: " + std::to_string(vertex.count) +
                              " vertices of " + std::to_string(stride) + " bytes need " +
                              std::to_string(vertex.count * stride) + " bytes, " +
                              std::to_string(buf.size() > off ? buf.size() - off : 0) + " present");
    std::vector<std::size_t> offs(vertex.props.size());
    std::size_t o = 0;
    for (std::size_t k = 0; k < vertex.props.size(); ++k) {
      offs[k] = o;
      o += static_cast<std::size_t>(detail::fieldSize(vertex.props[k].type));
    }
    for (std::size_t i = 0; i < vertex.count; ++i) {
      const char* rec = buf.data() + off + i * stride;
      std::fill(vals, vals + 6, 0.0);
      for (std::size_t k = 0; k < vertex.props.size(); ++k)
        if (attr[k] != PointAttr::kOther)
          vals[static_cast<int>(attr[k])] = detail::readField(rec + offs[k], vertex.props[k].type);
      LidarPoint pt;
      if (makePoint(vals, pt)) cloud.push_back(pt);
      else ++st.dropped_non_finite;
    }
  }
  if (stats != nullptr) *stats = st;
  return cloud;
}

Status writePly(const std::filesystem::path& path, const PointCloud& cloud,
                const PlyWriteOptions& options) {
  if (!detail::hostIsLittleEndian()) return Status::Unsupported("writePly: big-endian hosts are not supported");
  std::ofstream out;
  LVI_RETURN_IF_ERROR(detail::openForWrite(path, out, options.binary));
  out << "ply\nformat " << (options.binary ? "binary_little_endian" : "ascii") << " 1.0\n"
      << "comment written by lvi_slam\n"
      << "comment stamp " << detail::fmt(cloud.stamp) << "\n"
      << "element vertex " << cloud.size() << "\n"
      << "property float x\nproperty float y\nproperty float z\nproperty float intensity\n";
  if (options.with_time) out << "property float time\n";
  if (options.with_ring) out << "property ushort ring\n";
  out << "end_header\n";
  if (options.binary) {
    std::vector<char> rec;
    for (const auto& pt : cloud) {
      rec.clear();
      auto put = [&rec](const void* p, std::size_t n) {
        const char* c = static_cast<const char*>(p);
        rec.insert(rec.end(), c, c + n);
      };
      put(pt.p.data(), 12);
      put(&pt.intensity, 4);
      if (options.with_time) put(&pt.time, 4);
      if (options.with_ring) put(&pt.ring, 2);
      out.write(rec.data(), static_cast<std::streamsize>(rec.size()));
    }
  } else {
    for (const auto& pt : cloud) {
      out << detail::fmt(pt.p.x(), 9) << ' ' << detail::fmt(pt.p.y(), 9) << ' '
          << detail::fmt(pt.p.z(), 9) << ' ' << detail::fmt(pt.intensity, 9);
      if (options.with_time) out << ' ' << detail::fmt(pt.time, 9);
      if (options.with_ring) out << ' ' << pt.ring;
      out << '\n';
    }
  }
  return detail::checkWritten(path, out);
}

}  // namespace lvi::io
