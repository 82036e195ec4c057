// Lifted systems: supervector operators against the dense G built from
// scipy's Markov parameters, relative degree and delay handling.
#include "ilc/design/lifted.h"

#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <fstream>
#include <random>
#include <string>

#include "eigen_compare.h"
#include "ilc/design/norm_optimal.h"

namespace ilc::design {
namespace {

using ::ilc::testing::CompareMatrices;
using ::ilc::testing::Tolerance;

// Reads data/norm_optimal_reference.txt (see make_norm_optimal_reference.py).
struct Reference {
  StateSpace model;
  Eigen::Index n = 0, m = 0, p = 0, N = 0, d = 0;
  Eigen::VectorXd u, e, q, s, r, du;
  Eigen::MatrixXd G;
};

Reference LoadReference() {
  const std::string path = std::string(ILC_TEST_DATA_DIR) + "/norm_optimal_reference.txt";
  std::ifstream in(path);
  EXPECT_TRUE(in.good()) << path;
  Reference ref;
  in >> ref.n >> ref.m >> ref.p >> ref.N >> ref.d;
  auto matrix = [&](Eigen::Index rows, Eigen::Index cols) {
    Eigen::MatrixXd M(rows, cols);
    for (Eigen::Index i = 0; i < rows; ++i)
      for (Eigen::Index j = 0; j < cols; ++j) in >> M(i, j);
    return M;
  };
  auto vector = [&](Eigen::Index size) {
    Eigen::VectorXd v(size);
    for (Eigen::Index i = 0; i < size; ++i) in >> v[i];
    return v;
  };
  ref.model.A = matrix(ref.n, ref.n);
  ref.model.B = matrix(ref.n, ref.m);
  ref.model.C = matrix(ref.p, ref.n);
  ref.model.D = matrix(ref.p, ref.m);
  ref.model.sample_time = 1.0;
  ref.u = vector(ref.N * ref.m);
  ref.e = vector(ref.N * ref.p);
  ref.q = vector(ref.p);
  ref.s = vector(ref.m);
  ref.r = vector(ref.m);
  ref.G = matrix(ref.N * ref.p, ref.N * ref.m);
  ref.du = vector((ref.N - ref.d - 2) * ref.m);
  EXPECT_FALSE(in.fail()) << "truncated " << path;
  return ref;
}

TEST(LiftedSystem, MatchesScipyMarkovParameters) {
  const Reference ref = LoadReference();
  LiftedSystemOptions options;
  options.input_delay = ref.d;
  const LiftedSystem sys(ref.model, ref.N, options);
  EXPECT_EQ(sys.relative_degree(), 2);  // C B = 0 by construction
  EXPECT_EQ(sys.shift(), 3);
  EXPECT_TRUE(CompareMatrices(sys.Dense(), ref.G, 1e-12, Tolerance::kRelative));
  Eigen::VectorXd y, ut;
  sys.Apply(ref.u, &y);
  EXPECT_TRUE(CompareMatrices(y, ref.G * ref.u, 1e-12, Tolerance::kRelative));
  sys.ApplyTranspose(ref.e, &ut);
  EXPECT_TRUE(CompareMatrices(ut, ref.G.transpose() * ref.e, 1e-12, Tolerance::kRelative));
  EXPECT_TRUE(CompareMatrices(sys.Block(10, 4), ref.G.block(10 * ref.p, 4 * ref.m, ref.p, ref.m),
                              1e-12, Tolerance::kRelative));
}

// The norm-optimal update on every sparse backend against numpy's dense
// least-squares solution of the same shifted problem.
TEST(LiftedSystem, NormOptimalUpdateMatchesNumpy) {
  const Reference ref = LoadReference();
  LiftedSystemOptions options;
  options.input_delay = ref.d;
  const LiftedSystem sys(ref.model, ref.N, options);
  NormOptimalWeights w;
  w.Q = Weight::Diagonal(ref.q);
  w.S = Weight::Diagonal(ref.s);
  w.R = Weight::Diagonal(ref.r);
  for (NormOptimalBackend b : {NormOptimalBackend::kRiccati, NormOptimalBackend::kCholmod,
                               NormOptimalBackend::kDenseReference}) {
    SCOPED_TRACE(ToString(b));
    NormOptimalOptions o;
    o.backend = b;
    NormOptimalIlc ilc(o);
    ilc.Setup(sys, w);
    Eigen::VectorXd u_next;
    ASSERT_TRUE(ilc.Update(ref.u, ref.e, &u_next).IsSolved());
    const Eigen::VectorXd du = (u_next - ref.u).head(ref.du.size());
    EXPECT_TRUE(CompareMatrices(du, ref.du, 1e-9, Tolerance::kRelative));
  }
}

TEST(LiftedSystem, LtvBlocksAreProductsOfTheSampleModels) {
  LtvSystem ltv;
  ltv.sample_time = 0.1;
  const Eigen::Index N = 6;
  for (Eigen::Index k = 0; k < N; ++k) {
    const double t = static_cast<double>(k);
    ltv.A.push_back((Eigen::Matrix2d() << 0.5, 0.1 * t, 0.0, 0.8).finished());
    ltv.B.push_back((Eigen::Vector2d() << 0.0, 1.0 + t).finished());
    ltv.C.push_back((Eigen::RowVector2d() << 1.0, 0.0).finished());
    ltv.D.push_back(Eigen::MatrixXd::Zero(1, 1));
  }
  const LiftedSystem sys(ltv);
  // C B = 0, C A_{k+1} B_k = 0.1 (k+1) (1 + k) != 0: relative degree 2.
  EXPECT_EQ(sys.relative_degree(), 2);
  EXPECT_FALSE(sys.IsTimeInvariant());
  const Eigen::MatrixXd G = sys.Dense();
  EXPECT_NEAR(G(3, 1), 0.1 * 2.0 * 2.0, 1e-15);  // C A_2 B_1
  // G(4, 1) = C A_3 A_2 B_1.
  const Eigen::MatrixXd expected = ltv.C[4] * ltv.A[3] * ltv.A[2] * ltv.B[1];
  EXPECT_NEAR(G(4, 1), expected(0, 0), 1e-15);
  EXPECT_TRUE(G.triangularView<Eigen::StrictlyUpper>().toDenseMatrix().isZero());
}

TEST(LiftedSystem, InputDelayShiftsColumns) {
  StateSpace s;
  s.A = Eigen::MatrixXd::Constant(1, 1, 0.5);
  s.B = Eigen::MatrixXd::Ones(1, 1);
  s.C = Eigen::MatrixXd::Ones(1, 1);
  s.D = Eigen::MatrixXd::Constant(1, 1, 2.0);
  s.sample_time = 0.01;
  LiftedSystemOptions o;
  o.input_delay = 2;
  const LiftedSystem sys(s, 8, o);
  EXPECT_EQ(sys.relative_degree(), 0);
  EXPECT_EQ(sys.shift(), 2);
  const Eigen::MatrixXd G = sys.Dense();
  EXPECT_EQ(G(2, 0), 2.0);   // D acts two samples late
  EXPECT_EQ(G(3, 0), 1.0);   // C B
  EXPECT_EQ(G(4, 0), 0.5);   // C A B
  EXPECT_EQ(G(1, 0), 0.0);
  EXPECT_TRUE(G.rightCols(2).isZero());
}

TEST(LiftedSystem, BadModelsAreRefused) {
  StateSpace s;
  s.A = Eigen::MatrixXd::Identity(2, 2);
  s.B = Eigen::MatrixXd::Ones(2, 1);
  s.C = Eigen::MatrixXd::Ones(1, 2);
  s.D = Eigen::MatrixXd::Zero(1, 1);
  auto message = [](auto&& f) {
    try {
      f();
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("no exception");
  };
  EXPECT_NE(message([&] { LiftedSystem(s, 10); }).find("must be discrete"), std::string::npos);
  s.sample_time = 0.1;
  s.C = Eigen::MatrixXd::Ones(1, 3);
  EXPECT_NE(message([&] { LiftedSystem(s, 10); }).find("C must be 1x2, got 1x3"), std::string::npos);
  s.C = (Eigen::MatrixXd(1, 2) << 1.0, -1.0).finished();  // C A^j B = 0 for all j
  EXPECT_NE(message([&] { LiftedSystem(s, 10); }).find("no output of the 10-sample trial depends"),
            std::string::npos);
  s.C = Eigen::MatrixXd::Ones(1, 2);
  LiftedSystemOptions o;
  o.relative_degree = 3;
  EXPECT_NE(message([&] { LiftedSystem(s, 10, o); }).find("exceeds the detected relative degree 1"),
            std::string::npos);
  const LiftedSystem sys(s, 10);
  Eigen::VectorXd y;
  EXPECT_NE(message([&] { sys.Apply(Eigen::VectorXd::Zero(3), &y); }).find("u must have N m = 10 entries, got 3"),
            std::string::npos);
  EXPECT_NE(message([&] { sys.Dense(50); }).find("more than max_entries = 50"), std::string::npos);
}

}  // namespace
}  // namespace ilc::design
