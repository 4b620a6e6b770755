// KITTI odometry folders as people have them. The reader (lvi/io/kitti.hpp) wants the standard
// layout: <root>/sequences/<seq>/{velodyne/NNNNNN.bin, calib.txt, times.txt} and
// <root>/poses/<seq>.txt (or the sequence folder itself). A "flat" folder — the .bin scans next to
// one calib*.txt, one times*.txt and optionally one poses*.txt, as ../shared/data/kitti_00_first6
// holds them — is mapped onto the standard layout with symbolic links in a scratch folder.
#pragma once

#include <filesystem>
#include <string>

#include "lvi/core/expected.hpp"

namespace lvi::example {

struct KittiLayout {
  std::filesystem::path root;  // what to give io::open(kKittiOdometry, ...)
  std::string sequence;        // the sequence to open there
  bool mapped = false;         // true: a flat folder mapped into `scratch`
};

// `dir` in the standard layout is returned as is. A flat folder is linked into
// `scratch`/sequences/<sequence>/ (scratch is created; existing links there are replaced).
// Errors: NotFound when `dir` is neither; InvalidArgument when a flat folder has several
// calib*/times*/poses* candidates; IoError when links cannot be made.
Expected<KittiLayout> resolveKittiLayout(const std::filesystem::path& dir, const std::string& sequence,
                                         const std::filesystem::path& scratch);

}  // namespace lvi::example
