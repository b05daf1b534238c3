#include "optimization/test_problems.h"

#include <cmath>
#include <initializer_list>
#include <limits>
#include <stdexcept>
#include <string>
#include <utility>

namespace fleetrhc::test {

// ---------------------------------------------------------------------------------------------
// AnalyticMinimaxProblem

AnalyticMinimaxProblem::AnalyticMinimaxProblem(int num_variables, int num_objectives,
                                               int num_constraints)
    : lower_(Eigen::VectorXd::Constant(num_variables, -std::numeric_limits<double>::infinity())),
      upper_(Eigen::VectorXd::Constant(num_variables, std::numeric_limits<double>::infinity())),
      num_variables_(num_variables),
      num_objectives_(num_objectives),
      num_constraints_(num_constraints),
      df_(Eigen::MatrixXd::Zero(num_objectives, num_variables)),
      dg_(Eigen::MatrixXd::Zero(num_constraints, num_variables)) {}

void AnalyticMinimaxProblem::Bounds(Eigen::VectorXd* lower, Eigen::VectorXd* upper) const {
  *lower = lower_;
  *upper = upper_;
}

bool AnalyticMinimaxProblem::Evaluate(const Eigen::VectorXd& x, bool with_gradients,
                                      Eigen::VectorXd* f, Eigen::VectorXd* g) {
  if (x.size() != num_variables_) {
    throw std::invalid_argument("AnalyticMinimaxProblem::Evaluate: x has " +
                                std::to_string(x.size()) + " entries, expected " +
                                std::to_string(num_variables_));
  }
  ++num_evaluations_;
  f->setZero(num_objectives_);
  g->setZero(num_constraints_);
  if (with_gradients) {
    ++num_gradient_evaluations_;
    df_.setZero();
    dg_.setZero();
    Compute(x, f, g, &df_, &dg_);
    have_gradients_ = true;
    return f->allFinite() && g->allFinite() && df_.allFinite() && dg_.allFinite();
  }
  Compute(x, f, g, nullptr, nullptr);
  return f->allFinite() && g->allFinite();
}

void AnalyticMinimaxProblem::ObjectiveGradient(int j, Eigen::Ref<Eigen::VectorXd> grad) {
  if (!have_gradients_) {
    throw std::logic_error("ObjectiveGradient before any Evaluate(x, true, ...)");
  }
  if (j < 0 || j >= num_objectives_) {
    throw std::out_of_range("ObjectiveGradient: j = " + std::to_string(j) + " not in [0, " +
                            std::to_string(num_objectives_) + ")");
  }
  if (grad.size() != num_variables_) {
    throw std::invalid_argument("ObjectiveGradient: grad has " + std::to_string(grad.size()) +
                                " entries, expected " + std::to_string(num_variables_));
  }
  grad = df_.row(j).transpose();
}

void AnalyticMinimaxProblem::ConstraintGradient(int k, Eigen::Ref<Eigen::VectorXd> grad) {
  if (!have_gradients_) {
    throw std::logic_error("ConstraintGradient before any Evaluate(x, true, ...)");
  }
  if (k < 0 || k >= num_constraints_) {
    throw std::out_of_range("ConstraintGradient: k = " + std::to_string(k) + " not in [0, " +
                            std::to_string(num_constraints_) + ")");
  }
  if (grad.size() != num_variables_) {
    throw std::invalid_argument("ConstraintGradient: grad has " + std::to_string(grad.size()) +
                                " entries, expected " + std::to_string(num_variables_));
  }
  grad = dg_.row(k).transpose();
}

namespace {

// Where the definitions were checked (see the per-problem comments for the exact places):
//  [LV]   L. Luksan, J. Vlcek, "Test Problems for Nonsmooth Unconstrained and Linearly
//         Constrained Optimization", Tech. Rep. 798, ICS AS CR, Prague, 2000. Its problems are
//         defined by Luksan's Fortran test routines: TIUD19/TFFU19/TFGU19 (unconstrained
//         nonsmooth set, problem number NEXT) and TIUD06/TAFU06/TAGU06 (unconstrained minimax
//         set); the published f* of both sets as tabulated in PyOPUS pyopus/problems/lvns.py
//         (UNS.fminTab, UMM.fminTab); x* where listed in LukFiOrcl.h (Astorino, Frangioni,
//         Gaudioso, Gorgone; NDOSolver/FiOracle), which documents the same report's problems.
//  [HS]   W. Hock, K. Schittkowski, "Test Examples for Nonlinear Programming Codes", Lecture
//         Notes in Economics and Mathematical Systems 187, Springer, 1981.
//  [CEC]  J. J. Liang et al., "Problem Definitions and Evaluation Criteria for the CEC 2006
//         Special Session on Constrained Real-Parameter Optimization", 2006 (problem g09 =
//         HS100), whose f* and x* are given to 15+ digits.
constexpr char kLv[] = "Luksan & Vlcek, Tech. Rep. 798 (2000)";

double Sq(double v) { return v * v; }

// f_2 and f_3 of CB2 and CB3 (identical in both): (2-x1)^2 + (2-x2)^2 and 2 exp(x2 - x1).
void CbCommonPieces(const Eigen::VectorXd& x, Eigen::VectorXd* f, Eigen::MatrixXd* df) {
  (*f)(1) = Sq(2.0 - x(0)) + Sq(2.0 - x(1));
  (*f)(2) = 2.0 * std::exp(x(1) - x(0));
  if (df != nullptr) {
    df->row(1) << -2.0 * (2.0 - x(0)), -2.0 * (2.0 - x(1));
    df->row(2) << -(*f)(2), (*f)(2);
  }
}

// CB2 (Charalambous/Bandler): max{x1^2 + x2^4, (2-x1)^2 + (2-x2)^2, 2 exp(x2 - x1)}.
// [LV] unconstrained nonsmooth problem 3 (TFFU19 label 30); x0 = (1, -0.1) (TIUD19);
// f* = 1.9522245; x* = (1.139286, 0.899365) (LukFiOrcl.h). [LV]'s minimax set has the same
// CB2 as its problem 1, started from (2, 2).
class Cb2Problem : public AnalyticMinimaxProblem {
 public:
  Cb2Problem() : AnalyticMinimaxProblem(2, 3, 0) {}

