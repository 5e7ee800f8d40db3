#include "controller/reduced_qp.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>

namespace nmpc {

ReducedQpSolver::ReducedQpSolver(int num_variables, int num_rows, int slack_begin, ReducedQpOptions options)
    : n_(num_variables),
      m_(num_rows),
      slack_begin_(std::clamp(slack_begin, 0, num_variables)),
      options_(options),
      inner_solver_(num_variables, num_rows, options.inner),
      inner_(num_variables, num_rows),
      fixed_(static_cast<size_t>(num_variables)),
      free_(static_cast<size_t>(num_variables)),
      position_(static_cast<size_t>(num_variables)),
      active_full_(static_cast<size_t>(2 * num_variables + num_rows)),
      inner_guess_(static_cast<size_t>(2 * num_variables + num_rows)),
      H_r_(num_variables, num_variables),
      C_r_(num_rows, num_variables),
      g_r_(num_variables),
      lb_r_(num_variables),
      ub_r_(num_variables),
      d_r_(num_rows),
      z_(num_variables),
      hz_(num_variables),
      ctl_(num_variables) {}

int ReducedQpSolver::BuildReduced(const QpProblem& qp) {
  int nf = 0;
  for (int v = 0; v < n_; ++v) {
    if (fixed_[static_cast<size_t>(v)] == 0) {
      position_[static_cast<size_t>(v)] = nf;
      free_[static_cast<size_t>(nf++)] = v;
    } else {
      position_[static_cast<size_t>(v)] = -1;
    }
  }
  for (int j = 0; j < nf; ++j) {
    const int vj = free_[static_cast<size_t>(j)];
    for (int l = 0; l < nf; ++l) H_r_(l, j) = qp.H(free_[static_cast<size_t>(l)], vj);
    g_r_[j] = qp.g[vj];
    lb_r_[j] = qp.lb[vj];
    ub_r_[j] = qp.ub[vj];
    C_r_.col(j) = qp.C.col(vj);
  }
  // The fixed part moves to the right-hand sides: g_F += H_FB z_B, d -= C_B z_B.
  d_r_ = qp.d;
  for (int v = 0; v < n_; ++v) {
    const signed char f = fixed_[static_cast<size_t>(v)];
    if (f == 0) continue;
    const double zv = f < 0 ? qp.lb[v] : qp.ub[v];
    z_[v] = zv;
    for (int j = 0; j < nf; ++j) g_r_[j] += qp.H(free_[static_cast<size_t>(j)], v) * zv;
    d_r_.noalias() -= zv * qp.C.col(v);
  }
  return nf;
}

int ReducedQpSolver::MapGuess(int nf) {
  int count = 0;
  for (int i = 0; i < active_full_count_; ++i) {
    const int c = active_full_[static_cast<size_t>(i)];
    int reduced;
    if (c < 2 * n_) {
      const bool upper = c >= n_;
      const int pos = position_[static_cast<size_t>(upper ? c - n_ : c)];
      if (pos < 0) continue;  // fixed: not a constraint of the reduced problem
      reduced = upper ? nf + pos : pos;
    } else {
      reduced = 2 * nf + (c - 2 * n_);
    }
    inner_guess_[static_cast<size_t>(count++)] = reduced;
  }
  return count;
}

QpStatus ReducedQpSolver::Solve(const QpProblem& qp, QpSolution* out, const int* guess, int guess_count) {
  const int n = n_, m = m_;
  rounds_ = 0;
  used_full_solve_ = false;
  out->iterations = 0;
  out->active_count = 0;
  if (qp.num_variables() != n || qp.num_rows() != m) {  // a caller's sizing error
    out->status = QpStatus::kNonFinite;
    return out->status;
  }

  // The guess: its bounds are fixed, the rest goes to the inner solver.
  std::fill(fixed_.begin(), fixed_.end(), 0);
  active_full_count_ = 0;
  for (int i = 0; i < guess_count && guess; ++i) {
    const int c = guess[i];
    if (c < 0 || c >= 2 * n + m) continue;
    if (c < 2 * n) {
      const bool upper = c >= n;
      const int v = upper ? c - n : c;
      const double bound = upper ? qp.ub[v] : qp.lb[v];
      if (std::isfinite(bound)) {
        if (fixed_[static_cast<size_t>(v)] == 0) {
          fixed_[static_cast<size_t>(v)] = upper ? 1 : -1;
          ++out->iterations;
        }
        continue;
      }
    }
    if (active_full_count_ < static_cast<int>(active_full_.size()))
      active_full_[static_cast<size_t>(active_full_count_++)] = c;
  }

  int inner_changes = 0;
  for (;;) {
    ++rounds_;
    bool any_fixed = std::any_of(fixed_.begin(), fixed_.end(), [](signed char f) { return f != 0; });
    if (any_fixed && rounds_ > options_.max_rounds) {
      // The full solve, warm-started with every bound that was fixed.
      for (int v = 0; v < n; ++v) {
        const signed char f = fixed_[static_cast<size_t>(v)];
        if (f == 0 || active_full_count_ >= static_cast<int>(active_full_.size())) continue;
        active_full_[static_cast<size_t>(active_full_count_++)] = f < 0 ? v : n + v;
        fixed_[static_cast<size_t>(v)] = 0;
      }
      any_fixed = false;
    }
    const int nf = BuildReduced(qp);
    if (nf == n) used_full_solve_ = true;

    QpStatus status;
    if (nf == 0) {
      // Nothing left to choose: the fixed point either satisfies the rows or not.
      status = QpStatus::kOptimal;
      for (int r = 0; r < m; ++r) {
        if (d_r_[r] < -options_.inner.feasibility_tol * (1.0 + std::abs(qp.d[r]))) status = QpStatus::kInfeasible;
      }
      inner_.lambda_rows.setZero();
      inner_.active_count = 0;
    } else {
      const int remaining = options_.inner.max_iterations - inner_changes;
      if (remaining <= 0) {
        status = QpStatus::kIterationLimit;
      } else {
        inner_solver_.set_max_iterations(remaining);
        QpView reduced(H_r_.topLeftCorner(nf, nf), g_r_.head(nf), lb_r_.head(nf), ub_r_.head(nf),
                       C_r_.topLeftCorner(m, nf), d_r_.head(m));
        // Free variables keep their order, so the mirrored columns still come first.
        reduced.mirrored_pairs = qp.mirrored_pairs;
        reduced.mirrored_columns = 0;
        while (reduced.mirrored_columns < nf &&
               free_[static_cast<size_t>(reduced.mirrored_columns)] < qp.mirrored_columns)
          ++reduced.mirrored_columns;
        const int count = MapGuess(nf);
        status = inner_solver_.Solve(reduced, &inner_, inner_guess_.data(), count);
        inner_changes += inner_.iterations;
        out->iterations += inner_.iterations;
      }
    }
    if (status == QpStatus::kInfeasible && any_fixed) {
      // The fixing, not the problem, may be at fault: free the slacks first;
      // when none was fixed, the next round is the full one.
      bool freed = false;
      for (int v = slack_begin_; v < n; ++v) {
        freed = freed || fixed_[static_cast<size_t>(v)] != 0;
        fixed_[static_cast<size_t>(v)] = 0;
      }
      if (!freed) rounds_ = std::max(rounds_, options_.max_rounds);
      continue;
    }

    // The full point and multipliers. The fixed bounds' multipliers follow
    // from stationarity H z + g - lambda_lower + lambda_upper + C^T lambda = 0.
    for (int j = 0; j < nf; ++j) z_[free_[static_cast<size_t>(j)]] = inner_.z[j];
    out->z = z_;
    out->lambda_lower.setZero();
    out->lambda_upper.setZero();
    for (int j = 0; j < nf; ++j) {
      out->lambda_lower[free_[static_cast<size_t>(j)]] = inner_.lambda_lower[j];
      out->lambda_upper[free_[static_cast<size_t>(j)]] = inner_.lambda_upper[j];
    }
    out->lambda_rows = inner_.lambda_rows;
    hz_.noalias() = qp.H * z_;
    ctl_.noalias() = qp.C.transpose() * out->lambda_rows;
    int released = 0;
    for (int v = 0; v < n; ++v) {
      const signed char f = fixed_[static_cast<size_t>(v)];
      if (f == 0) continue;
      const double stationarity = hz_[v] + qp.g[v] + ctl_[v];
      const double lambda = f < 0 ? stationarity : -stationarity;
      const double scale = 1.0 + std::abs(hz_[v]) + std::abs(qp.g[v]) + std::abs(ctl_[v]);
      if (status == QpStatus::kOptimal && lambda < -options_.release_tol * scale) {
        fixed_[static_cast<size_t>(v)] = 0;
        ++released;
      } else if (f < 0) {
        out->lambda_lower[v] = std::max(lambda, 0.0);
      } else {
        out->lambda_upper[v] = std::max(lambda, 0.0);
      }
    }

    // The active set: the fixed bounds, then the reduced problem's, renumbered.
    int q = 0;
    auto push = [&](int c) {
      if (q < static_cast<int>(out->active.size())) out->active[static_cast<size_t>(q++)] = c;
    };
    if (released == 0) {
      for (int v = 0; v < n; ++v) {
        const signed char f = fixed_[static_cast<size_t>(v)];
        if (f != 0) push(f < 0 ? v : n + v);
      }
    }
    active_full_count_ = 0;
    for (int j = 0; j < inner_.active_count; ++j) {
      const int c = inner_.active[static_cast<size_t>(j)];
      int full;
      if (c < nf) full = free_[static_cast<size_t>(c)];
      else if (c < 2 * nf) full = n + free_[static_cast<size_t>(c - nf)];
      else full = 2 * n + (c - 2 * nf);
      active_full_[static_cast<size_t>(active_full_count_++)] = full;
      if (released == 0) push(full);
    }

    if (released > 0) {
      out->iterations += released;
      continue;
    }
    out->active_count = q;
    out->objective = 0.5 * z_.dot(hz_) + qp.g.dot(z_);
    out->status = status;
    return status;
  }
}

}  // namespace nmpc
