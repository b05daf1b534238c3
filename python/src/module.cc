// fleetrhc._fleetrhc: the C++ side of the Python package (python/fleetrhc/__init__.py wraps
// it). Each call returns the JSON document the CLI writes for the same inputs (as text), so
// that the two cannot drift apart, and its large arrays (controls, positions, states, the
// run's columns) as numpy arrays that own the C++ buffers (moved, not copied); the package
// uses those rather than rebuilding them from the document. Input arrays are copied once,
// straight from numpy's buffer (C-contiguous float64; others are converted first). Solves run
// with the GIL released.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/eigen.h>
#include <pybind11/stl.h>

#include <cmath>
#include <memory>
#include <algorithm>
#include <cstdint>
#include <optional>
#include <type_traits>
#include <vector>
#include <string>

#include "fleetrhc/io/config.h"
#include "fleetrhc/io/input_error.h"
#include "fleetrhc/io/json_io.h"
#include "fleetrhc/io/scenario.h"
#include "fleetrhc/io/simulation_report.h"
#include "fleetrhc/problem/fleet_problem.h"
#include "fleetrhc/rhc/controller.h"
#include "fleetrhc/rhc/simulation.h"
#include "fleetrhc/discretization/rollout.h"
#include "fleetrhc/safety/evaluation_store.h"
#include "fleetrhc/safety/initial_state_sampler.h"
#include "fleetrhc/safety/phi3.h"
#include "fleetrhc/safety/psi_search.h"
#include "fleetrhc/safety/psi_verification.h"

namespace py = pybind11;

