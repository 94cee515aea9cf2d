// The floating-base Kalman filter's predict and correct steps compiled (biped_core.estimator
// holds the algorithm and its numpy reference; docs/estimator.md). State x = [p, v, p_left,
// p_right] (12), covariance P (12 x 12, row-major), both updated in place.
#pragma once

#include <Eigen/Dense>

namespace biped {

constexpr int KF_N = 12;
constexpr int KF_MAX_ROWS = 8;   // both legs' kinematics (6) + two anchored heights (2)

// x <- F x + [a dt^2 / 2, a dt, 0], P <- F P F^T + diag(q) dt, F = I + dt (p <- v).
void kf_predict(double *x, double *P, double dt, const Eigen::Vector3d &a_world,
                const double *q);

// The Kalman update with H (rows x 12, row-major), measurement variances ``noise`` and
// measurement z; returns the normalized innovation squared of the legs whose
// ``stance_left`` / ``stance_right`` flag is set (rows 0-2 and 3-5).
double kf_correct(double *x, double *P, const double *H, const double *noise, const double *z,
                  int rows, bool stance_left, bool stance_right);

}  // namespace biped
