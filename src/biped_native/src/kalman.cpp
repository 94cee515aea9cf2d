#include "kalman.hpp"

namespace biped {

using MatN = Eigen::Matrix<double, KF_N, KF_N, Eigen::RowMajor>;
using VecN = Eigen::Matrix<double, KF_N, 1>;
using MatH = Eigen::Matrix<double, Eigen::Dynamic, KF_N, Eigen::RowMajor, KF_MAX_ROWS, KF_N>;
using VecM = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, KF_MAX_ROWS, 1>;
using MatS = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, KF_MAX_ROWS, KF_MAX_ROWS>;

void kf_predict(double *x_data, double *P_data, double dt, const Eigen::Vector3d &a,
                const double *q) {
  Eigen::Map<VecN> x(x_data);
  Eigen::Map<MatN> P(P_data);
  x.segment<3>(0) += x.segment<3>(3) * dt + 0.5 * dt * dt * a;
  x.segment<3>(3) += a * dt;
  P.middleRows<3>(0) += dt * P.middleRows<3>(3);      // F P
  P.middleCols<3>(0) += dt * P.middleCols<3>(3);      // (F P) F^T
  for (int i = 0; i < KF_N; ++i) P(i, i) += q[i] * dt;
}

double kf_correct(double *x_data, double *P_data, const double *H_data, const double *noise,
                  const double *z_data, int rows, bool stance_left, bool stance_right) {
  Eigen::Map<VecN> x(x_data);
  Eigen::Map<MatN> P(P_data);
  const MatH H = Eigen::Map<const Eigen::Matrix<double, Eigen::Dynamic, KF_N, Eigen::RowMajor>>(
      H_data, rows, KF_N);
  const VecM innovation = Eigen::Map<const Eigen::VectorXd>(z_data, rows) - H * x;
  const Eigen::Matrix<double, KF_N, Eigen::Dynamic, 0, KF_N, KF_MAX_ROWS> PHt =
      P * H.transpose();
  MatS S = H * PHt;
  for (int i = 0; i < rows; ++i) S(i, i) += noise[i];
  const Eigen::LDLT<MatS> ldlt(S);
  const Eigen::Matrix<double, Eigen::Dynamic, KF_N, 0, KF_MAX_ROWS, KF_N> Kt =
      ldlt.solve(PHt.transpose());                       // K^T = S^-1 H P
  x += Kt.transpose() * innovation;
  P -= Kt.transpose() * PHt.transpose();
  const MatN sym = 0.5 * (P + P.transpose());
  P = sym;
  double nis = 0.0;
  const bool stance[2] = {stance_left, stance_right};
  for (int k = 0; k < 2; ++k) {
    if (!stance[k]) continue;
    const Eigen::Matrix3d Sk = S.block<3, 3>(3 * k, 3 * k);
    const Eigen::Vector3d yk = innovation.segment<3>(3 * k);
    nis += yk.dot(Sk.ldlt().solve(yk));
  }
  return nis;
}

}  // namespace biped