namespace fleetrhc::python {
namespace {

using Array = py::array_t<double, py::array::c_style | py::array::forcecast>;

// A numpy array of `shape` that takes over `values` (moved, not copied): numpy frees them
// with the array. `dtype` defaults to the element type's.
template <typename Values>
py::array Adopt(Values&& values, std::vector<py::ssize_t> shape,
                std::optional<py::dtype> dtype = std::nullopt) {
  using Owned = std::decay_t<Values>;
  using T = typename Owned::value_type;
  py::ssize_t count = 1;
  for (py::ssize_t n : shape) count *= n;
  if (count != static_cast<py::ssize_t>(values.size())) {
    throw std::logic_error("Adopt: " + std::to_string(values.size()) + " values for a shape of " +
                           std::to_string(count));
  }
  auto owned = std::make_unique<Owned>(std::forward<Values>(values));
  const T* data = owned->data();
  py::capsule free_when_done(owned.get(), [](void* p) { delete static_cast<Owned*>(p); });
  owned.release();  // the capsule owns it now
  return py::array(dtype ? *dtype : py::dtype::of<T>(), std::move(shape), {}, data, free_when_done);
}

// The stacked controls of fleet.h as (N_v, N, m): a view of them (no copy) when every vehicle
// has m inputs, since then the stacking is row-major; null when the input dimensions differ.
py::object ControlsArray(const Fleet& fleet, int steps, Eigen::VectorXd&& u) {
  for (int i = 1; i < fleet.size(); ++i) {
    if (fleet.input_dim(i) != fleet.input_dim(0)) return py::none();
  }
  if (u.size() != fleet.total_control_dim(steps)) return py::none();
  return Adopt(std::move(u), {fleet.size(), steps, fleet.input_dim(0)});
}

// (N_v, n) initial states -> the stacked zeta of fleet.h, checked against the fleet.
Eigen::VectorXd StackStates(const Fleet& fleet, const Array& states) {
  if (states.ndim() != 2 || states.shape(0) != fleet.size()) {
    throw InputError("zeta: expected an array of shape (" + std::to_string(fleet.size()) +
                     ", n), one row of initial state per vehicle");
  }
  const int n = static_cast<int>(states.shape(1));
  Eigen::VectorXd zeta(fleet.total_state_dim());
  for (int i = 0; i < fleet.size(); ++i) {
    if (fleet.state_dim(i) != n) {
      throw InputError("zeta: vehicle " + std::to_string(i) + " has " +
                       std::to_string(fleet.state_dim(i)) + " state entries, the array " +
                       std::to_string(n));
    }
  }
  // The stacking of fleet.h is row-major (N_v, n): one copy straight from numpy's buffer.
  zeta = Eigen::Map<const Eigen::VectorXd>(states.data(), zeta.size());
  if (!zeta.allFinite()) throw InputError("zeta: expected finite states");
  return zeta;
}

// (N_v, N, m) controls -> the stacked controls of fleet.h.
Eigen::VectorXd StackControls(const Fleet& fleet, int steps, const Array& controls) {
  if (controls.ndim() != 3 || controls.shape(0) != fleet.size() || controls.shape(1) != steps) {
    throw InputError("controls: expected an array of shape (" + std::to_string(fleet.size()) +
                     ", " + std::to_string(steps) + ", m): per vehicle, per step k = 0..N-1");
  }
  const int m = static_cast<int>(controls.shape(2));
  Eigen::VectorXd u(fleet.total_control_dim(steps));
  for (int i = 0; i < fleet.size(); ++i) {
    if (fleet.input_dim(i) != m) {
      throw InputError("controls: vehicle " + std::to_string(i) + " has " +
                       std::to_string(fleet.input_dim(i)) + " inputs, the array " +
                       std::to_string(m));
    }
  }
  // With every vehicle's m equal the stacking is row-major (N_v, N, m).
  u = Eigen::Map<const Eigen::VectorXd>(controls.data(), u.size());
  if (!u.allFinite()) throw InputError("controls: expected finite inputs");
  return u;
}

// The problem with the terminal separation in force: r= if given, else the config's; checked
// with every rule on the problem (CheckProblemSpec), as the CLI checks it after its flags.
ProblemSpec ProblemWith(const Config& config, std::optional<double> r) {
  ProblemSpec problem = config.problem;
  if (r) problem.safety.r = *r;
  if (const auto v = CheckProblemSpec(problem, config.grid, config.fleet->position_dim())) {
    throw InputError((r ? "r=: " : config.source + ": ") + v->ToString());
  }
  return problem;
}

// (the phi3 document of `fleetrhc phi3 --json` as text, its controls (N_v, N, m) or None).
py::tuple Phi3(const Config& config, const Array& states, std::optional<double> r,
               const std::string& backend, int starts) {
  Phi3Options options;
  if (!FromString(backend, &options.backend)) {
    throw InputError("backend=: found '" + backend + "': expected 'polak-he' or 'ipopt'");
  }
  if (starts != -1) {
    if (starts < 1 || starts > 10000) {
      throw InputError("starts=: found " + std::to_string(starts) + ": expected 1 to 10000");
    }
    options.local_solves = starts;
    options.adaptive = false;
  }
  const Fleet& fleet = *config.fleet;
  if (fleet.size() < 2) throw InputError(config.source + ": fleet: phi3 needs at least 2 vehicles");
  const Eigen::VectorXd zeta = StackStates(fleet, states);
  const ProblemSpec problem = ProblemWith(config, r);
  std::string error;
  if (!CheckInitialState(fleet, InitialRegionOf(problem, problem.safety.r), zeta, &error,
                         nullptr)) {
    throw InputError("zeta: " + error);
  }
  Phi3Result result;
  {
    py::gil_scoped_release release;
    Phi3Solver solver(fleet, config.grid, problem, options);
    result = solver.Solve(zeta);
  }
  const std::string doc = Phi3ResultToJson(fleet, config.grid.steps(), result, options.backend,
                                            problem.safety.separation)
                              .dump();
  return py::make_tuple(doc, ControlsArray(fleet, config.grid.steps(), std::move(result.controls)));
}

// (the rollout document as text, positions (N_v, N+1, d), states (N_v, N+1, n) or None).
py::tuple Rollout(const Config& config, const Array& states, const Array& controls,
                  std::optional<double> r, double tolerance) {
  const Fleet& fleet = *config.fleet;
  if (!(tolerance >= 0.0) || !std::isfinite(tolerance)) {
    throw InputError("tolerance=: found " + std::to_string(tolerance) +
                     ": expected a finite number >= 0");
  }
  const Eigen::VectorXd zeta = StackStates(fleet, states);
  const Eigen::VectorXd u = StackControls(fleet, config.grid.steps(), controls);
  const ProblemSpec problem = ProblemWith(config, r);
  RolloutOptions options;
  options.control_sensitivities = false;
  FleetTrajectory trajectory(fleet, config.grid, options);
  trajectory.Compute(zeta, u);
  const int N = config.grid.steps(), d = fleet.position_dim(), n = fleet.state_dim(0);
  std::vector<double> positions, trajectory_states;
  positions.reserve(static_cast<size_t>(fleet.size()) * (N + 1) * d);
  trajectory_states.reserve(static_cast<size_t>(fleet.size()) * (N + 1) * n);
  for (int i = 0; i < fleet.size(); ++i) {
    for (int k = 0; k <= N; ++k) {
      for (int a = 0; a < d; ++a) positions.push_back(trajectory.Position(i, k, a));
      const auto x = trajectory.State(i, k);
      trajectory_states.insert(trajectory_states.end(), x.data(), x.data() + x.size());
    }
  }
  // StackStates has checked that every vehicle has n states.
  return py::make_tuple(RolloutReport(trajectory, problem, config.vehicle_names, tolerance).dump(),
                        Adopt(std::move(positions), {fleet.size(), N + 1, d}),
                        Adopt(std::move(trajectory_states), {fleet.size(), N + 1, n}));
}


// psi (43) for each r, as `fleetrhc psi CONFIG --r R,... --samples S --seed SEED --threads T
// --no-db` computes it (the same options, search and re-verification): the "results" of its
// JSON. `progress` (may be None) gets a dict per report; Ctrl-C ends the search between
// batches (KeyboardInterrupt).
std::string Psi(const Config& config, const std::vector<double>& radii, int samples, int64_t seed,
                int threads, bool verify, const py::object& progress) {
  const Fleet& fleet = *config.fleet;
  if (fleet.size() < 2) throw InputError(config.source + ": fleet: psi needs at least 2 vehicles");
  if (radii.empty()) throw InputError("r=: expected at least one terminal separation");
  if (samples < 1 || samples > 10000000) {
    throw InputError("samples=: found " + std::to_string(samples) + ": expected 1 to 10000000");
  }
  if (seed < 0) throw InputError("seed=: found " + std::to_string(seed) + ": expected >= 0");
  if (threads < 0 || threads > 1024) {
    throw InputError("threads=: found " + std::to_string(threads) +
                     ": expected 0 (all cores) to 1024");
  }
  PsiOptions options;
  options.samples = samples;
  options.seed = static_cast<uint64_t>(seed);
  options.threads = threads;
  options.edge_starts = std::min(options.edge_starts, samples);
  for (double r : radii) {
    ProblemWith(config, r);
    InitialStateSampler sampler(fleet, config.problem, r, options.seed, options.sampler_attempts);
    const std::string diagnosis = sampler.Diagnose();
    Eigen::VectorXd zeta;
    if (!diagnosis.empty() || !sampler.Sample(0, &zeta)) {
      throw InputError(config.source + ": r = " + std::to_string(r) + " m: " +
                       (diagnosis.empty() ? "no vector of I(r) could be drawn" : diagnosis) +
                       ": expected a smaller r or a larger terminal set");
    }
  }
  const PsiProgressCallback report = [&progress](const PsiProgress& p) {
    py::gil_scoped_acquire gil;
    if (PyErr_CheckSignals() != 0) throw py::error_already_set();
    if (progress.is_none()) return;
    py::dict d;
    d["r"] = p.r;
    d["done"] = p.done;
    d["budget"] = p.budget;
    d["reused"] = p.reused;
    d["best"] = p.best;
    d["elapsed_s"] = p.elapsed_s;
    d["stage"] = p.stage;
    progress(d);
  };
  nlohmann::json results = nlohmann::json::array();
  py::gil_scoped_release release;
  PsiSearch search(fleet, config.grid, config.problem, options);
  MemoryEvaluationStore store;
  for (double r : radii) {
    PsiResult result = search.Run(r, &store, report);
    if (result.status == PsiStatus::kEmptyDomain) {
      throw InputError(config.source + ": " + result.message);
    }
    if (verify) {
      VerifyWorstCases(fleet, config.grid, config.problem, DefaultVerifiers(options), 64, 1e-3,
                       &result);
    }
    results.push_back(PsiResultToJson(fleet, config.grid.steps(), result));
  }
  return results.dump();
}


// A scenario as `fleetrhc simulate` reads it, shortened to `duration` (s, when > 0).
ScenarioFile ReadScenario(const std::string& path, std::optional<double> duration) {
  ScenarioFile file = LoadScenario(path);
  if (duration) {
    if (!(*duration > 0.0 && *duration <= 1e7)) {
      throw InputError("duration=: found " + std::to_string(*duration) +
                       ": expected a time in (0, 1e7] s");
    }
    SetScenarioDuration(&file.scenario, *duration, file.config.grid.sample_time());
    std::string error;
    if (!ValidateScenario(file.scenario, *file.config.fleet, file.config.grid, file.config.problem,
                          &error)) {
      throw InputError("duration=: " + error);
    }
  }
  return file;
}

// Algorithm 2.1 in closed loop, as `fleetrhc simulate SCENARIO --no-figures [--duration D]`:
// (summary.json as text, per-step columns, per-step true states (steps, N_v, n) when the
// vehicles share a state dimension). Ctrl-C stops the run after the current step.
py::tuple Simulate(const std::string& path, std::optional<double> duration,
                   const py::object& progress) {
  ScenarioFile file = ReadScenario(path, duration);
  const Config& c = file.config;
  const Fleet& fleet = *c.fleet;
  file.scenario.keep_history = false;
  SimulationSummary summary(file);
  // The per-step columns (the members' plan, as in steps.csv), grown as the run goes and
  // handed to numpy without a copy.
  std::vector<int> step, iterations;
  std::vector<double> time, solve_s, predicted, min_member, true_states;
  std::vector<std::uint8_t> fallback, hold;
  std::vector<std::string> source, status;
  int dim = fleet.state_dim(0);
  for (int i = 1; i < fleet.size(); ++i) dim = fleet.state_dim(i) == dim ? dim : -1;
  const int total = ScenarioSteps(file.scenario, c.grid.sample_time());
  bool interrupted = false;
  std::optional<py::error_already_set> raised;  // by the callback: re-raised after the run
  SimulationResult result;
  {
    py::gil_scoped_release release;
    result = RunSimulation(fleet, c.grid, c.problem, file.scenario, [&](const StepRecord& s) {
      summary.Add(s);
      step.push_back(s.step);
      time.push_back(s.time);
      solve_s.push_back(s.report.solve_time_s);
      iterations.push_back(s.report.iterations);
      predicted.push_back(s.report.predicted_min_distance);
      min_member.push_back(s.min_member_distance_at_sample);
      fallback.push_back(s.report.fallback);
      hold.push_back(s.hold);
      source.push_back(ToString(s.report.source));
      status.push_back(ToString(s.report.solver_status));
      // The stacking of fleet.h is row-major (N_v, n) when the dimensions agree.
      if (dim > 0) true_states.insert(true_states.end(), s.true_state.data(), s.true_state.data() + s.true_state.size());
      py::gil_scoped_acquire gil;
      interrupted = PyErr_CheckSignals() != 0;
      if (!interrupted && !progress.is_none()) {
        py::dict d;
        d["step"] = s.step;
        d["steps"] = total;
        d["time_s"] = s.time;
        d["source"] = ToString(s.report.source);
        d["fallback"] = s.report.fallback;
        d["min_member_distance_m"] = s.min_member_distance_at_sample;
        try {
          progress(d);
        } catch (py::error_already_set& e) {
          raised.emplace(std::move(e));
          return false;
        }
      }
      return !interrupted;
    });
  }
  if (raised) throw std::move(*raised);
  if (interrupted) throw py::error_already_set();
  const py::ssize_t n = static_cast<py::ssize_t>(step.size());
  py::dict columns;
  columns["step"] = Adopt(std::move(step), {n});
  columns["time_s"] = Adopt(std::move(time), {n});
  columns["source"] = source;
  columns["solver_status"] = status;
  columns["solve_s"] = Adopt(std::move(solve_s), {n});
  columns["iterations"] = Adopt(std::move(iterations), {n});
  columns["fallback"] = Adopt(std::move(fallback), {n}, py::dtype::of<bool>());  // 0 or 1 bytes
  columns["hold"] = Adopt(std::move(hold), {n}, py::dtype::of<bool>());
  columns["predicted_min_distance_m"] = Adopt(std::move(predicted), {n});
  columns["min_member_distance_m"] = Adopt(std::move(min_member), {n});
  const py::array states = dim > 0 ? Adopt(std::move(true_states), {n, fleet.size(), dim})
                                   : Adopt(std::vector<double>(), {0});
  return py::make_tuple(summary.ToJson(&result).dump(), columns, states);
}

// The controller of Algorithm 2.1 on a scenario's fleet, problem and controller options,
// one step at a time: the caller measures, the controller plans.
class PyController {
 public:
  explicit PyController(const std::string& path) : file_(LoadScenario(path)) {
    const Config& c = file_.config;
    controller_ = std::make_unique<RhcController>(*c.fleet, c.grid, c.problem,
                                                  file_.scenario.controller);
    for (int i = 0; i < c.fleet->size(); ++i) {
      if (file_.scenario.vehicles[i].member) members_.push_back(i);
    }
  }