 protected:
  void Compute(const Eigen::VectorXd& x, Eigen::VectorXd* f, Eigen::VectorXd* /*g*/,
               Eigen::MatrixXd* df, Eigen::MatrixXd* /*dg*/) const override {
    (*f)(0) = Sq(x(0)) + Sq(Sq(x(1)));
    if (df != nullptr) df->row(0) << 2.0 * x(0), 4.0 * x(1) * x(1) * x(1);
    CbCommonPieces(x, f, df);
  }
};

// CB3: max{x1^4 + x2^2, (2-x1)^2 + (2-x2)^2, 2 exp(x2 - x1)}.
// [LV] unconstrained nonsmooth problem 4 (TFFU19 label 40); x0 = (2, 2); f* = 2 at x* = (1, 1).
class Cb3Problem : public AnalyticMinimaxProblem {
 public:
  Cb3Problem() : AnalyticMinimaxProblem(2, 3, 0) {}

 protected:
  void Compute(const Eigen::VectorXd& x, Eigen::VectorXd* f, Eigen::VectorXd* /*g*/,
               Eigen::MatrixXd* df, Eigen::MatrixXd* /*dg*/) const override {
    (*f)(0) = Sq(Sq(x(0))) + Sq(x(1));
    if (df != nullptr) df->row(0) << 4.0 * x(0) * x(0) * x(0), 2.0 * x(1);
    CbCommonPieces(x, f, df);
  }
};

// DEM (Demyanov/Malozemov): max{5 x1 + x2, -5 x1 + x2, x1^2 + x2^2 + 4 x2}.
// [LV] unconstrained nonsmooth problem 5 (TFFU19 label 50); x0 = (1, 1); f* = -3 at x* = (0, -3)
// (all three pieces active). With `lower_x2` finite, the bound x2 >= lower_x2 is added (see
// DemBoxProblem below).
class DemProblem : public AnalyticMinimaxProblem {
 public:
  explicit DemProblem(double lower_x2 = -std::numeric_limits<double>::infinity())
      : AnalyticMinimaxProblem(2, 3, 0) {
    lower_(1) = lower_x2;
  }

 protected:
  void Compute(const Eigen::VectorXd& x, Eigen::VectorXd* f, Eigen::VectorXd* /*g*/,
               Eigen::MatrixXd* df, Eigen::MatrixXd* /*dg*/) const override {
    (*f)(0) = 5.0 * x(0) + x(1);
    (*f)(1) = -5.0 * x(0) + x(1);
    (*f)(2) = Sq(x(0)) + Sq(x(1)) + 4.0 * x(1);
    if (df != nullptr) {
      df->row(0) << 5.0, 1.0;
      df->row(1) << -5.0, 1.0;
      df->row(2) << 2.0 * x(0), 2.0 * x(1) + 4.0;
    }
  }
};

// QL: max{q, q + 10 (-4 x1 - x2 + 4), q + 10 (-x1 - 2 x2 + 6)} with q = x1^2 + x2^2.
// [LV] unconstrained nonsmooth problem 6 (TFFU19 label 60); x0 = (-1, 5); f* = 7.20 at
// x* = (1.2, 2.4).
class QlProblem : public AnalyticMinimaxProblem {
 public:
  QlProblem() : AnalyticMinimaxProblem(2, 3, 0) {}

 protected:
  void Compute(const Eigen::VectorXd& x, Eigen::VectorXd* f, Eigen::VectorXd* /*g*/,
               Eigen::MatrixXd* df, Eigen::MatrixXd* /*dg*/) const override {
    const double q = Sq(x(0)) + Sq(x(1));
    (*f)(0) = q;
    (*f)(1) = q + 10.0 * (-4.0 * x(0) - x(1) + 4.0);
    (*f)(2) = q + 10.0 * (-x(0) - 2.0 * x(1) + 6.0);
    if (df != nullptr) {
      df->row(0) << 2.0 * x(0), 2.0 * x(1);
      df->row(1) << 2.0 * x(0) - 40.0, 2.0 * x(1) - 10.0;
      df->row(2) << 2.0 * x(0) - 10.0, 2.0 * x(1) - 20.0;
    }
  }
};

// LQ: max{-x1 - x2, -x1 - x2 + (x1^2 + x2^2 - 1)}.
// [LV] unconstrained nonsmooth problem 7 (TFFU19 label 70); x0 = (-0.5, -0.5);
// f* = -1.4142136 = -sqrt(2) at x* = (1/sqrt(2), 1/sqrt(2)). With `upper_x1` finite, the bound
// x1 <= upper_x1 is added (see LqBoxProblem below).
class LqProblem : public AnalyticMinimaxProblem {
 public:
  explicit LqProblem(double upper_x1 = std::numeric_limits<double>::infinity())
      : AnalyticMinimaxProblem(2, 2, 0) {
    upper_(0) = upper_x1;
  }

