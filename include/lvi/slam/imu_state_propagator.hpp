// ImuStatePropagator: the facade's IMU-rate output. After each sweep it takes the filter's state
// (lvi::imu::NavState at the sweep's end) and the 6×6 pose covariance, and propagates both with
// every later IMU sample (imu::propagate, zero-order hold: the latest sample at or before each
// instant). The 17×17 covariance starts from the pose block and the LIO config's initial
// standard deviations for velocity, biases and gravity (the filter's full covariance is not
// exported): an approximation that grows at the right rate.
#pragma once

#include <optional>

#include <Eigen/Core>

#include "lvi/core/imu_sample.hpp"
#include "lvi/core/se3.hpp"
#include "lvi/imu/imu_params.hpp"
#include "lvi/imu/nav_state.hpp"

namespace lvi::slam {

struct PropagatorNoise {
  double velocity_std = 0.1;    // [m/s]
  double gyro_bias_std = 0.01;  // [rad/s]
  double acc_bias_std = 0.1;    // [m/s²]
  double gravity_std = 0.02;    // [rad]
};

class ImuStatePropagator {
 public:
  using Covariance = Eigen::Matrix<double, imu::NavState::kDoF, imu::NavState::kDoF>;

  ImuStatePropagator(const imu::ImuParams& params, const PropagatorNoise& noise)
      : params_(params), noise_(noise) {}

  // A new anchor: the filter's state at time t (a sweep's end) and its pose covariance over
  // [δθ; δp_world]. Forgets the held sample: replay the samples from the last one at or before t.
  void reset(double t, const imu::NavState& x, const Eigen::Matrix<double, 6, 6>& pose_cov);
  // Propagates to the sample's stamp with the previous sample held (a sample at or before the
  // anchor only becomes the held measurement). Returns false if the step was refused (gap >
  // max_dt, non-finite): then the state is held and re-anchored at the sample's time.
  bool addImu(const ImuSample& s);

  bool anchored() const { return anchored_; }
  double time() const { return t_; }
  const imu::NavState& state() const { return x_; }
  SE3d pose() const;
  Eigen::Matrix<double, 6, 6> poseCovariance() const;  // over [δθ; δp_world]

 private:
  imu::ImuParams params_;
  PropagatorNoise noise_;
  bool anchored_ = false;
  double t_ = 0.0;
  imu::NavState x_;
  Covariance P_ = Covariance::Zero();
  std::optional<ImuSample> held_;
};

}  // namespace lvi::slam
