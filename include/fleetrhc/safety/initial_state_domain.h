// I(r) (25) as the domain of the worst-case search: membership, a repair that pulls a
// nearby point back in (the worst cases sit on its boundary: a pair exactly r apart, a speed
// at its bound), and per-coordinate scales for the search's steps.
#ifndef FLEETRHC_SAFETY_INITIAL_STATE_DOMAIN_H_
#define FLEETRHC_SAFETY_INITIAL_STATE_DOMAIN_H_

#include <Eigen/Core>

#include "fleetrhc/discretization/fleet.h"
#include "fleetrhc/problem/fleet_problem.h"

namespace fleetrhc {

class InitialStateDomain {
 public:
  // `fleet` must outlive the domain.
  InitialStateDomain(const Fleet& fleet, const ProblemSpec& spec, double r);

  // zeta in I(r): in S^Nv (positions in the disk/ball, state bounds hold) and every pair of
  // positions at least r apart.
  bool Contains(const Eigen::VectorXd& zeta) const;

  // Moves zeta to a nearby point of I(r): state bounds by Newton steps along their
  // gradients, positions into the disk/ball, and pairs closer than r pushed apart along
  // their connecting line (both by half the deficit), repeated until nothing moves. True
  // when the result is in I(r) (false leaves zeta at the last attempt).
  bool Repair(Eigen::VectorXd* zeta) const;

  // A natural step for each coordinate of zeta: r/4 along positions; a quarter of the spread
  // of the coordinate over I(r) (estimated from seeded samples) for the others.
  const Eigen::VectorXd& scales() const { return scales_; }

  // The separation its pairs keep (r, or r - 2 eta for measured states) and the region its
  // positions lie in (S, or S grown by eta).
  double r() const { return region_.separation; }
  const TerminalSet& region() const { return region_.region; }
  const Fleet& fleet() const { return *fleet_; }

 private:
  const Fleet* fleet_;
  InitialRegion region_;
  Eigen::VectorXd scales_;
};

}  // namespace fleetrhc

#endif  // FLEETRHC_SAFETY_INITIAL_STATE_DOMAIN_H_