 protected:
  void Compute(const Eigen::VectorXd& x, Eigen::VectorXd* f, Eigen::VectorXd* /*g*/,
               Eigen::MatrixXd* df, Eigen::MatrixXd* /*dg*/) const override {
    (*f)(0) = -x(0) - x(1);
    (*f)(1) = -x(0) - x(1) + Sq(x(0)) + Sq(x(1)) - 1.0;
    if (df != nullptr) {
      df->row(0) << -1.0, -1.0;
      df->row(1) << -1.0 + 2.0 * x(0), -1.0 + 2.0 * x(1);
    }
  }
};

// Mifflin 1: -x1 + 20 max{x1^2 + x2^2 - 1, 0} = max{-x1, -x1 + 20 (x1^2 + x2^2 - 1)}.
// [LV] unconstrained nonsmooth problem 8 (TFFU19 label 80); x0 = (0.8, 0.6); f* = -1 at
// x* = (1, 0).
class Mifflin1Problem : public AnalyticMinimaxProblem {
 public:
  Mifflin1Problem() : AnalyticMinimaxProblem(2, 2, 0) {}

 protected:
  void Compute(const Eigen::VectorXd& x, Eigen::VectorXd* f, Eigen::VectorXd* /*g*/,
               Eigen::MatrixXd* df, Eigen::MatrixXd* /*dg*/) const override {
    (*f)(0) = -x(0);
    (*f)(1) = -x(0) + 20.0 * (Sq(x(0)) + Sq(x(1)) - 1.0);
    if (df != nullptr) {
      df->row(0) << -1.0, 0.0;
      df->row(1) << -1.0 + 40.0 * x(0), 40.0 * x(1);
    }
  }
};

// Mifflin 2: -x1 + 2 t + 1.75 |t| with t = x1^2 + x2^2 - 1, i.e. max{-x1 + 3.75 t, -x1 + 0.25 t}.
// [LV] unconstrained nonsmooth problem 9 (TFFU19 label 90); x0 = (-1, -1); f* = -1 at
// x* = (1, 0).
class Mifflin2Problem : public AnalyticMinimaxProblem {
 public:
  Mifflin2Problem() : AnalyticMinimaxProblem(2, 2, 0) {}

 protected:
  void Compute(const Eigen::VectorXd& x, Eigen::VectorXd* f, Eigen::VectorXd* /*g*/,
               Eigen::MatrixXd* df, Eigen::MatrixXd* /*dg*/) const override {
    const double t = Sq(x(0)) + Sq(x(1)) - 1.0;
    (*f)(0) = -x(0) + 3.75 * t;
    (*f)(1) = -x(0) + 0.25 * t;
    if (df != nullptr) {
      df->row(0) << -1.0 + 7.5 * x(0), 7.5 * x(1);
      df->row(1) << -1.0 + 0.5 * x(0), 0.5 * x(1);
    }
  }
};

// Crescent: x2 + |x1^2 + (x2-1)^2 - 1| = max{x1^2 + (x2-1)^2 + x2 - 1, -x1^2 - (x2-1)^2 + x2 + 1}.
// Nonconvex. [LV] unconstrained nonsmooth problem 2 (TFFU19 label 20); x0 = (-1.5, 2);
// f* = 0 at x* = (0, 0) (LukFiOrcl.h).
class CrescentProblem : public AnalyticMinimaxProblem {
 public:
  CrescentProblem() : AnalyticMinimaxProblem(2, 2, 0) {}

 protected:
  void Compute(const Eigen::VectorXd& x, Eigen::VectorXd* f, Eigen::VectorXd* /*g*/,
               Eigen::MatrixXd* df, Eigen::MatrixXd* /*dg*/) const override {
    const double c = Sq(x(0)) + Sq(x(1) - 1.0);
    (*f)(0) = c + x(1) - 1.0;
    (*f)(1) = -c + x(1) + 1.0;
    if (df != nullptr) {
      df->row(0) << 2.0 * x(0), 2.0 * (x(1) - 1.0) + 1.0;
      df->row(1) << -2.0 * x(0), -2.0 * (x(1) - 1.0) + 1.0;
    }
  }
};

// Shor: max_i b_i sum_j (x_j - a_ij)^2, i = 1..10, j = 1..5 (Kiwiel 1985).
// [LV] unconstrained nonsmooth problem 12 (TFFU19 label 110; a and b are TIUD19's DATA AA with
// Y(57) = 1.7, Y(58) = 2.5, Y(60) = 3.5); x0 = (0, 0, 0, 0, 1); f* = 22.600162;
// x* = (1.12434, 0.97945, 1.47770, 0.92023, 1.12429) (LukFiOrcl.h).
class ShorProblem : public AnalyticMinimaxProblem {
 public:
  ShorProblem() : AnalyticMinimaxProblem(5, 10, 0) {}

