// lvi_slam.viewer.write_html: the self-contained HTML viewer page (docs/viewer.md).
#include "common.hpp"
#include "lvi/viewer/viewer_html.hpp"

namespace lvi::python {

void bindViewer(py::module_& m) {
  m.def(
      "write_html",
      [](const std::string& out, const ArrayF& map_xyz, const py::object& trajectory, const py::object& ground_truth,
         const py::object& loops, const py::object& intensity, const std::string& title, std::size_t max_points,
         const std::string& color_by, const std::string& template_path) {
        if (map_xyz.ndim() != 2 || map_xyz.shape(1) != 3) invalid("map_xyz must be an (N, 3) array");
        viewer::ViewerScene s;
        s.title = title;
        auto X = map_xyz.unchecked<2>();
        for (py::ssize_t i = 0; i < map_xyz.shape(0); ++i) s.map_points.emplace_back(X(i, 0), X(i, 1), X(i, 2));
        if (!intensity.is_none()) {
          ArrayF a = py::cast<ArrayF>(intensity);
          if (a.ndim() != 1) invalid("intensity must be a 1-D array");
          s.map_intensity.assign(a.data(), a.data() + a.shape(0));
        }
        // Trajectories: (N,3) positions or (N,4,4) poses.
        auto positions = [](const py::object& o, const char* what) -> std::vector<Eigen::Vector3d> {
          if (o.is_none()) return {};
          ArrayD a = py::cast<ArrayD>(o);
          if (a.ndim() == 3) return viewer::ViewerScene::positions(posesFromArray(a, what));
          return points3dFromArray(a, what);
        };
        s.trajectory = positions(trajectory, "trajectory");
        s.ground_truth = positions(ground_truth, "ground_truth");
        if (!loops.is_none()) s.loop_edges = py::cast<std::vector<std::pair<std::size_t, std::size_t>>>(loops);
        viewer::ViewerOptions o;
        o.max_points = max_points;
        o.template_path = template_path;
        if (color_by == "intensity") o.color_by = viewer::ColorBy::kIntensity;
        else if (color_by != "height") invalid("color_by must be 'height' or 'intensity'");
        viewer::ViewerWriteStats st;
        check(viewer::writeViewerHtml(out, s, o, &st));
        py::dict d;
        d["bytes"] = st.bytes;
        d["map_points"] = st.map_points;
        d["input_points"] = st.input_points;
        d["voxel_size"] = st.voxel_size;
        d["dropped_non_finite"] = st.dropped_non_finite;
        d["template_path"] = st.template_path.string();
        return d;
      },
      py::arg("out"), py::arg("map_xyz"), py::arg("trajectory") = py::none(), py::arg("ground_truth") = py::none(),
      py::arg("loops") = py::none(), py::arg("intensity") = py::none(), py::arg("title") = "lvi_slam",
      py::arg("max_points") = viewer::ViewerOptions{}.max_points, py::arg("color_by") = "height",
      py::arg("template_path") = "",
      "Writes a self-contained HTML page: map (N,3), trajectory/ground_truth as (M,3) positions or (M,4,4) poses, "
      "loops as [(i, j)] trajectory indices. Returns dict(bytes, map_points, voxel_size, ...).");
}

}  // namespace lvi::python
