#include "lvi/io/pcd.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <fstream>

#include "binary_fields.hpp"
#include "text.hpp"

namespace lvi::io {

using detail::FieldType;
using detail::PointAttr;

namespace {

struct PcdField {
  std::string name;
  int size = 4;
  char type = 'F';
  int count = 1;
  FieldType ftype = FieldType::kInvalid;
  PointAttr attr = PointAttr::kOther;
};

FieldType pcdType(char type, int size) {
  if (type == 'F' && size == 4) return FieldType::kF32;
  if (type == 'F' && size == 8) return FieldType::kF64;
  if (type == 'U' && size == 1) return FieldType::kU8;
  if (type == 'U' && size == 2) return FieldType::kU16;
  if (type == 'U' && size == 4) return FieldType::kU32;
  if (type == 'I' && size == 1) return FieldType::kI8;
  if (type == 'I' && size == 2) return FieldType::kI16;
  if (type == 'I' && size == 4) return FieldType::kI32;
  return FieldType::kInvalid;
}

// LZF decompression (the format of liblzf, which PCL uses for binary_compressed): a control byte
// c < 32 starts a literal run of c + 1 bytes; otherwise a back reference of length (c >> 5) + 2
// (7 + next byte + 2 when c >> 5 == 7) at distance ((c & 31) << 8) + next byte + 1.
bool lzfDecompress(const unsigned char* in, std::size_t in_len, unsigned char* out, std::size_t out_len) {
  std::size_t ip = 0;
  std::size_t op = 0;
  while (ip < in_len) {
    const unsigned int ctrl = in[ip++];
    if (ctrl < 32) {
      const std::size_t n = ctrl + 1;
      if (ip + n > in_len || op + n > out_len) return false;
      std::memcpy(out + op, in + ip, n);
      ip += n;
      op += n;
    } else {
      std::size_t len = ctrl >> 5;
      if (len == 7) {
        if (ip >= in_len) return false;
        len += in[ip++];
      }
      if (ip >= in_len) return false;
      const std::size_t dist = ((ctrl & 0x1fu) << 8) + in[ip++] + 1;
      len += 2;
      if (dist > op || op + len > out_len) return false;
      for (std::size_t k = 0; k < len; ++k, ++op) out[op] = out[op - dist];  // may overlap
    }
  }
  return op == out_len;
}

}  // namespace

Expected<PointCloud> readPcd(const std::filesystem::path& path, CloudReadStats* stats) {
  if (!detail::hostIsLittleEndian()) return Status::Unsupported("readPcd: big-endian hosts are not supported");
  auto file = detail::readBinaryFile(path);
  if (!file) return file.status();
  const std::vector<char>& buf = *file;
  const std::string name = path.string();

  detail::BufferLines lines(buf);
  auto nextLine = [&lines](std::string_view& line) { return lines.next(line); };

  std::vector<PcdField> fields;
  std::vector<std::string_view> sizes, types, counts;
  std::int64_t width = -1, height = 1, points = -1;
  std::string data_kind;
  double stamp = 0.0;
  std::string_view line;
  while (data_kind.empty() && nextLine(line)) {
    const std::string_view t = detail::trim(line);
    if (t.empty()) continue;
    const auto f = detail::splitWhitespace(t);
    const std::string here = detail::where(path, lines.line_no);
    if (t.front() == '#') {
      if (f.size() >= 3 && f[1] == "stamp") {
        double s = 0.0;
        if (detail::parseDouble(f[2], s) && std::isfinite(s)) stamp = s;
      }
      continue;
    }
    const std::string_view key = f[0];
    if (key == "VERSION" || key == "VIEWPOINT") continue;
    if (key == "FIELDS" || key == "COLUMNS") {
      fields.clear();
      for (std::size_t i = 1; i < f.size(); ++i) {
        PcdField pf;
        pf.name = std::string(f[i]);
        pf.attr = detail::attrFromName(f[i]);
        fields.push_back(pf);
      }
    } else if (key == "SIZE") {
      sizes.assign(f.begin() + 1, f.end());
    } else if (key == "TYPE") {
      types.assign(f.begin() + 1, f.end());
    } else if (key == "COUNT") {
      counts.assign(f.begin() + 1, f.end());
    } else if (key == "WIDTH" || key == "HEIGHT" || key == "POINTS") {
      std::int64_t v = 0;
      if (f.size() != 2 || !detail::parseInt64(f[1], v) || v < 0 || v > (std::int64_t{1} << 40))
        return Status::ParseError(here + ": bad " + std::string(key) + " line");
      (key == "WIDTH" ? width : key == "HEIGHT" ? height : points) = v;
    } else if (key == "DATA") {
      if (f.size() != 2) return Status::ParseError(here + ": expected 'DATA ascii|binary|binary_compressed'");
      data_kind = std::string(f[1]);
    } else {
      return Status::ParseError(here + ": unknown header keyword '" + std::string(key) + "'");
    }
  }
  if (data_kind.empty()) return Status::ParseError(name + ": header has no DATA line");
  if (fields.empty()) return Status::ParseError(name + ": header has no FIELDS line");
  if (sizes.size() != fields.size() || types.size() != fields.size() ||
      (!counts.empty() && counts.size() != fields.size()))
    return Status::ParseError(name + ": FIELDS, SIZE, TYPE and COUNT have different lengths");
  bool has_xyz[3] = {false, false, false};
  std::size_t record = 0;
  for (std::size_t i = 0; i < fields.size(); ++i) {
    std::int64_t s = 0, c = 1;
    if (!detail::parseInt64(sizes[i], s) || types[i].size() != 1 ||
        (!counts.empty() && (!detail::parseInt64(counts[i], c) || c < 1)))
      return Status::ParseError(name + ": bad SIZE/TYPE/COUNT for field '" + fields[i].name + "'");
    if ((s != 1 && s != 2 && s != 4 && s != 8) || c > 4096)
      return Status::ParseError(name + ": field '" + fields[i].name + "' has SIZE " + std::to_string(s) +
                                " COUNT " + std::to_string(c) + " (SIZE must be 1, 2, 4 or 8)");
    fields[i].size = static_cast<int>(s);
    fields[i].type = types[i][0];
    fields[i].count = static_cast<int>(c);
    fields[i].ftype = pcdType(fields[i].type, fields[i].size);
    if (fields[i].ftype == FieldType::kInvalid && fields[i].attr != PointAttr::kOther)
      return Status::Unsupported(name + ": field '" + fields[i].name + "' has TYPE " +
                                 std::string(1, fields[i].type) + " SIZE " + std::to_string(s));
    if (fields[i].count != 1) fields[i].attr = PointAttr::kOther;  // skip multi-count fields
    if (fields[i].attr <= PointAttr::kZ) has_xyz[static_cast<int>(fields[i].attr)] = true;
    record += static_cast<std::size_t>(s * c);
  }
  if (!has_xyz[0] || !has_xyz[1] || !has_xyz[2])
    return Status::ParseError(name + ": FIELDS lacks one of x, y, z");
  if (points < 0) points = width >= 0 ? width * height : -1;
  if (points < 0) return Status::ParseError(name + ": header has neither POINTS nor WIDTH");
  const auto n = static_cast<std::size_t>(points);

  PointCloud cloud;
  cloud.stamp = stamp;
  // Never trust a header's count for an allocation: every point takes at least 2 bytes (ascii)
  // or one record.
  cloud.reserve(std::min(n, (buf.size() - lines.pos) / 2 + 1));
  CloudReadStats st;
  st.points_in_file = n;
  double vals[6];
  auto emit = [&]() {
    LidarPoint pt;
    pt.p = Eigen::Vector3f(static_cast<float>(vals[0]), static_cast<float>(vals[1]), static_cast<float>(vals[2]));
    pt.intensity = static_cast<float>(vals[3]);
    pt.time = static_cast<float>(vals[4]);
    pt.ring = static_cast<std::uint16_t>(vals[5] >= 0.0 && vals[5] < 65536.0 ? vals[5] : 0.0);
    if (pt.isFinite()) cloud.push_back(pt);
    else ++st.dropped_non_finite;
  };

  if (data_kind == "ascii") {
    for (std::size_t i = 0; i < n; ++i) {
      if (!nextLine(line))
        return Status::DataLoss(name + ": file ends after " + std::to_string(i) + " of " +
                                std::to_string(n) + " points");
      const auto f = detail::splitWhitespace(line);
      std::size_t col = 0;
      std::fill(vals, vals + 6, 0.0);
      for (const auto& fld : fields) {
        if (col + static_cast<std::size_t>(fld.count) > f.size())
          return Status::ParseError(detail::where(path, lines.line_no) + ": too few values");
        if (fld.attr != PointAttr::kOther) {
          double x = 0.0;
          if (!detail::parseDouble(f[col], x))
            return Status::ParseError(detail::where(path, lines.line_no) + ": '" + std::string(f[col]) +
                                      "' is not a number");
          vals[static_cast<int>(fld.attr)] = x;
        }
        col += static_cast<std::size_t>(fld.count);
      }
      emit();
    }
  } else if (data_kind == "binary") {
    if ((buf.size() - lines.pos) / record < n)
      return Status::DataLoss(name + ": binary data truncated: " + std::to_string(n) + " points of " +
                              std::to_string(record) + " bytes need " + std::to_string(n * record) +
                              " bytes, " + std::to_string(buf.size() - lines.pos) + " present");
    for (std::size_t i = 0; i < n; ++i) {
      const char* rec = buf.data() + lines.pos + i * record;
      std::size_t o = 0;
      std::fill(vals, vals + 6, 0.0);
      for (const auto& fld : fields) {
        if (fld.attr != PointAttr::kOther) vals[static_cast<int>(fld.attr)] = detail::readField(rec + o, fld.ftype);
        o += static_cast<std::size_t>(fld.size * fld.count);
      }
      emit();
    }
  } else if (data_kind == "binary_compressed") {
    if (buf.size() - lines.pos < 8) return Status::DataLoss(name + ": binary_compressed data truncated (no sizes)");
    std::uint32_t csize = 0, usize = 0;
    std::memcpy(&csize, buf.data() + lines.pos, 4);
    std::memcpy(&usize, buf.data() + lines.pos + 4, 4);
    if (buf.size() - lines.pos - 8 < csize)
      return Status::DataLoss(name + ": binary_compressed data truncated: " + std::to_string(csize) +
                              " compressed bytes announced, " + std::to_string(buf.size() - lines.pos - 8) + " present");
    // LZF expands at most ~88x (a 3-byte reference copies up to 264 bytes).
    if (static_cast<std::uint64_t>(usize) > 100ull * csize + 64)
      return Status::DataLoss(name + ": binary_compressed sizes are inconsistent (" + std::to_string(csize) +
                              " compressed bytes cannot hold " + std::to_string(usize) + ")");
    if (n > usize || usize != n * record)
      return Status::ParseError(name + ": binary_compressed uncompressed size " + std::to_string(usize) +
                                " != points x record size " + std::to_string(n * record));
    std::vector<unsigned char> raw(usize);
    if (!lzfDecompress(reinterpret_cast<const unsigned char*>(buf.data() + lines.pos + 8), csize, raw.data(), usize))
      return Status::DataLoss(name + ": binary_compressed data is corrupt (LZF decoding failed)");
    // Field-major layout: all points' values of field 0, then field 1, ...
    std::vector<std::size_t> field_off(fields.size());
    std::size_t o = 0;
    for (std::size_t k = 0; k < fields.size(); ++k) {
      field_off[k] = o;
      o += n * static_cast<std::size_t>(fields[k].size * fields[k].count);
    }
    for (std::size_t i = 0; i < n; ++i) {
      std::fill(vals, vals + 6, 0.0);
      for (std::size_t k = 0; k < fields.size(); ++k) {
        const auto& fld = fields[k];
        if (fld.attr == PointAttr::kOther) continue;
        const char* p = reinterpret_cast<const char*>(raw.data()) + field_off[k] +
                        i * static_cast<std::size_t>(fld.size * fld.count);
        vals[static_cast<int>(fld.attr)] = detail::readField(p, fld.ftype);
      }
      emit();
    }
  } else {
    return Status::Unsupported(name + ": DATA '" + data_kind + "' is not one of ascii, binary, binary_compressed");
  }
  if (stats != nullptr) *stats = st;
  return cloud;
}

Status writePcd(const std::filesystem::path& path, const PointCloud& cloud, const PcdWriteOptions& options) {
  if (!detail::hostIsLittleEndian()) return Status::Unsupported("writePcd: big-endian hosts are not supported");
  const bool binary = options.encoding != PcdEncoding::kAscii;
  std::ofstream out;
  LVI_RETURN_IF_ERROR(detail::openForWrite(path, out, binary));
  const std::size_t n = cloud.size();
  out << "# .PCD v0.7 - Point Cloud Data file format (written by lvi_slam)\n"
      << "# stamp " << detail::fmt(cloud.stamp) << "\n"
      << "VERSION 0.7\nFIELDS x y z intensity" << (options.with_time ? " time" : "")
      << (options.with_ring ? " ring" : "") << "\nSIZE 4 4 4 4" << (options.with_time ? " 4" : "")
      << (options.with_ring ? " 2" : "") << "\nTYPE F F F F" << (options.with_time ? " F" : "")
      << (options.with_ring ? " U" : "") << "\nCOUNT 1 1 1 1" << (options.with_time ? " 1" : "")
      << (options.with_ring ? " 1" : "") << "\nWIDTH " << n << "\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS "
      << n << "\nDATA "
      << (options.encoding == PcdEncoding::kAscii ? "ascii"
          : options.encoding == PcdEncoding::kBinary ? "binary" : "binary_compressed")
      << "\n";
  if (options.encoding == PcdEncoding::kAscii) {
    for (const auto& pt : cloud) {
      out << detail::fmt(pt.p.x(), 9) << ' ' << detail::fmt(pt.p.y(), 9) << ' ' << detail::fmt(pt.p.z(), 9)
          << ' ' << detail::fmt(pt.intensity, 9);
      if (options.with_time) out << ' ' << detail::fmt(pt.time, 9);
      if (options.with_ring) out << ' ' << pt.ring;
      out << '\n';
    }
    return detail::checkWritten(path, out);
  }
  std::vector<char> data;
  auto put = [&data](const void* p, std::size_t k) {
    const char* c = static_cast<const char*>(p);
    data.insert(data.end(), c, c + k);
  };
  if (options.encoding == PcdEncoding::kBinary) {
    for (const auto& pt : cloud) {
      put(pt.p.data(), 12);
      put(&pt.intensity, 4);
      if (options.with_time) put(&pt.time, 4);
      if (options.with_ring) put(&pt.ring, 2);
    }
    out.write(data.data(), static_cast<std::streamsize>(data.size()));
    return detail::checkWritten(path, out);
  }
  // binary_compressed: field-major, then LZF literal runs (<= 32 bytes each).
  for (const auto& pt : cloud) put(&pt.p.x(), 4);
  for (const auto& pt : cloud) put(&pt.p.y(), 4);
  for (const auto& pt : cloud) put(&pt.p.z(), 4);
  for (const auto& pt : cloud) put(&pt.intensity, 4);
  if (options.with_time) for (const auto& pt : cloud) put(&pt.time, 4);
  if (options.with_ring) for (const auto& pt : cloud) put(&pt.ring, 2);
  std::vector<char> lzf;
  lzf.reserve(data.size() + data.size() / 32 + 1);
  for (std::size_t i = 0; i < data.size(); i += 32) {
    const std::size_t k = std::min<std::size_t>(32, data.size() - i);
    lzf.push_back(static_cast<char>(k - 1));
    lzf.insert(lzf.end(), data.begin() + static_cast<std::ptrdiff_t>(i),
               data.begin() + static_cast<std::ptrdiff_t>(i + k));
  }
  const auto csize = static_cast<std::uint32_t>(lzf.size());
  const auto usize = static_cast<std::uint32_t>(data.size());
  out.write(reinterpret_cast<const char*>(&csize), 4);
  out.write(reinterpret_cast<const char*>(&usize), 4);
  out.write(lzf.data(), static_cast<std::streamsize>(lzf.size()));
  return detail::checkWritten(path, out);
}

}  // namespace lvi::io
