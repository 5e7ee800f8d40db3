#include "reference/push_recovery.hpp"

#include <IpIpoptApplication.hpp>
#include <IpTNLP.hpp>

#include <algorithm>
#include <array>
#include <cmath>

#include "controller/euler_model.hpp"
#include "controller/terminal_cost.hpp"

namespace nmpc {
namespace {

// A forward-mode dual number over the five step arguments (x, u): the
// value and its partial derivatives, exact to rounding.
struct Dual {
  double v = 0.0;
  std::array<double, 5> d{};
};
Dual operator+(const Dual& a, const Dual& b) {
  Dual r{a.v + b.v, {}};
  for (size_t i = 0; i < 5; ++i) r.d[i] = a.d[i] + b.d[i];
  return r;
}
Dual operator-(const Dual& a, const Dual& b) {
  Dual r{a.v - b.v, {}};
  for (size_t i = 0; i < 5; ++i) r.d[i] = a.d[i] - b.d[i];
  return r;
}
Dual operator*(const Dual& a, const Dual& b) {
  Dual r{a.v * b.v, {}};
  for (size_t i = 0; i < 5; ++i) r.d[i] = a.d[i] * b.v + a.v * b.d[i];
  return r;
}
Dual operator*(double a, const Dual& b) {
  Dual r{a * b.v, {}};
  for (size_t i = 0; i < 5; ++i) r.d[i] = a * b.d[i];
  return r;
}
Dual operator+(const Dual& a, double b) { return Dual{a.v + b, a.d}; }
Dual operator/(const Dual& a, const Dual& b) {
  const double inv = 1.0 / b.v;
  Dual r{a.v * inv, {}};
  for (size_t i = 0; i < 5; ++i) r.d[i] = (a.d[i] - r.v * b.d[i]) * inv;
  return r;
}
Dual sin(const Dual& a) {
  const double c = std::cos(a.v);
  Dual r{std::sin(a.v), {}};
  for (size_t i = 0; i < 5; ++i) r.d[i] = c * a.d[i];
  return r;
}
Dual cos(const Dual& a) {
  const double s = std::sin(a.v);
  Dual r{std::cos(a.v), {}};
  for (size_t i = 0; i < 5; ++i) r.d[i] = -s * a.d[i];
  return r;
}

using std::cos;
using std::sin;

// Eq. (17) with the tip force, for T = double or Dual.
template <class T>
std::array<T, 4> Rhs(const PushRecoveryProblem& pr, const std::array<T, 4>& x, const T& u, double fx) {
  const LumpedConstants& c = pr.constants;
  const double phi = fx / pr.pendulum_moment_kgm;
  const T s = sin(x[1]);
  const T co = cos(x[1]);
  const T w1 = c.k1 * u - x[3] * x[3] * s - c.k2 * x[2] + phi;
  const T w2 = c.g * s - c.k3 * x[3] - (phi * pr.tip_arm_m) * co;
  const T d = (-1.0) * (co * co) + c.b;
  return {x[2], x[3], (c.a1 * w1 + w2 * co) / d, (w1 * co + c.a2 * w2) / d};
}

template <class T>
std::array<T, 4> Rk4(const PushRecoveryProblem& pr, const std::array<T, 4>& x, const T& u, double fx, double h) {
  auto add = [](const std::array<T, 4>& a, double f, const std::array<T, 4>& b) {
    std::array<T, 4> r;
    for (size_t i = 0; i < 4; ++i) r[i] = a[i] + f * b[i];
    return r;
  };
  const std::array<T, 4> k1 = Rhs(pr, x, u, fx);
  const std::array<T, 4> k2 = Rhs(pr, add(x, 0.5 * h, k1), u, fx);
  const std::array<T, 4> k3 = Rhs(pr, add(x, 0.5 * h, k2), u, fx);
  const std::array<T, 4> k4 = Rhs(pr, add(x, h, k3), u, fx);
  std::array<T, 4> r;
  for (size_t i = 0; i < 4; ++i) r[i] = x[i] + (h / 6.0) * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
  return r;
}

// The step map at y = (x, u) and its 4 x 5 Jacobian.
void StepWithJacobian(const PushRecoveryProblem& pr, const double* y, double fx, double h, State* next,
                      Eigen::Matrix<double, 4, 5>* jac) {
  std::array<Dual, 4> x;
  for (size_t i = 0; i < 4; ++i) {
    x[i].v = y[i];
    x[i].d[i] = 1.0;
  }
  Dual u{y[4], {}};
  u.d[4] = 1.0;
  const std::array<Dual, 4> r = Rk4(pr, x, u, fx, h);
  for (size_t i = 0; i < 4; ++i) {
    (*next)[static_cast<Eigen::Index>(i)] = r[i].v;
    for (size_t j = 0; j < 5; ++j) (*jac)(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(j)) = r[i].d[j];
  }
}

using Ipopt::Index;
using Ipopt::Number;
constexpr double kInf = 2e19;

class PushNlp : public Ipopt::TNLP {
 public:
  PushNlp(const PushRecoveryProblem& pr, const PushRecoveryResult& start)
      : pr_(pr), start_(start), k_(static_cast<int>(start.u.size())) {
    push_steps_ = static_cast<int>(std::lround(pr.push_s / pr.step_s));
    blind_steps_ = static_cast<int>(std::lround(pr.blind_s / pr.step_s));
  }

