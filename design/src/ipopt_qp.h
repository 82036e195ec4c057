#pragma once
// Private to ilc::design: the constrained norm-optimal QP as an Ipopt TNLP.
//
// Variables z of the block-condensed QP (see norm_optimal.h, kIpopt):
// block b covers model times [k_b, k_b + M) and holds x_{k_b} (the state
// change, absent in the first block where x_d = 0) and the input changes
// v_k of its samples. Constraints: the state continuity rows
// x_{k_b} - F_{b-1} z_{b-1} = 0, then the output rows y_k = T_k z_b of
// bounded output channels, then the rate rows u_{j+1}[i+1] - u_{j+1}[i];
// the bounds on u_{j+1} are variable bounds on v. Objective
// 1/2 z^T H z - g^T z, so derivatives are exact and constant: the Jacobian
// and Hessian values are handed over once per solve.

#include <Eigen/Core>
#include <Eigen/SparseCore>
#include <IpTNLP.hpp>
#include <vector>

namespace ilc::design::internal {

class QpTnlp final : public Ipopt::TNLP {
 public:
  using Sparse = Eigen::SparseMatrix<double, Eigen::ColMajor, int>;

  /// One row of the Jacobian or lower Hessian.
  struct Entry {
    int row, col;
    double value;
  };

  // Problem data (set by the backend).
  int variables = 0, rows = 0;
  std::vector<Entry> jacobian, hessian_lower;
  Sparse H;           // full symmetric Hessian, for f and its gradient
  Eigen::VectorXd g;  // linear term
  Eigen::VectorXd x_l, x_u, g_l, g_u;

  // Warm start (set from the previous solution).
  bool have_start = false;
  Eigen::VectorXd start_x, start_z_l, start_z_u, start_lambda;

  // Outcome of the last solve.
  Ipopt::SolverReturn status = Ipopt::UNASSIGNED;
  Eigen::VectorXd x, z_l, z_u, lambda, constraint_values;
  double objective = 0.0;
  int iterations = 0;
  double primal_infeasibility = 0.0, dual_infeasibility = 0.0, complementarity = 0.0;
  double scaled_dual_infeasibility = 0.0;

  bool get_nlp_info(Ipopt::Index& n, Ipopt::Index& m, Ipopt::Index& nnz_jac_g,
                    Ipopt::Index& nnz_h_lag, IndexStyleEnum& index_style) override;
  bool get_bounds_info(Ipopt::Index n, Ipopt::Number* xl, Ipopt::Number* xu, Ipopt::Index m,
                       Ipopt::Number* gl, Ipopt::Number* gu) override;
  bool get_constraints_linearity(Ipopt::Index m, LinearityType* types) override;
  bool get_starting_point(Ipopt::Index n, bool init_x, Ipopt::Number* x0, bool init_z,
                          Ipopt::Number* zl, Ipopt::Number* zu, Ipopt::Index m, bool init_lambda,
                          Ipopt::Number* lambda0) override;
  bool eval_f(Ipopt::Index n, const Ipopt::Number* z, bool new_x, Ipopt::Number& f) override;
  bool eval_grad_f(Ipopt::Index n, const Ipopt::Number* z, bool new_x,
                   Ipopt::Number* grad) override;
  bool eval_g(Ipopt::Index n, const Ipopt::Number* z, bool new_x, Ipopt::Index m,
              Ipopt::Number* c) override;
  bool eval_jac_g(Ipopt::Index n, const Ipopt::Number* z, bool new_x, Ipopt::Index m,
                  Ipopt::Index nele_jac, Ipopt::Index* i_row, Ipopt::Index* j_col,
                  Ipopt::Number* values) override;
  bool eval_h(Ipopt::Index n, const Ipopt::Number* z, bool new_x, Ipopt::Number obj_factor,
              Ipopt::Index m, const Ipopt::Number* lambda, bool new_lambda, Ipopt::Index nele_hess,
              Ipopt::Index* i_row, Ipopt::Index* j_col, Ipopt::Number* values) override;
  void finalize_solution(Ipopt::SolverReturn status, Ipopt::Index n, const Ipopt::Number* z,
                         const Ipopt::Number* zl, const Ipopt::Number* zu, Ipopt::Index m,
                         const Ipopt::Number* c, const Ipopt::Number* lambda,
                         Ipopt::Number obj_value, const Ipopt::IpoptData* ip_data,
                         Ipopt::IpoptCalculatedQuantities* ip_cq) override;
};

}  // namespace ilc::design::internal