 protected:
  void Compute(const Eigen::VectorXd& x, Eigen::VectorXd* f, Eigen::VectorXd* /*g*/,
               Eigen::MatrixXd* df, Eigen::MatrixXd* /*dg*/) const override {
    static constexpr double kA[10][5] = {
        {0, 0, 0, 0, 0}, {2, 1, 1, 1, 3}, {1, 2, 1, 1, 2}, {1, 4, 1, 2, 2}, {3, 2, 1, 0, 1},
        {0, 2, 1, 0, 1}, {1, 1, 1, 1, 1}, {1, 0, 1, 2, 1}, {0, 0, 2, 1, 0}, {1, 1, 2, 0, 0}};
    static constexpr double kB[10] = {1, 5, 10, 2, 4, 3, 1.7, 2.5, 6, 3.5};
    for (int i = 0; i < 10; ++i) {
      double sum = 0.0;
      for (int j = 0; j < 5; ++j) {
        sum += Sq(x(j) - kA[i][j]);
        if (df != nullptr) (*df)(i, j) = 2.0 * kB[i] * (x(j) - kA[i][j]);
      }
      (*f)(i) = kB[i] * sum;
    }
  }
};

// Rosen-Suzuki's objective r and constraint functions c1, c2 (shared by [LV] and [HS] 43):
//   r  = x1^2 + x2^2 + 2 x3^2 + x4^2 - 5 x1 - 5 x2 - 21 x3 + 7 x4
//   c1 = x1^2 + x2^2 + x3^2 + x4^2 + x1 - x2 + x3 - x4 - 8
//   c2 = x1^2 + 2 x2^2 + x3^2 + 2 x4^2 - x1 - x4 - 10
// The third function is a x1^2 + x2^2 + x3^2 + 2 x1 - x2 - x4 - 5 with a = 1 in [LV] (TAFU06
// label 24, TFFU19 label 100) and a = 2 in [HS] 43. Both agree, with their gradients, wherever
// x1 = 0, e.g. at x* = (0, 1, 2, -1), so both have the same optimum.
void RosenSuzukiFunctions(const Eigen::VectorXd& x, double a, Eigen::Vector4d* v,
                          Eigen::Matrix4d* dv) {
  const double x1 = x(0), x2 = x(1), x3 = x(2), x4 = x(3);
  (*v)(0) =
      x1 * x1 + x2 * x2 + 2.0 * x3 * x3 + x4 * x4 - 5.0 * x1 - 5.0 * x2 - 21.0 * x3 + 7.0 * x4;
  (*v)(1) = x1 * x1 + x2 * x2 + x3 * x3 + x4 * x4 + x1 - x2 + x3 - x4 - 8.0;
  (*v)(2) = x1 * x1 + 2.0 * x2 * x2 + x3 * x3 + 2.0 * x4 * x4 - x1 - x4 - 10.0;
  (*v)(3) = a * x1 * x1 + x2 * x2 + x3 * x3 + 2.0 * x1 - x2 - x4 - 5.0;
  if (dv != nullptr) {
    dv->row(0) << 2.0 * x1 - 5.0, 2.0 * x2 - 5.0, 4.0 * x3 - 21.0, 2.0 * x4 + 7.0;
    dv->row(1) << 2.0 * x1 + 1.0, 2.0 * x2 - 1.0, 2.0 * x3 + 1.0, 2.0 * x4 - 1.0;
    dv->row(2) << 2.0 * x1 - 1.0, 4.0 * x2, 2.0 * x3, 4.0 * x4 - 1.0;
    dv->row(3) << 2.0 * a * x1 + 2.0, 2.0 * x2 - 1.0, 2.0 * x3, -1.0;
  }
}

// Rosen-Suzuki, minimax form: max{r, r + 10 c1, r + 10 c2, r + 10 c3}.
// [LV] unconstrained minimax problem 5 (TAFU06/TAGU06 label 20); x0 = (0, 0, 0, 0); f* = -44
// (UMM.fminTab); x* = (0, 1, 2, -1) (LukFiOrcl.h, for [LV]'s problem 11, the exact-penalty form
// r + 10 max{0, c1, c2, c3} of the same functions).
class RosenSuzukiMinimaxProblem : public AnalyticMinimaxProblem {
 public:
  RosenSuzukiMinimaxProblem() : AnalyticMinimaxProblem(4, 4, 0) {}

 protected:
  void Compute(const Eigen::VectorXd& x, Eigen::VectorXd* f, Eigen::VectorXd* /*g*/,
               Eigen::MatrixXd* df, Eigen::MatrixXd* /*dg*/) const override {
    Eigen::Vector4d v;
    Eigen::Matrix4d dv;
    RosenSuzukiFunctions(x, 1.0, &v, df != nullptr ? &dv : nullptr);
    (*f)(0) = v(0);
    for (int i = 1; i < 4; ++i) (*f)(i) = v(0) + 10.0 * v(i);
    if (df != nullptr) {
      df->row(0) = dv.row(0);
      for (int i = 1; i < 4; ++i) df->row(i) = dv.row(0) + 10.0 * dv.row(i);
    }
  }
};

// Rosen-Suzuki in its original constrained form, [HS] problem 43: min r s.t. c1 <= 0, c2 <= 0,
// 2 x1^2 + x2^2 + x3^2 + 2 x1 - x2 - x4 - 5 <= 0. x0 = (0, 0, 0, 0); f* = -44 at
// x* = (0, 1, 2, -1), where c1 and c3 are active (multipliers 1 and 2) and c2 = -1.
class RosenSuzukiConstrainedProblem : public AnalyticMinimaxProblem {
 public:
  RosenSuzukiConstrainedProblem() : AnalyticMinimaxProblem(4, 1, 3) {}

