#include "lvi/slam/imu_state_propagator.hpp"

#include "lvi/imu/propagation.hpp"

namespace lvi::slam {

namespace {
constexpr int kRot = imu::NavState::offset<imu::tag::R_world_imu>();
constexpr int kPos = imu::NavState::offset<imu::tag::p_world_imu>();
constexpr int kVel = imu::NavState::offset<imu::tag::v_world_imu>();
constexpr int kBg = imu::NavState::offset<imu::tag::bias_gyro>();
constexpr int kBa = imu::NavState::offset<imu::tag::bias_acc>();
constexpr int kGrav = imu::NavState::offset<imu::tag::gravity_dir>();
}  // namespace

void ImuStatePropagator::reset(double t, const imu::NavState& x,
                               const Eigen::Matrix<double, 6, 6>& pose_cov) {
  t_ = t;
  x_ = x;
  P_.setZero();
  P_.block<3, 3>(kRot, kRot) = pose_cov.block<3, 3>(0, 0);
  P_.block<3, 3>(kRot, kPos) = pose_cov.block<3, 3>(0, 3);
  P_.block<3, 3>(kPos, kRot) = pose_cov.block<3, 3>(3, 0);
  P_.block<3, 3>(kPos, kPos) = pose_cov.block<3, 3>(3, 3);
  auto diag = [this](int off, int n, double sd) {
    for (int i = 0; i < n; ++i) P_(off + i, off + i) = sd * sd;
  };
  diag(kVel, 3, noise_.velocity_std);
  diag(kBg, 3, noise_.gyro_bias_std);
  diag(kBa, 3, noise_.acc_bias_std);
  diag(kGrav, 2, noise_.gravity_std);
  anchored_ = true;
  held_.reset();  // the caller replays the samples from the last one at or before t
}

bool ImuStatePropagator::addImu(const ImuSample& s) {
  if (!anchored_ || s.stamp <= t_) {
    if (!held_ || s.stamp >= held_->stamp) held_ = s;
    return true;
  }
  const ImuSample hold = held_ ? *held_ : s;
  held_ = s;
  const double dt = s.stamp - t_;
  const Status st = imu::propagate(params_, hold.acc_imu, hold.gyro_imu, dt, &x_, &P_);
  t_ = s.stamp;
  return st.ok();
}

SE3d ImuStatePropagator::pose() const {
  return SE3d(x_.get<imu::tag::R_world_imu>(), x_.get<imu::tag::p_world_imu>());
}

Eigen::Matrix<double, 6, 6> ImuStatePropagator::poseCovariance() const {
  Eigen::Matrix<double, 6, 6> C;
  C.block<3, 3>(0, 0) = P_.block<3, 3>(kRot, kRot);
  C.block<3, 3>(0, 3) = P_.block<3, 3>(kRot, kPos);
  C.block<3, 3>(3, 0) = P_.block<3, 3>(kPos, kRot);
  C.block<3, 3>(3, 3) = P_.block<3, 3>(kPos, kPos);
  return C;
}

}  // namespace lvi::slam
