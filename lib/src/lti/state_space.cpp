// Validation and interconnection of state-space models.
#include <Eigen/LU>
#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <limits>

#include "ilc/core/errors.h"
#include "ilc/core/lti.h"

namespace ilc {
namespace {

std::string SizeOf(const Eigen::MatrixXd& M) {
  return std::to_string(M.rows()) + "x" + std::to_string(M.cols());
}

using ::ilc::internal::Fail;

// Finds a non-finite entry of M; returns false and names it in *why.
bool CheckFinite(const Eigen::MatrixXd& M, const char* name, std::string* why) {
  for (Eigen::Index j = 0; j < M.cols(); ++j) {
    for (Eigen::Index i = 0; i < M.rows(); ++i) {
      if (!std::isfinite(M(i, j))) {
        return Fail(why, internal::Concat(name, "(", i, ",", j, ") = ", M(i, j), " is not finite"));
      }
    }
  }
  return true;
}

void CheckSameSampleTime(const StateSpace& g1, const StateSpace& g2, const char* what) {
  const double t1 = g1.sample_time, t2 = g2.sample_time;
  const bool same = (t1 == 0.0 && t2 == 0.0) ||
                    (t1 > 0.0 && t2 > 0.0 && std::abs(t1 - t2) <= 1e-12 * std::max(t1, t2));
  ILC_CHECK_ARGUMENT(same, what, ": sample times differ (", t1, " s and ", t2,
                     " s; 0 means continuous); convert both systems to the same time base");
}

// Block-diagonal [[M1, 0], [0, M2]].
Eigen::MatrixXd BlockDiagonal(const Eigen::MatrixXd& M1, const Eigen::MatrixXd& M2) {
  Eigen::MatrixXd M = Eigen::MatrixXd::Zero(M1.rows() + M2.rows(), M1.cols() + M2.cols());
  M.topLeftCorner(M1.rows(), M1.cols()) = M1;
  M.bottomRightCorner(M2.rows(), M2.cols()) = M2;
  return M;
}

}  // namespace

StateSpace StaticGain(const Eigen::Ref<const Eigen::MatrixXd>& D, double sample_time) {
  StateSpace sys;
  sys.A.resize(0, 0);
  sys.B.resize(0, D.cols());
  sys.C.resize(D.rows(), 0);
  sys.D = D;
  sys.sample_time = sample_time;
  ValidateStateSpace(sys, "StaticGain");
  return sys;
}

bool IsValid(const StateSpace& sys, std::string* why) {
  const Eigen::Index n = sys.A.rows();
  if (sys.A.cols() != n) return Fail(why, "A is " + SizeOf(sys.A) + ", expected a square matrix");
  if (sys.B.rows() != n) {
    return Fail(why, "B is " + SizeOf(sys.B) + " but A is " + SizeOf(sys.A) + ", expected B with " +
                         std::to_string(n) + " rows");
  }
  if (sys.C.cols() != n) {
    return Fail(why, "C is " + SizeOf(sys.C) + " but A is " + SizeOf(sys.A) + ", expected C with " +
                         std::to_string(n) + " columns");
  }
  if (sys.D.rows() != sys.C.rows() || sys.D.cols() != sys.B.cols()) {
    return Fail(why, "D is " + SizeOf(sys.D) + ", expected " + std::to_string(sys.C.rows()) + "x" +
                         std::to_string(sys.B.cols()) + " (rows of C x columns of B)");
  }
  if (!std::isfinite(sys.sample_time) || sys.sample_time < 0.0) {
    return Fail(why, internal::Concat("sample_time = ", sys.sample_time,
                                      ", expected 0 (continuous) or a finite positive value"));
  }
  return CheckFinite(sys.A, "A", why) && CheckFinite(sys.B, "B", why) &&
         CheckFinite(sys.C, "C", why) && CheckFinite(sys.D, "D", why);
}

void ValidateStateSpace(const StateSpace& sys, const std::string& name) {
  std::string why;
  ILC_CHECK_ARGUMENT(IsValid(sys, &why), name, ": ", why);
}

StateSpace Series(const StateSpace& g1, const StateSpace& g2) {
  ValidateStateSpace(g1, "Series: g1");
  ValidateStateSpace(g2, "Series: g2");
  CheckSameSampleTime(g1, g2, "Series");
  ILC_CHECK_ARGUMENT(g1.outputs() == g2.inputs(), "Series: g1 has ", g1.outputs(),
                     " outputs but g2 has ", g2.inputs(), " inputs; they must be equal");
  const Eigen::Index n1 = g1.states(), n2 = g2.states();
  StateSpace sys;
  sys.sample_time = g1.sample_time;
  sys.A = Eigen::MatrixXd::Zero(n1 + n2, n1 + n2);
  sys.A.topLeftCorner(n1, n1) = g1.A;
  sys.A.bottomLeftCorner(n2, n1) = g2.B * g1.C;
  sys.A.bottomRightCorner(n2, n2) = g2.A;
  sys.B.resize(n1 + n2, g1.inputs());
  sys.B.topRows(n1) = g1.B;
  sys.B.bottomRows(n2) = g2.B * g1.D;
  sys.C.resize(g2.outputs(), n1 + n2);
  sys.C.leftCols(n1) = g2.D * g1.C;
  sys.C.rightCols(n2) = g2.C;
  sys.D = g2.D * g1.D;
  return sys;
}

StateSpace Parallel(const StateSpace& g1, const StateSpace& g2) {
  ValidateStateSpace(g1, "Parallel: g1");
  ValidateStateSpace(g2, "Parallel: g2");
  CheckSameSampleTime(g1, g2, "Parallel");
  ILC_CHECK_ARGUMENT(g1.inputs() == g2.inputs() && g1.outputs() == g2.outputs(), "Parallel: g1 is ",
                     g1.outputs(), "x", g1.inputs(), " but g2 is ", g2.outputs(), "x", g2.inputs(),
                     " (outputs x inputs); they must have the same inputs and outputs");
  StateSpace sys;
  sys.sample_time = g1.sample_time;
  sys.A = BlockDiagonal(g1.A, g2.A);
  sys.B.resize(g1.states() + g2.states(), g1.inputs());
  sys.B << g1.B, g2.B;
  sys.C.resize(g1.outputs(), g1.states() + g2.states());
  sys.C << g1.C, g2.C;
  sys.D = g1.D + g2.D;
  return sys;
}

StateSpace Feedback(const StateSpace& g, const StateSpace& h, FeedbackSign sign) {
  ValidateStateSpace(g, "Feedback: g");
  ValidateStateSpace(h, "Feedback: h");
  CheckSameSampleTime(g, h, "Feedback");
  ILC_CHECK_ARGUMENT(h.inputs() == g.outputs() && h.outputs() == g.inputs(), "Feedback: g is ",
                     g.outputs(), "x", g.inputs(), " and h is ", h.outputs(), "x", h.inputs(),
                     " (outputs x inputs); expected h to be ", g.inputs(), "x", g.outputs());
  const double s = sign == FeedbackSign::kNegative ? -1.0 : 1.0;
  const Eigen::Index m = g.inputs(), ng = g.states(), nh = h.states();
  // e = r + s y_h, y_h = C_h x_h + D_h (C_g x_g + D_g e) => (I - s D_h D_g) e = ...
  const Eigen::MatrixXd loop = Eigen::MatrixXd::Identity(m, m) - s * h.D * g.D;
  Eigen::MatrixXd E = Eigen::MatrixXd::Identity(m, m);
  if (m > 0) {
    const Eigen::JacobiSVD<Eigen::MatrixXd> svd(loop);
    const Eigen::VectorXd sv = svd.singularValues();
    const double scale = 1.0 + (h.D * g.D).norm();
    ILC_CHECK_ARGUMENT(sv(m - 1) > 1e3 * std::numeric_limits<double>::epsilon() * scale,
                       "Feedback: algebraic loop, I ", (s < 0 ? "+" : "-"),
                       " D_h D_g is singular (smallest singular value ", sv(m - 1),
                       "); the feedthroughs of g and h cancel the identity");
    E = loop.partialPivLu().solve(Eigen::MatrixXd::Identity(m, m));
  }
  const Eigen::MatrixXd EDhCg = E * h.D * g.C;  // e's dependence on x_g, over s
  const Eigen::MatrixXd ECh = E * h.C;          // e's dependence on x_h, over s
  const Eigen::MatrixXd Cy_g = g.C + s * g.D * EDhCg;
  const Eigen::MatrixXd Cy_h = s * g.D * ECh;
  StateSpace sys;
  sys.sample_time = g.sample_time;
  sys.A.resize(ng + nh, ng + nh);
  sys.A.topLeftCorner(ng, ng) = g.A + s * g.B * EDhCg;
  sys.A.topRightCorner(ng, nh) = s * g.B * ECh;
  sys.A.bottomLeftCorner(nh, ng) = h.B * Cy_g;
  sys.A.bottomRightCorner(nh, nh) = h.A + h.B * Cy_h;
  sys.B.resize(ng + nh, m);
  sys.B.topRows(ng) = g.B * E;
  sys.B.bottomRows(nh) = h.B * g.D * E;
  sys.C.resize(g.outputs(), ng + nh);
  sys.C.leftCols(ng) = Cy_g;
  sys.C.rightCols(nh) = Cy_h;
  sys.D = g.D * E;
  return sys;
}

StateSpace Feedback(const StateSpace& g, FeedbackSign sign) {
  ValidateStateSpace(g, "Feedback: g");
  ILC_CHECK_ARGUMENT(g.inputs() == g.outputs(), "Feedback: unity feedback needs a square g, got ",
                     g.outputs(), " outputs and ", g.inputs(), " inputs");
  return Feedback(g, StaticGain(Eigen::MatrixXd::Identity(g.outputs(), g.outputs()), g.sample_time),
                  sign);
}

StateSpace Append(const StateSpace& g1, const StateSpace& g2) {
  ValidateStateSpace(g1, "Append: g1");
  ValidateStateSpace(g2, "Append: g2");
  CheckSameSampleTime(g1, g2, "Append");
  StateSpace sys;
  sys.sample_time = g1.sample_time;
  sys.A = BlockDiagonal(g1.A, g2.A);
  sys.B = BlockDiagonal(g1.B, g2.B);
  sys.C = BlockDiagonal(g1.C, g2.C);
  sys.D = BlockDiagonal(g1.D, g2.D);
  return sys;
}

}  // namespace ilc
