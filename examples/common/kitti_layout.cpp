#include "lvi_example/kitti_layout.hpp"

#include <vector>

namespace lvi::example {
namespace fs = std::filesystem;

namespace {

// The one regular file in `dir` whose name starts with `prefix` and ends with ".txt".
Expected<fs::path> uniqueText(const fs::path& dir, const std::string& prefix, bool required) {
  std::vector<fs::path> found;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(dir, ec)) {
    const std::string n = e.path().filename().string();
    if (e.is_regular_file() && n.rfind(prefix, 0) == 0 && e.path().extension() == ".txt") found.push_back(e.path());
  }
  if (found.size() > 1)
    return Status::InvalidArgument(dir.string() + ": several " + prefix + "*.txt files; keep one");
  if (found.empty()) {
    if (required) return Status::NotFound(dir.string() + ": no " + prefix + "*.txt");
    return fs::path();
  }
  return found.front();
}

Status link(const fs::path& target, const fs::path& name) {
  std::error_code ec;
  fs::remove(name, ec);
  fs::create_symlink(fs::absolute(target), name, ec);
  if (ec) return Status::IoError(name.string() + ": cannot link to " + target.string() + ": " + ec.message());
  return Status::Ok();
}

}  // namespace

Expected<KittiLayout> resolveKittiLayout(const fs::path& dir, const std::string& sequence, const fs::path& scratch) {
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) return Status::NotFound(dir.string() + ": not a folder");
  if (fs::is_directory(dir / "sequences" / sequence, ec) || fs::is_directory(dir / "velodyne", ec))
    return KittiLayout{dir, sequence, false};
  std::vector<fs::path> scans;
  for (const auto& e : fs::directory_iterator(dir, ec))
    if (e.is_regular_file() && e.path().extension() == ".bin") scans.push_back(e.path());
  if (scans.empty())
    return Status::NotFound(dir.string() + ": neither sequences/" + sequence +
                            "/velodyne nor velodyne/ nor .bin scans with calib*.txt and times*.txt");
  auto calib = uniqueText(dir, "calib", true);
  if (!calib) return calib.status();
  auto times = uniqueText(dir, "times", true);
  if (!times) return times.status();
  auto poses = uniqueText(dir, "poses", false);
  if (!poses) return poses.status();

  const fs::path seq = scratch / "sequences" / sequence;
  fs::create_directories(seq / "velodyne", ec);
  if (ec) return Status::IoError(seq.string() + ": cannot create: " + ec.message());
  for (const auto& s : scans) LVI_RETURN_IF_ERROR(link(s, seq / "velodyne" / s.filename()));
  LVI_RETURN_IF_ERROR(link(*calib, seq / "calib.txt"));
  LVI_RETURN_IF_ERROR(link(*times, seq / "times.txt"));
  if (!poses->empty()) {
    fs::create_directories(scratch / "poses", ec);
    LVI_RETURN_IF_ERROR(link(*poses, scratch / "poses" / (sequence + ".txt")));
  }
  return KittiLayout{scratch, sequence, true};
}

}  // namespace lvi::example
