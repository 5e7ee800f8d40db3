#include "plant/reference_plant.hpp"

#include <cvode/cvode.h>
#include <nvector/nvector_serial.h>
#include <sundials/sundials_context.h>
#include <sunlinsol/sunlinsol_dense.h>
#include <sunmatrix/sunmatrix_dense.h>

#include <cmath>
#include <stdexcept>
#include <string>

#include "plant/contract.hpp"

namespace nmpc {

struct ReferencePlant::Sundials {
  SUNContext ctx = nullptr;
  N_Vector y = nullptr;
  SUNMatrix jac = nullptr;
  SUNLinearSolver ls = nullptr;
  void* cvode = nullptr;

  ~Sundials() {
    if (cvode) CVodeFree(&cvode);
    if (ls) SUNLinSolFree(ls);
    if (jac) SUNMatDestroy(jac);
    if (y) N_VDestroy(y);
    if (ctx) SUNContext_Free(&ctx);
  }
};

struct ReferencePlantCallbacks {
  static int Rhs(sunrealtype /*t*/, N_Vector y, N_Vector ydot, void* user) {
    const auto* self = static_cast<const ReferencePlant*>(user);
    const Eigen::Map<const State> x(N_VGetArrayPointer(y));
    Eigen::Map<State>(N_VGetArrayPointer(ydot)) = CartPoleRhs(self->constants_, x, self->u_);
    return 0;
  }
  static int Jac(sunrealtype /*t*/, N_Vector y, N_Vector /*fy*/, SUNMatrix J, void* user,
                 N_Vector, N_Vector, N_Vector) {
    const auto* self = static_cast<const ReferencePlant*>(user);
    const Eigen::Map<const State> x(N_VGetArrayPointer(y));
    State xdot, dgdu;
    StateMatrix dgdx;
    CartPoleRhsJacobians(self->constants_, x, self->u_, &xdot, &dgdx, &dgdu);
    // SUNDIALS dense matrices are column-major, as Eigen's default.
    Eigen::Map<StateMatrix>(SUNDenseMatrix_Data(J)) = dgdx;
    return 0;
  }
};

namespace {
void Check(int flag, const char* what) {
  if (flag < 0) throw std::runtime_error(std::string("CVODE: ") + what + " failed, flag " + std::to_string(flag));
}
}  // namespace

ReferencePlant::ReferencePlant(const LumpedConstants& constants,
                               const ReferencePlantOptions& options)
    : constants_(constants), options_(options), s_(std::make_unique<Sundials>()) {
  auto positive = [](double v) { return std::isfinite(v) && v > 0.0; };
  NMPC_DEMAND(positive(options.relative_tolerance) && positive(options.absolute_tolerance),
              "ReferencePlant: tolerances {} (relative) and {} (absolute) must be finite and > 0",
              options.relative_tolerance, options.absolute_tolerance);
  Check(SUNContext_Create(nullptr, &s_->ctx), "SUNContext_Create");
  s_->y = N_VNew_Serial(4, s_->ctx);
  s_->jac = SUNDenseMatrix(4, 4, s_->ctx);
  s_->ls = SUNLinSol_Dense(s_->y, s_->jac, s_->ctx);
  s_->cvode = CVodeCreate(CV_ADAMS, s_->ctx);
  if (!s_->y || !s_->jac || !s_->ls || !s_->cvode) throw std::runtime_error("CVODE: allocation failed");
  N_VConst(0.0, s_->y);
  Check(CVodeInit(s_->cvode, &ReferencePlantCallbacks::Rhs, 0.0, s_->y), "CVodeInit");
  Check(CVodeSetUserData(s_->cvode, this), "CVodeSetUserData");
  Check(CVodeSStolerances(s_->cvode, options_.relative_tolerance, options_.absolute_tolerance),
        "CVodeSStolerances");
  Check(CVodeSetLinearSolver(s_->cvode, s_->ls, s_->jac), "CVodeSetLinearSolver");
  Check(CVodeSetJacFn(s_->cvode, &ReferencePlantCallbacks::Jac), "CVodeSetJacFn");
  Check(CVodeSetMaxNumSteps(s_->cvode, 100000), "CVodeSetMaxNumSteps");
}

ReferencePlant::~ReferencePlant() = default;

void ReferencePlant::Reset(const State& x0) {
  NMPC_DEMAND(x0.allFinite(), "ReferencePlant::Reset: the state ({}, {}, {}, {}) is not finite", x0[0], x0[1], x0[2],
              x0[3]);
  x_ = x0;
  t_ = 0.0;
  u_ = 0.0;
  needs_reinit_ = true;
}

void ReferencePlant::Advance(double dt, double u) {
  NMPC_DEMAND(std::isfinite(dt) && std::isfinite(u), "ReferencePlant::Advance: dt = {} s, u = {}", dt, u);
  if (!(dt > 0.0)) return;
  // The input jumps between samples: restart the multistep method there
  // rather than let it integrate across the discontinuity.
  if (u != u_ || needs_reinit_) {
    u_ = u;
    Eigen::Map<State>(N_VGetArrayPointer(s_->y)) = x_;
    Check(CVodeReInit(s_->cvode, t_, s_->y), "CVodeReInit");
    needs_reinit_ = false;
  }
  const double t_end = t_ + dt;
  Check(CVodeSetStopTime(s_->cvode, t_end), "CVodeSetStopTime");
  sunrealtype t_reached = t_;
  Check(CVode(s_->cvode, t_end, s_->y, &t_reached, CV_NORMAL), "CVode");
  x_ = Eigen::Map<const State>(N_VGetArrayPointer(s_->y));
  t_ = t_end;
}

}  // namespace nmpc