 protected:
  void Compute(const Eigen::VectorXd& x, Eigen::VectorXd* f, Eigen::VectorXd* g,
               Eigen::MatrixXd* df, Eigen::MatrixXd* dg) const override {
    Eigen::Vector4d v;
    Eigen::Matrix4d dv;
    RosenSuzukiFunctions(x, 2.0, &v, df != nullptr ? &dv : nullptr);
    (*f)(0) = v(0);
    *g = v.tail<3>();
    if (df != nullptr) {
      df->row(0) = dv.row(0);
      *dg = dv.bottomRows<3>();
    }
  }
};

// Wong 1 = [HS] 100: objective w and constraint functions h1..h4 (h_i <= 0):
//   w  = (x1-10)^2 + 5 (x2-12)^2 + x3^4 + 3 (x4-11)^2 + 10 x5^6 + 7 x6^2 + x7^4 - 4 x6 x7
//        - 10 x6 - 8 x7
//   h1 = 2 x1^2 + 3 x2^4 + x3 + 4 x4^2 + 5 x5 - 127
//   h2 = 7 x1 + 3 x2 + 10 x3^2 + x4 - x5 - 282
//   h3 = 23 x1 + x2^2 + 6 x6^2 - 8 x7 - 196
//   h4 = 4 x1^2 + x2^2 - 3 x1 x2 + 2 x3^2 + 5 x6 - 11 x7
// (TAFU06/TAGU06 label 50 of [LV]; the same as [HS] 100 and [CEC] g09.)
void Wong1Functions(const Eigen::VectorXd& x, Eigen::Matrix<double, 5, 1>* v,
                    Eigen::Matrix<double, 5, 7>* dv) {
  const double x1 = x(0), x2 = x(1), x3 = x(2), x4 = x(3), x5 = x(4), x6 = x(5), x7 = x(6);
  (*v)(0) = Sq(x1 - 10.0) + 5.0 * Sq(x2 - 12.0) + Sq(Sq(x3)) + 3.0 * Sq(x4 - 11.0) +
            10.0 * Sq(x5 * x5 * x5) + 7.0 * x6 * x6 + Sq(Sq(x7)) - 4.0 * x6 * x7 - 10.0 * x6 -
            8.0 * x7;
  (*v)(1) = 2.0 * x1 * x1 + 3.0 * Sq(Sq(x2)) + x3 + 4.0 * x4 * x4 + 5.0 * x5 - 127.0;
  (*v)(2) = 7.0 * x1 + 3.0 * x2 + 10.0 * x3 * x3 + x4 - x5 - 282.0;
  (*v)(3) = 23.0 * x1 + x2 * x2 + 6.0 * x6 * x6 - 8.0 * x7 - 196.0;
  (*v)(4) = 4.0 * x1 * x1 + x2 * x2 - 3.0 * x1 * x2 + 2.0 * x3 * x3 + 5.0 * x6 - 11.0 * x7;
  if (dv != nullptr) {
    dv->row(0) << 2.0 * (x1 - 10.0), 10.0 * (x2 - 12.0), 4.0 * x3 * x3 * x3, 6.0 * (x4 - 11.0),
        60.0 * Sq(Sq(x5)) * x5, 14.0 * x6 - 4.0 * x7 - 10.0, 4.0 * x7 * x7 * x7 - 4.0 * x6 - 8.0;
    dv->row(1) << 4.0 * x1, 12.0 * x2 * x2 * x2, 1.0, 8.0 * x4, 5.0, 0.0, 0.0;
    dv->row(2) << 7.0, 3.0, 20.0 * x3, 1.0, -1.0, 0.0, 0.0;
    dv->row(3) << 23.0, 2.0 * x2, 0.0, 0.0, 0.0, 12.0 * x6, -8.0;
    dv->row(4) << 8.0 * x1 - 3.0 * x2, 2.0 * x2 - 3.0 * x1, 4.0 * x3, 0.0, 0.0, 5.0, -11.0;
  }
}

// Wong 1, minimax form: max{w, w + 10 h1, ..., w + 10 h4}.
// [LV] unconstrained minimax problem 19 (TAFU06 label 50); x0 = (1, 2, 0, 4, 0, 1, 1);
// f* = 680.63006 in [LV]. The minimizer is [HS] 100's (at a feasible point every w + 10 h_i <= w,
// and HS100's multipliers (1.1397, 0, 0, 0.3686) divided by 10 sum to less than 1), so x* and f*
// are taken at full precision from [CEC] g09: f* = 680.630057374402.
class Wong1MinimaxProblem : public AnalyticMinimaxProblem {
 public:
  Wong1MinimaxProblem() : AnalyticMinimaxProblem(7, 5, 0) {}

 protected:
  void Compute(const Eigen::VectorXd& x, Eigen::VectorXd* f, Eigen::VectorXd* /*g*/,
               Eigen::MatrixXd* df, Eigen::MatrixXd* /*dg*/) const override {
    Eigen::Matrix<double, 5, 1> v;
    Eigen::Matrix<double, 5, 7> dv;
    Wong1Functions(x, &v, df != nullptr ? &dv : nullptr);
    (*f)(0) = v(0);
    for (int i = 1; i < 5; ++i) (*f)(i) = v(0) + 10.0 * v(i);
    if (df != nullptr) {
      df->row(0) = dv.row(0);
      for (int i = 1; i < 5; ++i) df->row(i) = dv.row(0) + 10.0 * dv.row(i);
    }
  }
};

// Wong 1 in its constrained form, [HS] 100: min w s.t. h1..h4 <= 0. x0 = (1, 2, 0, 4, 0, 1, 1);
// f* = 680.6300573 ([HS]) = 680.630057374402 ([CEC] g09) with h1 and h4 active.
class Wong1ConstrainedProblem : public AnalyticMinimaxProblem {
 public:
  Wong1ConstrainedProblem() : AnalyticMinimaxProblem(7, 1, 4) {}

 protected:
  void Compute(const Eigen::VectorXd& x, Eigen::VectorXd* f, Eigen::VectorXd* g,
               Eigen::MatrixXd* df, Eigen::MatrixXd* dg) const override {
    Eigen::Matrix<double, 5, 1> v;
    Eigen::Matrix<double, 5, 7> dv;
    Wong1Functions(x, &v, df != nullptr ? &dv : nullptr);
    (*f)(0) = v(0);
    *g = v.tail<4>();
    if (df != nullptr) {
      df->row(0) = dv.row(0);
      *dg = dv.bottomRows<4>();
    }
  }
};

// Hand-made, with a constraint: max{-x1, -x2} s.t. x1^2 + x2^2 - 1 <= 0 (the largest
// min{x1, x2} on the unit disk). Convex. Since min{x1, x2} <= (x1 + x2)/2 <= |x|/sqrt(2), the
// optimum is f* = -1/sqrt(2) at x* = (1, 1)/sqrt(2), both pieces and the constraint active:
// 0 = (1/2)(-1, 0) + (1/2)(0, -1) + mu (2 x*) with mu = 1/(2 sqrt(2)) > 0.
class DiskMaxMinProblem : public AnalyticMinimaxProblem {
 public:
  DiskMaxMinProblem() : AnalyticMinimaxProblem(2, 2, 1) {}

