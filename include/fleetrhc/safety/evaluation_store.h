// Where the worst-case search keeps its finished phi3 evaluations, so that a run killed at any
// point and restarted with the same arguments reuses them and finishes with the identical
// result. The safety layer only sees this interface; io/sqlite_store.h implements it on disk.
#ifndef FLEETRHC_SAFETY_EVALUATION_STORE_H_
#define FLEETRHC_SAFETY_EVALUATION_STORE_H_

#include <cstdint>
#include <limits>
#include <map>
#include <mutex>
#include <string>

#include <Eigen/Core>

#include "fleetrhc/safety/phi3.h"

namespace fleetrhc {

// One finished phi3(r, zeta) evaluation, everything the search needs to replay it.
struct Phi3Record {
  double r = 0.0;                  // m
  Eigen::VectorXd zeta;            // stacked initial states
  // m^2: the best verified feasible value (a lower bound on phi3; exact when kOptimal), 0 when
  // infeasible (42) or when no feasible control was found (kFailed: never used as phi3).
  double value = 0.0;
  // m^2: proven phi3 <= upper_bound (infinity: nothing proven; phi3_bound.h).
  double upper_bound = std::numeric_limits<double>::infinity();
  Phi3Status status = Phi3Status::kFailed;
  double min_distance_grid = 0.0, min_distance_continuous = 0.0;  // m, of the solution
  Eigen::VectorXd controls;        // the solution (empty when none was found)
  Eigen::VectorXd zeta_gradient;   // d phi3 / d zeta from the multipliers (empty if unknown)
  double time_s = 0.0;             // wall time of the evaluation
  // Stopped once a control kept `enough` (PsiEngine::Request): `value` is a lower bound at
  // least that, not a local maximum, and there is no zeta_gradient. Derived from the key's
  // `enough` and the value, so not stored.
  bool partial = false;
};

// Evaluations keyed by a string the search derives from (r, zeta, warm start). Find and Save
// are called from several threads at once and must be safe for that. Save must make the
// record durable before returning (a SIGKILL right after loses nothing saved).
class EvaluationStore {
 public:
  virtual ~EvaluationStore() = default;
  virtual bool Find(const std::string& key, Phi3Record* record) = 0;
  virtual void Save(const std::string& key, const Phi3Record& record) = 0;
};

// In memory (tests, and runs without a database).
class MemoryEvaluationStore : public EvaluationStore {
 public:
  bool Find(const std::string& key, Phi3Record* record) override {
    std::lock_guard<std::mutex> lock(mutex_);
    auto it = records_.find(key);
    if (it == records_.end()) return false;
    *record = it->second;
    return true;
  }
  void Save(const std::string& key, const Phi3Record& record) override {
    std::lock_guard<std::mutex> lock(mutex_);
    records_[key] = record;
  }
  size_t size() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return records_.size();
  }

 private:
  mutable std::mutex mutex_;
  std::map<std::string, Phi3Record> records_;
};

}  // namespace fleetrhc

#endif  // FLEETRHC_SAFETY_EVALUATION_STORE_H_
