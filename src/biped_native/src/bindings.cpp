// Python bindings of the compiled WBOS tick and the estimator's Kalman steps (nanobind).
#include <nanobind/eigen/dense.h>
#include <nanobind/nanobind.h>
#include <nanobind/ndarray.h>
#include <nanobind/stl/string.h>
#include <pinocchio/config.hpp>

#include "kalman.hpp"
#include "wbos_kernel.hpp"

namespace nb = nanobind;
using biped::Gains;
using biped::Vec3;
using biped::Vec6;
using biped::WbosKernel;

NB_MODULE(_wbos, m) {
  m.doc() = "The WBOS control tick compiled against Pinocchio (biped_core.compiled)";
  // kernels held by nodes may outlive the interpreter's last collection at exit
  nb::set_leak_warnings(false);
  m.attr("PINOCCHIO_VERSION") = PINOCCHIO_VERSION;
  m.attr("OUT_SIZE") = static_cast<int>(biped::OUT_SIZE);
  nb::class_<Gains>(m, "Gains")
      .def(nb::init<>())
      .def_rw("kp", &Gains::kp)
      .def_rw("kd", &Gains::kd)
      .def_rw("com_height_m", &Gains::com_height_m)
      .def_rw("pitch_rad", &Gains::pitch_rad)
      .def_rw("roll_rad", &Gains::roll_rad)
      .def_rw("min_normal_force_n", &Gains::min_normal_force_n)
      .def_rw("max_condition_number", &Gains::max_condition_number);
  nb::class_<WbosKernel>(m, "WbosKernel")
      .def(nb::init<const std::string &, int, int, const Vec6 &>(), nb::arg("model_text"),
           nb::arg("left_ankle_frame"), nb::arg("right_ankle_frame"), nb::arg("effort_limit_nm"))
      .def("configure", &WbosKernel::configure, nb::arg("gains"))
      .def("compute",
           [](WbosKernel &k, const Eigen::Ref<const Eigen::VectorXd> &q,
              const Eigen::Ref<const Eigen::VectorXd> &v, bool stance_is_left,
              const Vec3 &swing_position, const Vec3 &swing_velocity,
              nb::ndarray<double, nb::shape<biped::OUT_SIZE>, nb::c_contig, nb::device::cpu> out) {
             if (q.size() != 13 || v.size() != 12) {
               throw nb::value_error("q must have 13 and v 12 entries");
             }
             return k.compute(q, v, stance_is_left, swing_position, swing_velocity, out.data());
           },
           nb::arg("q"), nb::arg("v"), nb::arg("stance_is_left"), nb::arg("swing_position"),
           nb::arg("swing_velocity"), nb::arg("out"),
           "One tick into ``out``; returns '' or the reason it could not act.");
  using Vec12 = nb::ndarray<double, nb::shape<biped::KF_N>, nb::c_contig, nb::device::cpu>;
  using Mat12 = nb::ndarray<double, nb::shape<biped::KF_N, biped::KF_N>, nb::c_contig,
                            nb::device::cpu>;
  using Rows = nb::ndarray<const double, nb::shape<-1>, nb::c_contig, nb::device::cpu>;
  using RowsH = nb::ndarray<const double, nb::shape<-1, biped::KF_N>, nb::c_contig,
                            nb::device::cpu>;
  m.def("kf_predict",
        [](Vec12 x, Mat12 P, double dt, const Vec3 &a_world,
           nb::ndarray<const double, nb::shape<biped::KF_N>, nb::c_contig, nb::device::cpu> q) {
          biped::kf_predict(x.data(), P.data(), dt, a_world, q.data());
        },
        nb::arg("x"), nb::arg("P"), nb::arg("dt"), nb::arg("a_world"), nb::arg("q"),
        "The estimator's predict step, x and P in place.");
  m.def("kf_correct",
        [](Vec12 x, Mat12 P, RowsH H, Rows noise, Rows z, bool stance_left, bool stance_right) {
          const int rows = static_cast<int>(H.shape(0));
          if (rows > biped::KF_MAX_ROWS || noise.shape(0) != H.shape(0) ||
              z.shape(0) != H.shape(0)) {
            throw nb::value_error("H, noise and z must have the same rows (at most 8)");
          }
          return biped::kf_correct(x.data(), P.data(), H.data(), noise.data(), z.data(), rows,
                                   stance_left, stance_right);
        },
        nb::arg("x"), nb::arg("P"), nb::arg("H"), nb::arg("noise"), nb::arg("z"),
        nb::arg("stance_left"), nb::arg("stance_right"),
        "The estimator's Kalman update, x and P in place; returns the stance legs' NIS.");
}
