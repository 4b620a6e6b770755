// Internal helpers of lvi::io: line reading, locale-independent number parsing, "file:line"
// messages. Not installed; used by the readers in src/io only.
#pragma once

#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>
#include <string>
#include <string_view>
#include <vector>

#include "lvi/core/expected.hpp"
#include "lvi/core/status.hpp"

namespace lvi::io::detail {

inline std::string where(const std::filesystem::path& file, std::size_t line) {
  return file.string() + ":" + std::to_string(line);
}

inline std::string_view trim(std::string_view s) {
  std::size_t b = 0;
  std::size_t e = s.size();
  while (b < e && (s[b] == ' ' || s[b] == '\t' || s[b] == '\r' || s[b] == '\n')) ++b;
  while (e > b && (s[e - 1] == ' ' || s[e - 1] == '\t' || s[e - 1] == '\r' || s[e - 1] == '\n')) --e;
  return s.substr(b, e - b);
}

inline bool startsWith(std::string_view s, std::string_view prefix) {
  return s.size() >= prefix.size() && s.substr(0, prefix.size()) == prefix;
}

// Parses the whole of `s` (after trimming) as a double; accepts a leading '+', scientific
// notation, "nan"/"inf" (callers check finiteness). Locale-independent (std::from_chars).
inline bool parseDouble(std::string_view s, double& out) {
  s = trim(s);
  if (!s.empty() && s.front() == '+') s.remove_prefix(1);
  if (s.empty()) return false;
  const auto res = std::from_chars(s.data(), s.data() + s.size(), out);
  return res.ec == std::errc() && res.ptr == s.data() + s.size();
}

inline bool parseInt64(std::string_view s, std::int64_t& out) {
  s = trim(s);
  if (!s.empty() && s.front() == '+') s.remove_prefix(1);
  if (s.empty()) return false;
  const auto res = std::from_chars(s.data(), s.data() + s.size(), out);
  return res.ec == std::errc() && res.ptr == s.data() + s.size();
}

// A timestamp in integer nanoseconds, also accepting the spreadsheet-damaged form
// "1.40363657975856E+018" (parsed as a double, so about 10 us resolution). Returns seconds.
inline bool parseNanosecondsToSeconds(std::string_view s, double& seconds) {
  std::int64_t ns = 0;
  if (parseInt64(s, ns)) {
    // Split so that the integer second part stays exact.
    const std::int64_t sec = ns / 1000000000LL;
    const std::int64_t rem = ns % 1000000000LL;
    seconds = static_cast<double>(sec) + static_cast<double>(rem) * 1e-9;
    return true;
  }
  double v = 0.0;
  if (!parseDouble(s, v) || !std::isfinite(v)) return false;
  seconds = v * 1e-9;
  return true;
}

// Seconds → integer nanoseconds (rounded to nearest). int64 nanoseconds span only
// ±9223372036 s (the years 1677-2262) while a parsed stamp may reach the year 9999, so, as in
// formatKittiTimestamp, out-of-range stamps are clamped: to INT64_MAX / INT64_MIN ns; NaN gives 0.
// (A writer that requires increasing stamps then rejects the second clamped stamp.)
inline std::int64_t secondsToNanoseconds(double seconds) {
  constexpr double kMaxWholeSeconds = 9223372036.0;  // floor(INT64_MAX / 1e9)
  if (std::isnan(seconds)) return 0;
  if (!(seconds < kMaxWholeSeconds)) return std::numeric_limits<std::int64_t>::max();
  if (!(seconds >= -kMaxWholeSeconds)) return std::numeric_limits<std::int64_t>::min();
  // |sec| <= 9223372036 and 0 <= ns <= 1e9: the sum stays inside int64.
  const double sec = std::floor(seconds);
  const auto ns = static_cast<std::int64_t>(std::llround((seconds - sec) * 1e9));
  return static_cast<std::int64_t>(sec) * 1000000000LL + ns;
}

// Splits on any of `delims`; empty fields are kept (",,," gives four empty fields). When
// `collapse` is true, runs of delimiters count as one and empty fields are dropped (whitespace
// separated files).
inline std::vector<std::string_view> split(std::string_view s, std::string_view delims,
                                           bool collapse) {
  std::vector<std::string_view> out;
  std::size_t start = 0;
  for (std::size_t i = 0; i <= s.size(); ++i) {
    if (i == s.size() || delims.find(s[i]) != std::string_view::npos) {
      std::string_view f = trim(s.substr(start, i - start));
      if (!collapse || !f.empty()) out.push_back(f);
      start = i + 1;
    }
  }
  return out;
}

inline std::vector<std::string_view> splitWhitespace(std::string_view s) {
  return split(s, " \t\r\n", true);
}

// Parses every field as a finite double. On failure `bad` holds the index of the bad field.
inline bool parseDoubles(const std::vector<std::string_view>& fields, std::vector<double>& out,
                         std::size_t* bad = nullptr, bool require_finite = true) {
  out.resize(fields.size());
  for (std::size_t i = 0; i < fields.size(); ++i) {
    if (!parseDouble(fields[i], out[i]) || (require_finite && !std::isfinite(out[i]))) {
      if (bad != nullptr) *bad = i;
      return false;
    }
  }
  return true;
}

// Reads a text file line by line, counting lines from 1, stripping '\r'.
class LineReader {
 public:
  Status open(const std::filesystem::path& path) {
    path_ = path;
    in_.open(path, std::ios::in | std::ios::binary);
    if (!in_) {
      if (!std::filesystem::exists(path)) return Status::NotFound(path.string() + ": no such file");
      return Status::IoError(path.string() + ": cannot open for reading");
    }
    line_number_ = 0;
    return Status::Ok();
  }
  bool next(std::string& line) {
    if (!std::getline(in_, line)) return false;
    ++line_number_;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    return true;
  }
  std::size_t lineNumber() const { return line_number_; }
  const std::filesystem::path& path() const { return path_; }
  std::string where() const { return detail::where(path_, line_number_); }
  bool bad() const { return in_.bad(); }

