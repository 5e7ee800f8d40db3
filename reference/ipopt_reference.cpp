#include "reference/ipopt_reference.hpp"

#include <IpIpoptApplication.hpp>
#include <IpTNLP.hpp>

#include <cmath>
#include <numbers>
#include <vector>

#include "controller/shooting.hpp"
#include "reference/dense_sensitivities.hpp"

namespace nmpc {
namespace {

using Ipopt::Index;
using Ipopt::Number;

class NmpcNlp : public Ipopt::TNLP {
 public:
  NmpcNlp(const EulerModel& model, const NmpcConfig& c, const State& x0, const Eigen::VectorXd& z0)
      : model_(model), c_(c), x0_(x0), z0_(z0), n_(c.horizon) {}

  bool get_nlp_info(Index& n, Index& m, Index& nnz_jac, Index& nnz_h, IndexStyleEnum& style) override {
    n = n_ + 1;
    m = 2 * n_;
    nnz_jac = m * (n_ + 1);  // dense
    nnz_h = (n_ + 1) * (n_ + 2) / 2;  // dense lower triangle
    style = C_STYLE;
    return true;
  }
  bool get_bounds_info(Index, Number* xl, Number* xu, Index, Number* gl, Number* gu) override {
    for (int k = 0; k < n_; ++k) { xl[k] = -c_.u_max; xu[k] = c_.u_max; }
    xl[n_] = 0.0;
    xu[n_] = 2e19;
    // g_k = y_k - s <= p_max and g_{N+k} = y_k + s >= -p_max, y_k = p_k or,
    // with PositionBound::kStoppingPoint, p_k + v_k |v_k| / (2 a_b)
    for (int k = 0; k < n_; ++k) {
      gl[k] = -2e19; gu[k] = c_.p_max;
      gl[n_ + k] = -c_.p_max; gu[n_ + k] = 2e19;
    }
    return true;
  }
  bool get_starting_point(Index, bool, Number* x, bool, Number*, Number*, Index, bool, Number*) override {
    for (int i = 0; i <= n_; ++i) x[i] = z0_[i];
    return true;
  }
  Eigen::VectorXd U(const Number* x) const { return Eigen::Map<const Eigen::VectorXd>(x, n_); }
  double Cost(const Number* x) const {
    Trajectory tr(4, n_ + 1);
    return Rollout(model_, CostWeightsOf(c_, model_), x0_, U(x), &tr) + c_.slack_l1 * x[n_] + c_.slack_l2 * x[n_] * x[n_];
  }
  // 1 / (2 a_b), written out from nmpc_config.hpp's definition of a_b.
  double StoppingGain() const {
    if (c_.position_bound != PositionBound::kStoppingPoint) return 0.0;
    const LumpedConstants& k = model_.constants();
    const double mass_over_force = k.b / (k.k1 * k.a1);  // M / F
    return 0.5 * mass_over_force / (c_.braking_fraction * c_.u_max);
  }
  Trajectory States(const Number* x) const {
    Trajectory tr(4, n_ + 1);
    Rollout(model_, CostWeights{}, x0_, U(x), &tr);
    return tr;
  }
  bool eval_f(Index, const Number* x, bool, Number& f) override { f = Cost(x); return true; }
  bool eval_grad_f(Index, const Number* x, bool, Number* g) override {
    const Eigen::MatrixXd S = DenseSensitivities(model_, x0_, U(x));
    const Trajectory tr = States(x);
    // d(stage cost of x_k)/dx_k, written out from the formulation's
    // definition (nmpc_config.hpp), the paper's 2 Q x_k when it is chosen.
    Trajectory dl(4, n_ + 1);
    const CostWeights w = CostWeightsOf(c_, model_);
    for (int k = 1; k <= n_; ++k) {
      const State xk = tr.col(k);
      State d;
      for (int i = 0; i < 4; ++i) d[i] = 2.0 * c_.q[static_cast<size_t>(i)] * xk[i];
      if (c_.theta_cost == ThetaCost::kPeriodic) d[kTheta] = 2.0 * c_.q[1] * std::sin(xk[kTheta]);
      if (c_.q_energy > 0.0) {
        const double ai = model_.constants().a1 / model_.constants().g;
        const double e = 0.5 * ai * xk[kOmega] * xk[kOmega] + std::cos(xk[kTheta]) - 1.0;
        d[kTheta] += 2.0 * c_.q_energy * e * -std::sin(xk[kTheta]);
        d[kOmega] += 2.0 * c_.q_energy * e * ai * xk[kOmega];
      }
      if (k == n_ && w.has_terminal) {
        const double th = std::remainder(xk[kTheta], 2.0 * std::numbers::pi);
        State phi = xk;
        phi[kTheta] = 2.0 * std::sin(0.5 * th);
        State tphi = 2.0 * w.terminal * phi;
        tphi[kTheta] *= std::cos(0.5 * th);
        d += tphi;
      }
      dl.col(k) = d;
    }
    for (int j = 0; j < n_; ++j) {
      double gj = 2.0 * c_.r * x[j];
      for (int k = j + 1; k <= n_; ++k)
        for (int i = 0; i < 4; ++i) gj += dl(i, k) * S(4 * (k - 1) + i, j);
      g[j] = gj;
    }
    g[n_] = c_.slack_l1 + 2.0 * c_.slack_l2 * x[n_];
    return true;
  }
  bool eval_g(Index, const Number* x, bool, Index, Number* g) override {
    const Trajectory tr = States(x);
    const double c = StoppingGain();
    for (int k = 0; k < n_; ++k) {
      const double v = tr(kV, k + 1);
      const double y = tr(kP, k + 1) + c * v * std::abs(v);
      g[k] = y - x[n_];
      g[n_ + k] = y + x[n_];
    }
    return true;
  }
  bool eval_jac_g(Index, const Number* x, bool, Index, Index, Index* iRow, Index* jCol,
                  Number* values) override {
    const int cols = n_ + 1;
    if (values == nullptr) {
      for (int r = 0; r < 2 * n_; ++r)
        for (int j = 0; j < cols; ++j) { iRow[r * cols + j] = r; jCol[r * cols + j] = j; }
      return true;
    }
    const Eigen::MatrixXd S = DenseSensitivities(model_, x0_, U(x));
    const Trajectory tr = States(x);
    const double c = StoppingGain();
    for (int k = 0; k < n_; ++k) {
      const double dy_dv = 2.0 * c * std::abs(tr(kV, k + 1));
      for (int j = 0; j < n_; ++j) {
        const double dy = S(4 * k + kP, j) + dy_dv * S(4 * k + kV, j);
        values[k * cols + j] = dy;
        values[(n_ + k) * cols + j] = dy;
      }
      values[k * cols + n_] = -1.0;
      values[(n_ + k) * cols + n_] = 1.0;
    }
    return true;
  }
  // The Lagrangian's gradient sigma grad f + J_g^T lambda at x, analytic.
  Eigen::VectorXd LagrangianGradient(const Number* x, double sigma, const Number* lambda) {
    Eigen::VectorXd g(n_ + 1);
    eval_grad_f(n_ + 1, x, true, g.data());
    g *= sigma;
    std::vector<Number> jac(static_cast<size_t>(2 * n_ * (n_ + 1)));
    eval_jac_g(n_ + 1, x, true, 2 * n_, 0, nullptr, nullptr, jac.data());
    for (int r = 0; r < 2 * n_; ++r)
      for (int j = 0; j <= n_; ++j) g[j] += lambda[r] * jac[static_cast<size_t>(r * (n_ + 1) + j)];
    return g;
  }
  // Its Jacobian by central differences of the analytic gradient: the exact
  // Hessian of the Lagrangian up to O(h^2), so that Ipopt takes Newton steps
  // on the true NLP (not the Gauss-Newton model the SQP uses).
  bool eval_h(Index, const Number* x, bool, Number sigma, Index, const Number* lambda, bool, Index,
              Index* iRow, Index* jCol, Number* values) override {
    const int n = n_ + 1;
    if (values == nullptr) {
      int idx = 0;
      for (int i = 0; i < n; ++i)
        for (int j = 0; j <= i; ++j) { iRow[idx] = i; jCol[idx] = j; ++idx; }
      return true;
    }
    Eigen::MatrixXd H(n, n);
    std::vector<Number> xp(x, x + n);
    const double h = 1e-6;
    for (int j = 0; j < n; ++j) {
      xp[static_cast<size_t>(j)] = x[j] + h;
      const Eigen::VectorXd gp = LagrangianGradient(xp.data(), sigma, lambda);
      xp[static_cast<size_t>(j)] = x[j] - h;
      const Eigen::VectorXd gm = LagrangianGradient(xp.data(), sigma, lambda);
      xp[static_cast<size_t>(j)] = x[j];
      H.col(j) = (gp - gm) / (2 * h);
    }
    int idx = 0;
    for (int i = 0; i < n; ++i)
      for (int j = 0; j <= i; ++j) values[idx++] = 0.5 * (H(i, j) + H(j, i));
    return true;
  }
  void finalize_solution(Ipopt::SolverReturn status, Index, const Number* x, const Number*,
                         const Number*, Index, const Number*, const Number*, Number obj,
                         const Ipopt::IpoptData*, Ipopt::IpoptCalculatedQuantities*) override {
    result.solved = status == Ipopt::SUCCESS || status == Ipopt::STOP_AT_ACCEPTABLE_POINT;
    result.status = static_cast<int>(status);
    result.z = Eigen::Map<const Eigen::VectorXd>(x, n_ + 1);
    result.objective = obj;
  }
  IpoptReferenceResult result;

 private:
  EulerModel model_;
  NmpcConfig c_;
  State x0_;
  Eigen::VectorXd z0_;
  int n_;
};

}  // namespace

IpoptReferenceResult SolveWithIpopt(const EulerModel& model, const NmpcConfig& config,
                                    const State& x0, const Eigen::VectorXd& z_start) {
  Ipopt::SmartPtr<NmpcNlp> nlp = new NmpcNlp(model, config, x0, z_start);
  Ipopt::SmartPtr<Ipopt::IpoptApplication> app = IpoptApplicationFactory();
  // Exact (finite-difference) Hessian: Newton steps, quadratic convergence.
  app->Options()->SetNumericValue("tol", 1e-9);
  app->Options()->SetNumericValue("acceptable_tol", 1e-8);
  app->Options()->SetIntegerValue("max_iter", 3000);
  app->Options()->SetIntegerValue("print_level", 0);
  app->Options()->SetStringValue("nlp_scaling_method", "none");
  app->Options()->SetStringValue("sb", "yes");
  if (app->Initialize() != Ipopt::Solve_Succeeded) return {};
  app->OptimizeTNLP(nlp);
  return nlp->result;
}

}  // namespace nmpc