 protected:
  void Compute(const Eigen::VectorXd& x, Eigen::VectorXd* f, Eigen::VectorXd* g,
               Eigen::MatrixXd* df, Eigen::MatrixXd* dg) const override {
    (*f)(0) = -x(0);
    (*f)(1) = -x(1);
    (*g)(0) = Sq(x(0)) + Sq(x(1)) - 1.0;
    if (df != nullptr) {
      df->row(0) << -1.0, 0.0;
      df->row(1) << 0.0, -1.0;
      dg->row(0) << 2.0 * x(0), 2.0 * x(1);
    }
  }
};

// Smooth problems with one objective piece and a second-order model of it
// (MinimaxProblem::ObjectiveMetric), for the solvers that use one: the model at the x of the
// last Evaluate(x, true, ...), from Metric(x).
class MetricProblem : public AnalyticMinimaxProblem {
 public:
  bool Evaluate(const Eigen::VectorXd& x, bool with_gradients, Eigen::VectorXd* f,
                Eigen::VectorXd* g) override {
    const bool ok = AnalyticMinimaxProblem::Evaluate(x, with_gradients, f, g);
    if (with_gradients) x_ = x;
    return ok;
  }
  bool HasObjectiveMetric() const override { return true; }
  bool ObjectiveMetric(std::vector<MetricBlock>* blocks) override {
    if (x_.size() == 0) throw std::logic_error("ObjectiveMetric before any Evaluate(x, true, ...)");
    blocks->resize(1);
    (*blocks)[0].begin = 0;
    (*blocks)[0].matrix = Metric(x_);
    return true;
  }

 protected:
  MetricProblem(int n, int constraints) : AnalyticMinimaxProblem(n, 1, constraints) {}
  virtual Eigen::MatrixXd Metric(const Eigen::VectorXd& x) const = 0;

 private:
  Eigen::VectorXd x_;
};

// Rosenbrock as a sum of squares r1^2 + r2^2, r1 = 10 (x2 - x1^2), r2 = 1 - x1: Moré, Garbow &
// Hillstrom (1981), problem 1; x0 = (-1.2, 1), f* = 0 at x* = (1, 1). The metric is the
// Gauss-Newton matrix 2 J^T J.
class RosenbrockProblem : public MetricProblem {
 public:
  RosenbrockProblem() : MetricProblem(2, 0) {}

 protected:
  void Compute(const Eigen::VectorXd& x, Eigen::VectorXd* f, Eigen::VectorXd* /*g*/,
               Eigen::MatrixXd* df, Eigen::MatrixXd* /*dg*/) const override {
    const double r1 = 10.0 * (x(1) - x(0) * x(0)), r2 = 1.0 - x(0);
    (*f)(0) = r1 * r1 + r2 * r2;
    if (df != nullptr) df->row(0) << -40.0 * x(0) * r1 - 2.0 * r2, 20.0 * r1;
  }
  Eigen::MatrixXd Metric(const Eigen::VectorXd& x) const override {
    Eigen::Matrix2d J;
    J << -20.0 * x(0), 10.0, -1.0, 0.0;
    return 2.0 * J.transpose() * J;
  }
};

// [HS] problem 3: min x2 + 1e-5 (x2 - x1)^2 s.t. x2 >= 0; x0 = (10, 1); f* = 0 at x* = (0, 0).
// The metric is the exact Hessian 2e-5 [1 -1; -1 1], singular: the solver's regularisation
// carries the direction along x1 = x2.
class Hs3Problem : public MetricProblem {
 public:
  Hs3Problem() : MetricProblem(2, 0) { lower_(1) = 0.0; }

 protected:
  void Compute(const Eigen::VectorXd& x, Eigen::VectorXd* f, Eigen::VectorXd* /*g*/,
               Eigen::MatrixXd* df, Eigen::MatrixXd* /*dg*/) const override {
    const double d = x(1) - x(0);
    (*f)(0) = x(1) + 1e-5 * d * d;
    if (df != nullptr) df->row(0) << -2e-5 * d, 1.0 + 2e-5 * d;
  }
  Eigen::MatrixXd Metric(const Eigen::VectorXd& /*x*/) const override {
    Eigen::Matrix2d H;
    H << 1.0, -1.0, -1.0, 1.0;
    return 2e-5 * H;
  }
};

// [HS] problem 21: min 0.01 x1^2 + x2^2 - 100 s.t. 10 x1 - x2 - 10 >= 0, 2 <= x1 <= 50,
// -50 <= x2 <= 50; x0 = (-1, -1); f* = -99.96 at x* = (2, 0). The metric is the exact Hessian.
class Hs21Problem : public MetricProblem {
 public:
  Hs21Problem() : MetricProblem(2, 1) {
    lower_ << 2.0, -50.0;
    upper_ << 50.0, 50.0;
  }