  // One step from the measured states (N_v, n) of every vehicle; `commanded` (default: the
  // scenario's members at t = 0) are planned for, the others are obstacles flying
  // `obstacle_controls` (N_v, N, m; default zero inputs). Returns the report and the plan.
  py::dict Step(double t, const Array& measured, std::optional<std::vector<int>> commanded,
                std::optional<Array> obstacle_controls, bool hold) {
    const Config& c = file_.config;
    const Fleet& fleet = *c.fleet;
    if (!std::isfinite(t)) throw InputError("t: expected a finite time");
    const Eigen::VectorXd zeta = StackStates(fleet, measured);
    std::vector<int> who = commanded ? *commanded : members_;
    std::sort(who.begin(), who.end());
    if (who.empty() || who.front() < 0 || who.back() >= fleet.size() ||
        std::adjacent_find(who.begin(), who.end()) != who.end()) {
      throw InputError("commanded: expected distinct vehicle indices in [0, " +
                       std::to_string(fleet.size()) + ")");
    }
    const int N = c.grid.steps();
    const Eigen::VectorXd obstacles =
        obstacle_controls ? StackControls(fleet, N, *obstacle_controls)
                          : Eigen::VectorXd::Zero(fleet.total_control_dim(N));
    StepRequest request;
    request.hold = hold;
    Eigen::VectorXd plan;
    StepReport r;
    {
      py::gil_scoped_release release;
      r = controller_->Step(zeta, who, obstacles, request, &plan);
    }
    // The plan's first N_Delta steps, per vehicle (the part applied before the next step).
    const int nd = c.grid.sample_steps();
    int m = fleet.input_dim(0);
    for (int i = 1; i < fleet.size(); ++i) m = std::max(m, fleet.input_dim(i));
    py::array_t<double> controls({static_cast<py::ssize_t>(fleet.size()),
                                  static_cast<py::ssize_t>(nd), static_cast<py::ssize_t>(m)});
    for (int i = 0; i < fleet.size(); ++i) {
      const int mi = fleet.input_dim(i);
      for (int k = 0; k < nd; ++k) {
        for (int e = 0; e < m; ++e) {
          controls.mutable_at(i, k, e) =
              e < mi && plan.size() > 0 ? plan(fleet.control_offset(i, N) + k * mi + e) : NAN;
        }
      }
    }
    py::dict d;
    d["t"] = t;
    d["controls"] = controls;
    d["source"] = ToString(r.source);
    d["status"] = ToString(r.solver_status);
    d["fallback"] = r.fallback;
    d["cause"] = r.cause;
    d["feasible"] = r.feasible;
    d["violations"] = r.violations;
    d["solve_s"] = r.solve_time_s;
    d["total_s"] = r.total_time_s;
    d["iterations"] = r.iterations;
    d["cost"] = r.cost;
    d["predicted_min_distance"] = r.predicted_min_distance;
    d["predicted_terminal_distance"] = r.predicted_terminal_distance;
    d["commanded"] = who;
    return d;
  }
  std::vector<int> members() const { return members_; }
  std::shared_ptr<Config> config() const {
    auto c = std::make_shared<Config>();
    c->source = file_.config.source;
    c->name = file_.config.name;
    c->vehicle_names = file_.config.vehicle_names;
    c->fleet = std::make_unique<Fleet>(*file_.config.fleet);
    c->grid = file_.config.grid;
    c->problem = file_.config.problem;
    return c;
  }
  Eigen::MatrixXd InitialStates() const {
    const Fleet& fleet = *file_.config.fleet;
    Eigen::MatrixXd out(fleet.size(), fleet.state_dim(0));
    for (int i = 0; i < fleet.size(); ++i) {
      if (fleet.state_dim(i) != out.cols()) throw InputError("initial_states: mixed state dimensions");
      out.row(i) = file_.scenario.vehicles[i].initial_state.transpose();
    }
    return out;
  }