 private:
  std::filesystem::path path_;
  std::ifstream in_;
  std::size_t line_number_ = 0;
};

// Whole file into memory (binary).
inline Expected<std::vector<char>> readBinaryFile(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary | std::ios::ate);
  if (!in) {
    if (!std::filesystem::exists(path)) return Status::NotFound(path.string() + ": no such file");
    return Status::IoError(path.string() + ": cannot open for reading");
  }
  const std::streamoff size = in.tellg();
  if (size < 0) return Status::IoError(path.string() + ": cannot determine the file size");
  std::vector<char> buf(static_cast<std::size_t>(size));
  in.seekg(0);
  if (size > 0 && !in.read(buf.data(), size)) return Status::IoError(path.string() + ": read failed");
  return buf;
}

// The lines of a file held in memory (readBinaryFile), for formats with a text header before
// text or binary data (PLY, PCD): next() returns the following line without its '\n' (and a
// trailing '\r'); `pos` is then the first byte after it, where binary data would start.
struct BufferLines {
  explicit BufferLines(const std::vector<char>& buffer) : buf(buffer) {}
  bool next(std::string_view& line) {
    if (pos >= buf.size()) return false;
    std::size_t e = pos;
    while (e < buf.size() && buf[e] != '\n') ++e;
    line = std::string_view(buf.data() + pos, e - pos);
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    pos = e < buf.size() ? e + 1 : e;
    ++line_no;
    return true;
  }
  const std::vector<char>& buf;
  std::size_t pos = 0;      // first byte not yet returned
  std::size_t line_no = 0;  // 1-based number of the line last returned
};

// printf-style number formatting without iostream locale issues.
inline std::string fmt(double v, int digits = 17) {
  char buf[64];
  std::snprintf(buf, sizeof(buf), "%.*g", digits, v);
  return buf;
}

inline Status ensureDirectory(const std::filesystem::path& dir) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) return Status::IoError(dir.string() + ": cannot create directory: " + ec.message());
  return Status::Ok();
}

// Opens `path` for writing (truncating), with a clear error.
inline Status openForWrite(const std::filesystem::path& path, std::ofstream& out,
                           bool binary = false) {
  out.open(path, binary ? (std::ios::out | std::ios::binary | std::ios::trunc)
                        : (std::ios::out | std::ios::trunc));
  if (!out) return Status::IoError(path.string() + ": cannot open for writing");
  return Status::Ok();
}

inline Status checkWritten(const std::filesystem::path& path, std::ostream& out) {
  out.flush();
  if (!out) return Status::IoError(path.string() + ": write failed (disk full?)");
  return Status::Ok();
}

}  // namespace lvi::io::detail