 protected:
  void Compute(const Eigen::VectorXd& x, Eigen::VectorXd* f, Eigen::VectorXd* g,
               Eigen::MatrixXd* df, Eigen::MatrixXd* dg) const override {
    (*f)(0) = 0.01 * x(0) * x(0) + x(1) * x(1) - 100.0;
    (*g)(0) = -10.0 * x(0) + x(1) + 10.0;
    if (df != nullptr) {
      df->row(0) << 0.02 * x(0), 2.0 * x(1);
      dg->row(0) << -10.0, 1.0;
    }
  }
  Eigen::MatrixXd Metric(const Eigen::VectorXd& /*x*/) const override {
    return Eigen::Vector2d(0.02, 2.0).asDiagonal();
  }
};

// [HS] problem 35: min 9 - 8 x1 - 6 x2 - 4 x3 + 2 x1^2 + 2 x2^2 + x3^2 + 2 x1 x2 + 2 x1 x3
// s.t. x1 + x2 + 2 x3 <= 3, x >= 0; x0 = (0.5, 0.5, 0.5); f* = 1/9 at x* = (4/3, 7/9, 4/9).
// The metric is the exact (constant, positive definite) Hessian.
class Hs35Problem : public MetricProblem {
 public:
  Hs35Problem() : MetricProblem(3, 1) { lower_.setZero(); }