  int XIndex(int k) const { return 5 * k; }
  int UIndex(int k) const { return 5 * k + 4; }
  int SIndex() const { return 5 * k_ + 4; }
  double ForceAt(int k) const { return k < push_steps_ ? -pr_.force_N : 0.0; }

  bool get_nlp_info(Index& n, Index& m, Index& nnz_jac, Index& nnz_h, IndexStyleEnum& style) override {
    n = 5 * k_ + 5;
    m = 6 * k_;
    nnz_jac = 28 * k_;
    nnz_h = 15 * k_;
    style = C_STYLE;
    return true;
  }
  bool get_bounds_info(Index n, Number* xl, Number* xu, Index m, Number* gl, Number* gu) override {
    for (int i = 0; i < n; ++i) { xl[i] = -kInf; xu[i] = kInf; }
    for (int i = 0; i < 4; ++i) xl[i] = xu[i] = pr_.x0[i];
    for (int k = 0; k < k_; ++k) {
      const bool free = k >= blind_steps_;
      xl[UIndex(k)] = free ? -pr_.u_max : 0.0;
      xu[UIndex(k)] = free ? pr_.u_max : 0.0;
    }
    for (int k = 1; k < k_; ++k) {
      xl[XIndex(k) + kTheta] = -pr_.theta_limit_rad;
      xu[XIndex(k) + kTheta] = pr_.theta_limit_rad;
    }
    for (int i = 1; i < 4; ++i) xl[XIndex(k_) + i] = xu[XIndex(k_) + i] = 0.0;  // upright at rest
    xl[SIndex()] = 0.0;
    for (int r = 0; r < 4 * k_; ++r) gl[r] = gu[r] = 0.0;
    for (int k = 0; k < k_; ++k) {
      gl[4 * k_ + 2 * k] = -kInf;  // p_{k+1} - s <= 0
      gu[4 * k_ + 2 * k] = 0.0;
      gl[4 * k_ + 2 * k + 1] = 0.0;  // p_{k+1} + s >= 0
      gu[4 * k_ + 2 * k + 1] = kInf;
    }
    (void)m;
    return true;
  }
  bool get_starting_point(Index, bool, Number* x, bool, Number*, Number*, Index, bool, Number*) override {
    for (int k = 0; k <= k_; ++k)
      for (int i = 0; i < 4; ++i) x[XIndex(k) + i] = start_.x(i, k);
    for (int k = 0; k < k_; ++k) x[UIndex(k)] = start_.u[k];
    x[SIndex()] = start_.peak_p;
    return true;
  }
  bool eval_f(Index, const Number* x, bool, Number& f) override {
    f = x[SIndex()];
    for (int k = 0; k < k_; ++k) f += pr_.input_weight * pr_.step_s * x[UIndex(k)] * x[UIndex(k)];
    return true;
  }
  bool eval_grad_f(Index n, const Number* x, bool, Number* g) override {
    for (int i = 0; i < n; ++i) g[i] = 0.0;
    g[SIndex()] = 1.0;
    for (int k = 0; k < k_; ++k) g[UIndex(k)] = 2.0 * pr_.input_weight * pr_.step_s * x[UIndex(k)];
    return true;
  }
  bool eval_g(Index, const Number* x, bool, Index, Number* g) override {
    for (int k = 0; k < k_; ++k) {
      std::array<double, 4> xs{x[XIndex(k)], x[XIndex(k) + 1], x[XIndex(k) + 2], x[XIndex(k) + 3]};
      const std::array<double, 4> next = Rk4(pr_, xs, x[UIndex(k)], ForceAt(k), pr_.step_s);
      for (int i = 0; i < 4; ++i) g[4 * k + i] = x[XIndex(k + 1) + i] - next[static_cast<size_t>(i)];
      const double p = x[XIndex(k + 1)];
      g[4 * k_ + 2 * k] = p - x[SIndex()];
      g[4 * k_ + 2 * k + 1] = p + x[SIndex()];
    }
    return true;
  }
  bool eval_jac_g(Index, const Number* x, bool, Index, Index, Index* iRow, Index* jCol, Number* values) override {
    int idx = 0;
    if (values == nullptr) {
      for (int k = 0; k < k_; ++k) {
        for (int i = 0; i < 4; ++i) {
          for (int j = 0; j < 5; ++j) { iRow[idx] = 4 * k + i; jCol[idx] = XIndex(k) + j; ++idx; }
          iRow[idx] = 4 * k + i; jCol[idx] = XIndex(k + 1) + i; ++idx;
        }
      }
      for (int k = 0; k < k_; ++k) {
        for (int r = 0; r < 2; ++r) {
          iRow[idx] = 4 * k_ + 2 * k + r; jCol[idx] = XIndex(k + 1); ++idx;
          iRow[idx] = 4 * k_ + 2 * k + r; jCol[idx] = SIndex(); ++idx;
        }
      }
      return true;
    }
    for (int k = 0; k < k_; ++k) {
      State next;
      Eigen::Matrix<double, 4, 5> jac;
      StepWithJacobian(pr_, x + XIndex(k), ForceAt(k), pr_.step_s, &next, &jac);
      for (int i = 0; i < 4; ++i) {
        for (int j = 0; j < 5; ++j) values[idx++] = -jac(i, j);
        values[idx++] = 1.0;
      }
    }
    for (int k = 0; k < k_; ++k) {
      values[idx++] = 1.0;
      values[idx++] = -1.0;
      values[idx++] = 1.0;
      values[idx++] = 1.0;
    }
    return true;
  }
  // Each defect's Hessian -sum_i lambda_i d^2 RK4_i / dy^2 over y = (x_k,
  // u_k), by central differences of the exact Jacobians, plus the input
  // weight's 2 w h on u_k.
  bool eval_h(Index, const Number* x, bool, Number sigma, Index, const Number* lambda, bool, Index, Index* iRow,
              Index* jCol, Number* values) override {
    int idx = 0;
    if (values == nullptr) {
      for (int k = 0; k < k_; ++k)
        for (int i = 0; i < 5; ++i)
          for (int j = 0; j <= i; ++j) { iRow[idx] = XIndex(k) + i; jCol[idx] = XIndex(k) + j; ++idx; }
      return true;
    }
    const double h = 1e-6;
    for (int k = 0; k < k_; ++k) {
      Eigen::Map<const Eigen::Vector4d> lam(lambda + 4 * k);
      std::array<double, 5> y;
      for (size_t j = 0; j < 5; ++j) y[j] = x[XIndex(k) + static_cast<int>(j)];
      Eigen::Matrix<double, 5, 5> H;
      for (int j = 0; j < 5; ++j) {
        State next;
        Eigen::Matrix<double, 4, 5> jp, jm;
        const double yj = y[static_cast<size_t>(j)];
        y[static_cast<size_t>(j)] = yj + h;
        StepWithJacobian(pr_, y.data(), ForceAt(k), pr_.step_s, &next, &jp);
        y[static_cast<size_t>(j)] = yj - h;
        StepWithJacobian(pr_, y.data(), ForceAt(k), pr_.step_s, &next, &jm);
        y[static_cast<size_t>(j)] = yj;
        H.col(j) = -((jp - jm).transpose() * lam) / (2.0 * h);
      }
      H(4, 4) += sigma * 2.0 * pr_.input_weight * pr_.step_s;
      for (int i = 0; i < 5; ++i)
        for (int j = 0; j <= i; ++j) values[idx++] = 0.5 * (H(i, j) + H(j, i));
    }
    return true;
  }
  void finalize_solution(Ipopt::SolverReturn status, Index, const Number* x, const Number*, const Number*, Index,
                         const Number*, const Number*, Number, const Ipopt::IpoptData*,
                         Ipopt::IpoptCalculatedQuantities*) override {
    result.solved = status == Ipopt::SUCCESS || status == Ipopt::STOP_AT_ACCEPTABLE_POINT;
    result.status = static_cast<int>(status);
    result.u.resize(k_);
    result.x.resize(4, k_ + 1);
    for (int k = 0; k <= k_; ++k)
      for (int i = 0; i < 4; ++i) result.x(i, k) = x[XIndex(k) + i];
    for (int k = 0; k < k_; ++k) result.u[k] = x[UIndex(k)];
    result.peak_p = result.x.row(kP).cwiseAbs().maxCoeff();
  }
  PushRecoveryResult result;