 private:
  ScenarioFile file_;
  std::unique_ptr<RhcController> controller_;
  std::vector<int> members_;
};

}  // namespace
}  // namespace fleetrhc::python

PYBIND11_MODULE(_fleetrhc, m) {
  using namespace fleetrhc;
  using namespace fleetrhc::python;
  m.doc() = "fleetrhc's C++ core (use the fleetrhc package)";
  static py::exception<InputError> input_error(m, "InputError", PyExc_ValueError);
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const InputError& e) {
      input_error(e.what());
    }
  });
  py::class_<Config, std::shared_ptr<Config>>(m, "Config")
      .def_readonly("source", &Config::source)
      .def_readonly("name", &Config::name)
      .def_readonly("vehicle_names", &Config::vehicle_names)
      .def_property_readonly("num_vehicles", [](const Config& c) { return c.fleet->size(); })
      .def_property_readonly("steps", [](const Config& c) { return c.grid.steps(); })
      .def_property_readonly("sample_steps", [](const Config& c) { return c.grid.sample_steps(); })
      .def_property_readonly("step", [](const Config& c) { return c.grid.step(); })
      .def_property_readonly("sample_time", [](const Config& c) { return c.grid.sample_time(); })
      .def_property_readonly("position_dim", [](const Config& c) { return c.fleet->position_dim(); })
      .def_property_readonly("r", [](const Config& c) { return c.problem.safety.r; })
      .def_property_readonly("rho_min", [](const Config& c) { return c.problem.safety.rho_min; })
      .def("__repr__", [](const Config& c) {
        return "<fleetrhc.Config '" + c.name + "' from " + c.source + ": " +
               std::to_string(c.fleet->size()) + " vehicles, N = " +
               std::to_string(c.grid.steps()) + ">";
      });
  m.def("load_config", [](const std::string& path) {
    return std::make_shared<Config>(LoadConfig(path));
  }, py::arg("path"));
  m.def("phi3", &Phi3, py::arg("config"), py::arg("zeta"), py::arg("r") = py::none(),
        py::arg("backend") = "polak-he", py::arg("starts") = -1);
  m.def("rollout", &Rollout, py::arg("config"), py::arg("zeta"), py::arg("controls"),
        py::arg("r") = py::none(), py::arg("tolerance") = 1e-6);
  m.def("simulate", &Simulate, py::arg("path"), py::arg("duration") = py::none(),
        py::arg("progress") = py::none());
  py::class_<PyController>(m, "Controller")
      .def(py::init<const std::string&>(), py::arg("path"))
      .def("step", &PyController::Step, py::arg("t"), py::arg("measured_states"),
           py::arg("commanded") = py::none(), py::arg("obstacle_controls") = py::none(),
           py::arg("hold") = false)
      .def_property_readonly("members", &PyController::members)
      .def_property_readonly("config", &PyController::config)
      .def_property_readonly("initial_states", &PyController::InitialStates);
  m.def("psi", &Psi, py::arg("config"), py::arg("r"), py::arg("samples"), py::arg("seed"),
        py::arg("threads"), py::arg("verify"), py::arg("progress"));
}
