// Degeneracy analysis of an information block (include/lvi/filter/degeneracy.hpp).
#include "lvi/filter/degeneracy.hpp"

#include <Eigen/Eigenvalues>

namespace lvi {

DegeneracyReport analyseDegeneracy(const Eigen::Ref<const Eigen::MatrixXd>& information,
                                   const DegeneracyConfig& config) {
  DegeneracyReport report;
  const Eigen::Index b = information.rows();
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(information);
  if (eig.info() != Eigen::Success || b == 0) return report;
  report.analysed = true;
  report.eigenvalues = eig.eigenvalues();
  report.eigenvectors = eig.eigenvectors();
  const double lmax = report.eigenvalues(b - 1);
  const double lmin = report.eigenvalues(0);
  report.condition_number =
      lmin > 0.0 ? lmax / lmin : std::numeric_limits<double>::infinity();
  const double thr = std::max(config.min_eigenvalue, config.min_relative_eigenvalue * lmax);
  report.projector = Eigen::MatrixXd::Zero(b, b);
  for (Eigen::Index i = 0; i < b; ++i) {
    if (report.eigenvalues(i) < thr) {
      ++report.num_degenerate;
    } else {
      const auto v = report.eigenvectors.col(i);
      report.projector.noalias() += v * v.transpose();
    }
  }
  return report;
}

}  // namespace lvi
