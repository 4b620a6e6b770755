// lvi_lcnet_dataset: cast LiDAR sweeps along a simulator scenario and write LC-Net's training /
// evaluation data: the polar BEV image (lvi/loop/polar_bev.hpp) of every `--stride`-th sweep of
// the scenario's schedule (sweep i starts at t_start + i · sweep period), with its ground-truth
// LiDAR pose. Only those sweeps are cast (with the scenario's motion during the sweep and the
// sensor noise, seeded by (seed, sweep index)), so a sparse dataset is cheap.
//
//   lvi_lcnet_dataset --scenario parking --seed 3 --lidar hdl64e --stride 3 --out DIR
//
// Writes DIR/bev.f32 (N × 2 × rings × sectors float32, little-endian, row-major),
// DIR/frames.csv (index,sweep,stamp,x,y,z,qw,qx,qy,qz: T_world_lidar at the sweep's start) and
// DIR/spec.txt (the projection's parameters). Exit status: 0 ok, 1 runtime error, 2 bad arguments.
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <memory>
#include <random>
#include <string>

#include <Eigen/Geometry>
#include <sys/stat.h>

#include "lvi/loop/polar_bev.hpp"
#include "lvi/sim/scenario.hpp"
#include "lvi/sim/lidar_model.hpp"
#include "lvi/sim/random.hpp"

int main(int argc, char** argv) {
  std::string scenario_name = "parking", out, lidar, trajectory;
  std::uint64_t seed = 1;
  int stride = 5;
  double duration = 0.0;
  lvi::loop::PolarBevConfig bev;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto next = [&]() -> std::string {
      if (i + 1 >= argc) { std::cerr << "missing value for " << a << "\n"; std::exit(2); }
      return argv[++i];
    };
    if (a == "--scenario") scenario_name = next();
    else if (a == "--out") out = next();
    else if (a == "--seed") seed = std::stoull(next());
    else if (a == "--lidar") lidar = next();
    else if (a == "--trajectory") trajectory = next();
    else if (a == "--stride") stride = std::stoi(next());
    else if (a == "--duration") duration = std::stod(next());
    else if (a == "--rings") bev.rings = std::stoi(next());
    else if (a == "--sectors") bev.sectors = std::stoi(next());
    else if (a == "--max-range") bev.max_range = std::stod(next());
    else {
      std::cerr << "Usage: lvi_lcnet_dataset --scenario NAME --out DIR [--seed N] [--lidar MODEL]\n"
                   "         [--trajectory FILE] [--stride K] [--duration S] [--rings R] [--sectors S]\n"
                   "         [--max-range M]\n";
      return 2;
    }
  }
  if (out.empty() || stride <= 0) { std::cerr << "need --out DIR and --stride > 0\n"; return 2; }
  if (auto st = bev.validate(); !st.ok()) { std::cerr << st.message() << "\n"; return 2; }
  lvi::sim::ScenarioOptions opt;
  opt.seed = seed;
  opt.lidar = lidar;
  opt.duration = duration;
  opt.trajectory_path = trajectory;
  auto sc = lvi::sim::makeScenario(scenario_name, opt);
  if (!sc.ok()) { std::cerr << sc.status().message() << "\n"; return 1; }
  const lvi::sim::Scenario& scenario = *sc;
  auto lidar_sim = lvi::sim::LidarSimulator::create(scenario.sensors.lidar);
  if (!lidar_sim.ok()) { std::cerr << lidar_sim.status().message() << "\n"; return 1; }
  const double period = scenario.sensors.lidar.sweep_period_s;
  const lvi::sim::PoseAtTime pose_at = [&scenario](double t) { return scenario.T_world_lidar(t); };
  ::mkdir(out.c_str(), 0755);
  std::ofstream fb(out + "/bev.f32", std::ios::binary), fc(out + "/frames.csv");
  if (!fb || !fc) { std::cerr << "cannot write to " << out << "\n"; return 1; }
  fc << "index,sweep,stamp,x,y,z,qw,qx,qy,qz\n";
  fc.precision(10);
  std::size_t n = 0;
  for (std::size_t i = 0;; i += static_cast<std::size_t>(stride)) {
    const double t = scenario.t_start + static_cast<double>(i) * period;
    if (t + period > scenario.t_end) break;
    std::mt19937_64 rng(lvi::sim::mixSeed(seed, 0x6c636e74, i));
    const lvi::PointCloud cloud = lidar_sim->simulate(*scenario.world, pose_at, t, &rng);
    auto img = lvi::loop::projectPolarBev(cloud, bev);
    if (!img.ok()) { std::cerr << "sweep " << i << ": " << img.status().message() << "\n"; continue; }
    fb.write(reinterpret_cast<const char*>(img->data()), static_cast<std::streamsize>(img->size() * sizeof(float)));
    const lvi::SE3d T = scenario.T_world_lidar(t);
    const Eigen::Quaterniond q(T.rotationMatrix());
    const auto& p = T.translation();
    fc << n << "," << i << "," << t << "," << p.x() << "," << p.y() << "," << p.z() << "," << q.w() << ","
       << q.x() << "," << q.y() << "," << q.z() << "\n";
    ++n;
    if (n % 50 == 0) std::cerr << scenario_name << ": " << n << " frames\n";
  }
  std::ofstream fs(out + "/spec.txt");
  fs << "scenario " << scenario_name << "\nseed " << seed << "\nlidar " << (lidar.empty() ? "default" : lidar)
     << "\nstride " << stride << "\nframes " << n << "\nchannels " << lvi::loop::PolarBevConfig::kChannels
     << "\nrings " << bev.rings << "\nsectors " << bev.sectors << "\nmin_range " << bev.min_range
     << "\nmax_range " << bev.max_range << "\nz_min " << bev.z_min << "\nz_max " << bev.z_max
     << "\ndensity_saturation " << bev.density_saturation << "\n";
  std::cout << "wrote " << n << " frames to " << out << "\n";
  return 0;
}
