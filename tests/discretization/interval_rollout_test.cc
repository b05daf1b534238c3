// Interval rollouts: for every model (the built-ins and a dense-Jacobian one), both
// integrators, random boxes of controls and random control sequences inside them, the point
// rollout's states and sensitivities lie in the enclosures; and a box that is a point encloses
// the point rollout to rounding.
#include "fleetrhc/discretization/interval_rollout.h"

#include <gtest/gtest.h>

#include <memory>
#include <random>
#include <string>
#include <vector>

#include "fleetrhc/discretization/fleet.h"
#include "fleetrhc/discretization/rollout.h"
#include "fleetrhc/models/builtin_models.h"
#include "test_util.h"

namespace fleetrhc {
namespace {

struct Case {
  std::string model;
  Integrator integrator;
};

std::shared_ptr<const VehicleModel> ModelOf(const std::string& name) {
  if (name == "quadratic_drag") return std::make_shared<const test::QuadraticDragModel>();
  return test::MakeBuiltinModel(name);
}

class IntervalRolloutTest : public ::testing::TestWithParam<Case> {};

TEST_P(IntervalRolloutTest, EnclosesStatesAndSensitivitiesOfEveryControlInTheBox) {
  const std::shared_ptr<const VehicleModel> model = ModelOf(GetParam().model);
  const Fleet fleet({model});
  TimeGrid grid(2.0, 10, 2.0);
  grid.set_integrator(GetParam().integrator);
  const int K = 7, n = model->StateDim(), m = model->InputDim(), N = grid.steps();
  IntervalRollout enclosure(*model, grid, K);
  FleetTrajectory point(fleet, grid);
  std::mt19937 rng(5);
  for (int trial = 0; trial < 40; ++trial) {
    const Eigen::VectorXd zeta = test::RandomState(*model, &rng);
    // A box per step: random sub-boxes of the input box, some of them points.
    std::vector<double> lower(K * m), upper(K * m);
    for (int j = 0; j < K; ++j) {
      for (int c = 0; c < m; ++c) {
        const double a = test::Uniform(model->InputLower()(c), model->InputUpper()(c), &rng);
        const double b = trial % 5 == 0 ? a
                                         : test::Uniform(model->InputLower()(c),
                                                         model->InputUpper()(c), &rng);
        lower[j * m + c] = std::min(a, b);
        upper[j * m + c] = std::max(a, b);
      }
    }
    ASSERT_TRUE(enclosure.Compute(zeta.data(), lower.data(), upper.data(), true));
    for (int sample = 0; sample < 20; ++sample) {
      Eigen::VectorXd u = Eigen::VectorXd::Zero(N * m);
      for (int j = 0; j < K; ++j) {
        for (int c = 0; c < m; ++c) {
          u(j * m + c) = sample == 0 ? lower[j * m + c]
                                     : test::Uniform(lower[j * m + c], upper[j * m + c], &rng);
        }
      }
      point.Compute(zeta, u);
      for (int k = 0; k <= K; ++k) {
        const auto x = point.State(0, k);
        for (int c = 0; c < n; ++c) {
          ASSERT_TRUE(enclosure.State(k, c).Contains(x(c)))
              << GetParam().model << " k = " << k << " state " << c << " = " << x(c)
              << " not in " << enclosure.State(k, c);
        }
        const auto s = point.ControlSensitivity(0, k);
        for (int c = 0; c < n; ++c) {
          for (int j = 0; j < k; ++j) {
            for (int e = 0; e < m; ++e) {
              ASSERT_TRUE(enclosure.Sensitivity(k, c, j, e).Contains(s(c, j * m + e)))
                  << GetParam().model << " dz(" << k << ")_" << c << "/du(" << j << ")_" << e
                  << " = " << s(c, j * m + e) << " not in " << enclosure.Sensitivity(k, c, j, e);
            }
          }
        }
      }
    }
  }
}

TEST_P(IntervalRolloutTest, APointBoxEnclosesThePointRolloutTightly) {
  const std::shared_ptr<const VehicleModel> model = ModelOf(GetParam().model);
  const Fleet fleet({model});
  TimeGrid grid(2.0, 10, 2.0);
  grid.set_integrator(GetParam().integrator);
  const int K = 10, n = model->StateDim(), m = model->InputDim();
  IntervalRollout enclosure(*model, grid, K);
  FleetTrajectory point(fleet, grid);
  std::mt19937 rng(6);
  const Eigen::VectorXd zeta = test::RandomState(*model, &rng);
  Eigen::VectorXd u(K * m);
  for (int j = 0; j < K; ++j) u.segment(j * m, m) = test::RandomInput(*model, &rng);
  ASSERT_TRUE(enclosure.Compute(zeta.data(), u.data(), u.data(), false));
  point.Compute(zeta, u);
  for (int c = 0; c < n; ++c) {
    const double x = point.State(0, K)(c);
    EXPECT_TRUE(enclosure.State(K, c).Contains(x));
    EXPECT_LE(enclosure.State(K, c).width(), 1e-11 * (1.0 + std::abs(x)));
  }
}

std::vector<Case> AllCases() {
  std::vector<Case> cases;
  std::vector<std::string> names = BuiltinModelNames();
  names.push_back("quadratic_drag");
  for (const std::string& name : names) {
    cases.push_back({name, Integrator::kEuler});
    cases.push_back({name, Integrator::kRk4});
  }
  return cases;
}

INSTANTIATE_TEST_SUITE_P(EveryModelBothIntegrators, IntervalRolloutTest,
                         ::testing::ValuesIn(AllCases()),
                         [](const ::testing::TestParamInfo<Case>& param_info) {
                           return param_info.param.model + "_" + ToString(param_info.param.integrator);
                         });

}  // namespace
}  // namespace fleetrhc