 protected:
  void Compute(const Eigen::VectorXd& x, Eigen::VectorXd* f, Eigen::VectorXd* g,
               Eigen::MatrixXd* df, Eigen::MatrixXd* dg) const override {
    const double x1 = x(0), x2 = x(1), x3 = x(2);
    (*f)(0) = 9.0 - 8.0 * x1 - 6.0 * x2 - 4.0 * x3 + 2.0 * x1 * x1 + 2.0 * x2 * x2 + x3 * x3 +
              2.0 * x1 * x2 + 2.0 * x1 * x3;
    (*g)(0) = x1 + x2 + 2.0 * x3 - 3.0;
    if (df != nullptr) {
      df->row(0) << -8.0 + 4.0 * x1 + 2.0 * x2 + 2.0 * x3, -6.0 + 4.0 * x2 + 2.0 * x1,
          -4.0 + 2.0 * x3 + 2.0 * x1;
      dg->row(0) << 1.0, 1.0, 2.0;
    }
  }
  Eigen::MatrixXd Metric(const Eigen::VectorXd& /*x*/) const override {
    Eigen::Matrix3d H;
    H << 4.0, 2.0, 2.0, 2.0, 4.0, 0.0, 2.0, 0.0, 2.0;
    return H;
  }
};

std::vector<TestProblem> MakeBank() {
  const double s2 = std::sqrt(2.0), s3 = std::sqrt(3.0);
  std::vector<TestProblem> bank;
  auto add = [&bank](TestProblemInfo info, std::function<std::unique_ptr<MinimaxProblem>()> make) {
    bank.push_back({std::move(info), std::move(make)});
  };
  auto vec = [](std::initializer_list<double> values) {
    Eigen::VectorXd v(static_cast<Eigen::Index>(values.size()));
    Eigen::Index i = 0;
    for (double value : values) v(i++) = value;
    return v;
  };
  const std::string lv_uns = std::string(kLv) + ", unconstrained nonsmooth problem ";
  const std::string lv_umm = std::string(kLv) + ", unconstrained minimax problem ";

  // x* to 6 decimals: rounding moves max_j f_j by at most max |grad f_j| |dx| = 3.7 * 7.1e-7.
  add({"CB2", vec({1.0, -0.1}), 1.9522245, vec({1.139286, 0.899365}),
       lv_uns + "3 (CB2); x* from LukFiOrcl.h", 3e-6},
      [] { return std::make_unique<Cb2Problem>(); });
  add({"CB3", vec({2.0, 2.0}), 2.0, vec({1.0, 1.0}), lv_uns + "4 (CB3)", 1e-12},
      [] { return std::make_unique<Cb3Problem>(); });
  add({"DEM", vec({1.0, 1.0}), -3.0, vec({0.0, -3.0}), lv_uns + "5 (DEM)", 1e-12},
      [] { return std::make_unique<DemProblem>(); });
  add({"QL", vec({-1.0, 5.0}), 7.2, vec({1.2, 2.4}), lv_uns + "6 (QL)", 1e-12},
      [] { return std::make_unique<QlProblem>(); });
  // Published f* = -1.4142136 is -sqrt(2) rounded; x* = (1, 1)/sqrt(2) exactly.
  add({"LQ", vec({-0.5, -0.5}), -s2, vec({1.0 / s2, 1.0 / s2}), lv_uns + "7 (LQ)", 1e-12},
      [] { return std::make_unique<LqProblem>(); });
  add({"Mifflin1", vec({0.8, 0.6}), -1.0, vec({1.0, 0.0}), lv_uns + "8 (Mifflin 1)", 1e-12},
      [] { return std::make_unique<Mifflin1Problem>(); });
  add({"Mifflin2", vec({-1.0, -1.0}), -1.0, vec({1.0, 0.0}), lv_uns + "9 (Mifflin 2)", 1e-12},
      [] { return std::make_unique<Mifflin2Problem>(); });
  add({"Crescent", vec({-1.5, 2.0}), 0.0, vec({0.0, 0.0}),
       lv_uns + "2 (Crescent); x* from LukFiOrcl.h", 1e-12},
      [] { return std::make_unique<CrescentProblem>(); });
  // x* to 5 decimals: |grad f_j| <= 23.3 on the four active pieces, |dx| <= 1.12e-5, so
  // max_j f_j moves by up to 2.6e-4 (it is 22.6003651 at the published x*).
  add({"Shor", vec({0.0, 0.0, 0.0, 0.0, 1.0}), 22.600162,
       vec({1.12434, 0.97945, 1.47770, 0.92023, 1.12429}),
       lv_uns + "12 (Shor; Kiwiel 1985); x* from LukFiOrcl.h", 3e-4},
      [] { return std::make_unique<ShorProblem>(); });
  add({"RosenSuzuki", vec({0.0, 0.0, 0.0, 0.0}), -44.0, vec({0.0, 1.0, 2.0, -1.0}),
       lv_umm + "5 (Rosen-Suzuki, minimax form)", 1e-12},
      [] { return std::make_unique<RosenSuzukiMinimaxProblem>(); });
  const Eigen::VectorXd wong1_x0 = vec({1.0, 2.0, 0.0, 4.0, 0.0, 1.0, 1.0});
  const Eigen::VectorXd wong1_x_star =
      vec({2.33049935147405174, 1.95137236847114592, -0.477541399510615805, 4.36572624923625874,
           -0.624486959100388983, 1.03813099410962173, 1.5942266780671519});
  add({"Wong1", wong1_x0, 680.630057374402, wong1_x_star,
       lv_umm + "19 (Wong 1, minimax form; f* = 680.63006 there); x*, f* to 15 digits from "
                "CEC 2006 g09 (= HS 100)",
       1e-9},
      [] { return std::make_unique<Wong1MinimaxProblem>(); });
  add({"RosenSuzukiHS43", vec({0.0, 0.0, 0.0, 0.0}), -44.0, vec({0.0, 1.0, 2.0, -1.0}),
       "Hock & Schittkowski (1981), problem 43 (Rosen-Suzuki, constrained)", 1e-12},
      [] { return std::make_unique<RosenSuzukiConstrainedProblem>(); });
  add({"Wong1HS100", wong1_x0, 680.630057374402, wong1_x_star,
       "Hock & Schittkowski (1981), problem 100 (Wong 1, constrained; f* = 680.6300573); "
       "x*, f* to 15 digits from CEC 2006 g09",
       1e-9},
      [] { return std::make_unique<Wong1ConstrainedProblem>(); });

  // Hand-made problems (no published source), optima derived here and in DiskMaxMinProblem's
  // comment: two with an active bound, one with an active constraint.
  //
  // DEM with x2 >= -2: max{f1, f2} >= (f1 + f2)/2 = x2 >= -2, with equality only where
  // 5 x1 + x2 = -5 x1 + x2 = -2, so f* = -2 at x* = (0, -2), f3(x*) = -4 inactive.
  add({"DEMBox", vec({1.0, 1.0}), -2.0, vec({0.0, -2.0}),
       "hand-made: " + lv_uns + "5 (DEM) with the bound x2 >= -2", 1e-12},
      [] { return std::make_unique<DemProblem>(-2.0); });
  // LQ with x1 <= 1/2 (LQ is convex): at x* = (1/2, sqrt(3)/2), on the unit circle, both pieces
  // are active and 0 = l (-1, -1) + (1 - l) (0, sqrt(3) - 1) + m (1, 0) with
  // l = m = 1 - 1/sqrt(3) in (0, 1): the KKT conditions hold, so f* = -(1 + sqrt(3))/2.
  add({"LQBox", vec({-0.5, -0.5}), -(1.0 + s3) / 2.0, vec({0.5, s3 / 2.0}),
       "hand-made: " + lv_uns + "7 (LQ) with the bound x1 <= 1/2", 1e-12},
      [] { return std::make_unique<LqProblem>(0.5); });
  add({"DiskMaxMin", vec({0.3, -0.4}), -1.0 / s2, vec({1.0 / s2, 1.0 / s2}),
       "hand-made: max{-x1, -x2} s.t. x1^2 + x2^2 <= 1", 1e-12},
      [] { return std::make_unique<DiskMaxMinProblem>(); });
  // Smooth problems with an exact Hessian as their metric (HS's x0 projected onto the bounds).
  add({"HS21", vec({2.0, -1.0}), -99.96, vec({2.0, 0.0}),
       "Hock & Schittkowski (1981), problem 21 (x0 = (-1, -1) projected onto the bounds)", 1e-12},
      [] { return std::make_unique<Hs21Problem>(); });
  add({"HS35", vec({0.5, 0.5, 0.5}), 1.0 / 9.0, vec({4.0 / 3.0, 7.0 / 9.0, 4.0 / 9.0}),
       "Hock & Schittkowski (1981), problem 35", 1e-12},
      [] { return std::make_unique<Hs35Problem>(); });
  return bank;
}

}  // namespace

void PrintTo(const TestProblem& problem, std::ostream* os) { *os << problem.info.name; }

std::vector<TestProblem> AllTestProblems() { return MakeBank(); }

std::vector<TestProblem> MetricTestProblems() {
  std::vector<TestProblem> problems;
  problems.push_back({{"Rosenbrock", Eigen::Vector2d(-1.2, 1.0), 0.0, Eigen::Vector2d(1.0, 1.0),
                       "More, Garbow & Hillstrom (1981), problem 1, as a sum of squares", 1e-12},
                      [] { return std::make_unique<RosenbrockProblem>(); }});
  problems.push_back({{"HS3", Eigen::Vector2d(10.0, 1.0), 0.0, Eigen::Vector2d(0.0, 0.0),
                       "Hock & Schittkowski (1981), problem 3", 1e-12},
                      [] { return std::make_unique<Hs3Problem>(); }});
  for (TestProblem& p : MakeBank()) {
    if (p.info.name == "HS21" || p.info.name == "HS35") problems.push_back(std::move(p));
  }
  return problems;
}

TestProblem FindTestProblem(const std::string& name) {
  for (TestProblem& problem : MakeBank()) {
    if (problem.info.name == name) return std::move(problem);
  }
  throw std::invalid_argument("FindTestProblem: no test problem named '" + name + "'");
}

}  // namespace fleetrhc::test