 private:
  PushRecoveryProblem pr_;
  PushRecoveryResult start_;
  int k_;
  int push_steps_ = 0;
  int blind_steps_ = 0;
};

int Steps(const PushRecoveryProblem& pr) { return static_cast<int>(std::lround(pr.horizon_s / pr.step_s)); }

// The clipped upright LQR (designed on the Euler map of the grid's step)
// rolled out through the push: a start for Ipopt.
PushRecoveryResult LqrStart(const PushRecoveryProblem& pr) {
  const int steps = Steps(pr);
  const int push_steps = static_cast<int>(std::lround(pr.push_s / pr.step_s));
  const int blind_steps = static_cast<int>(std::lround(pr.blind_s / pr.step_s));
  const EulerModel model(pr.constants, pr.step_s, 4);
  State q;
  q << 1.0, 10.0, 0.1, 0.1;
  const Eigen::RowVector4d gain = UprightLqrGain(model, UprightRiccatiMatrix(model, q, 0.1), 0.1);
  PushRecoveryResult r;
  r.u.resize(steps);
  r.x.resize(4, steps + 1);
  State x = pr.x0;
  r.x.col(0) = x;
  for (int k = 0; k < steps; ++k) {
    const bool free = k >= blind_steps;
    r.u[k] = free ? std::clamp(gain.dot(x), -pr.u_max, pr.u_max) : 0.0;
    x = PushedRk4Step(pr, x, r.u[k], k < push_steps ? -pr.force_N : 0.0, pr.step_s);
    r.x.col(k + 1) = x;
  }
  r.peak_p = r.x.row(kP).cwiseAbs().maxCoeff();
  return r;
}

}  // namespace

State PushedRhs(const PushRecoveryProblem& pr, const State& x, double u, double fx) {
  const std::array<double, 4> r = Rhs(pr, std::array<double, 4>{x[0], x[1], x[2], x[3]}, u, fx);
  return State(r[0], r[1], r[2], r[3]);
}

State PushedRk4Step(const PushRecoveryProblem& pr, const State& x, double u, double fx, double h) {
  const std::array<double, 4> r = Rk4(pr, std::array<double, 4>{x[0], x[1], x[2], x[3]}, u, fx, h);
  return State(r[0], r[1], r[2], r[3]);
}

PushRecoveryResult SolvePushRecovery(const PushRecoveryProblem& pr, const PushRecoveryResult* start) {
  const PushRecoveryResult guess =
      start != nullptr && start->u.size() == Steps(pr) ? *start : LqrStart(pr);
  Ipopt::SmartPtr<PushNlp> nlp = new PushNlp(pr, guess);
  Ipopt::SmartPtr<Ipopt::IpoptApplication> app = IpoptApplicationFactory();
  app->Options()->SetNumericValue("tol", 1e-8);
  app->Options()->SetNumericValue("acceptable_tol", 1e-6);
  app->Options()->SetIntegerValue("max_iter", 3000);
  app->Options()->SetIntegerValue("print_level", 0);
  app->Options()->SetStringValue("sb", "yes");
  app->Options()->SetStringValue("mu_strategy", "adaptive");
  if (app->Initialize() != Ipopt::Solve_Succeeded) return {};
  app->OptimizeTNLP(nlp);
  return nlp->result;
}

}  // namespace nmpc
