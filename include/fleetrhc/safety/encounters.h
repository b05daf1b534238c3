// Structured configurations of I(r) (25): where psi's worst cases sit, on sets of measure zero
// that random vectors essentially never reach: a pair exactly r apart on a collision course
// at its speed bounds (head-on, crossing, overtaking), with the crossing falling on a grid
// point; vehicles converging on one point from a polygon whose sides are r; a pair at the edge
// of S. The psi search's structured stages and the benchmarks build them here.
//
// A pair encounter is reduced by the symmetries of the free two-vehicle problem (translation,
// rotation, mirror) to its distance D, the angle between the two velocities, the miss distance
// of the straight flights and the two speeds. Vehicles are placed through the models'
// StateWithVelocity (speeds relative to the ambient medium, which moves every vehicle alike).
#ifndef FLEETRHC_SAFETY_ENCOUNTERS_H_
#define FLEETRHC_SAFETY_ENCOUNTERS_H_

#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "fleetrhc/discretization/fleet.h"
#include "fleetrhc/problem/fleet_problem.h"
#include "fleetrhc/safety/initial_state_domain.h"

namespace fleetrhc {

struct PairEncounter {
  double distance = 0.0;  // m, D: the initial separation (>= r for I(r))
  // rad, between the velocities: pi head-on, pi/2 crossing, 0 the same direction.
  double angle = 0.0;
  // m, signed miss distance of the straight flights (0: a collision course); |miss| <= D.
  double miss = 0.0;
  double speed_a = 0.0, speed_b = 0.0;  // m/s
};

// The encounter's positions and velocities in the plane of the first two axes: A moving along
// `heading` (rad), the pair's midpoint at `centre` (d entries; other axes shared). B starts
// where the straight flight with the relative velocity passes A at `miss`. Same direction and
// speed (no relative motion): B abreast of A at D.
void PairGeometry(const PairEncounter& e, const Eigen::VectorXd& centre, double heading,
                  Eigen::VectorXd* position_a, Eigen::VectorXd* velocity_a,
                  Eigen::VectorXd* position_b, Eigen::VectorXd* velocity_b);

// Places the domain's fleet: `placed` (indices with their positions and velocities) as
// given, the others as far from them and from each other as the region (S) allows, flying
// round its centre at mid speed so as to stay apart and inside. Writes zeta and returns true
// when every vehicle could be placed (StateWithVelocity) and zeta lies in the domain (I(r)).
struct Placement {
  int vehicle = 0;
  Eigen::VectorXd position, velocity;
};
bool PlaceFleet(const InitialStateDomain& domain, const std::vector<Placement>& placed,
                Eigen::VectorXd* zeta);

// The encounter embedded into the fleet: vehicles a and b by PairGeometry, the others far.
bool EmbedPair(const InitialStateDomain& domain, int a, int b, const PairEncounter& e,
               const Eigen::VectorXd& centre, double heading, Eigen::VectorXd* zeta);

// A cluster encounter: k vehicles on a circle, vehicle m at the angle 2 pi m / k + offsets[m]
// (rad; none or zeros: a regular polygon), the circle's radius such that the closest two are
// `side` (>= r) apart; vehicle m flying at speeds[m] (m/s) toward the circle's centre turned
// by twists[m] (rad; 0: straight at it). Three drones converging so decide psi where no pair
// alone would; the offsets give every triangle (and the cyclic polygons).
//
// With `polygon` (2k - 3 numbers) the vertices are given instead: vertex 0 at the origin,
// vertex 1 polygon[0] from it along the rotation, vertex i >= 2 polygon[2i - 3] from vertex 0
// at the angle polygon[2i - 2] (rad) from vertex 1's direction; every vehicle flies toward
// the vertices' centroid (placed at `centre`) turned by its twist; `side` and `offsets` are
// unused. Every polygon, and a pair's distance from vertex 0 is one coordinate: a search can
// hold two sides of a triangle exactly at r, where its worst cases sit.
struct ClusterEncounter {
  double side = 0.0;
  std::vector<double> twists, speeds, offsets;
  std::vector<double> polygon;
};

// The cluster's positions and velocities (first two axes), its centre at `centre`, the
// polygon rotated by `rotation`.
void ClusterGeometry(const ClusterEncounter& e, const Eigen::VectorXd& centre, double rotation,
                     std::vector<Eigen::VectorXd>* positions,
                     std::vector<Eigen::VectorXd>* velocities);

// `members` (k of the fleet's vehicles) placed as the cluster, the others far.
bool EmbedCluster(const InitialStateDomain& domain, const std::vector<int>& members,
                  const ClusterEncounter& e, const Eigen::VectorXd& centre, double rotation,
                  Eigen::VectorXd* zeta);

// `members` converging on `centre`: on a regular polygon whose side is `side` (>= r), each
// flying at `speed` (a fraction in [0, 1] of its speed range) toward the centre turned by
// `twist` (rad; 0: straight at it), the polygon rotated by `rotation`. The others far.
bool ConvergingCluster(const InitialStateDomain& domain, const std::vector<int>& members,
                       double side, double speed, double twist, const Eigen::VectorXd& centre,
                       double rotation, Eigen::VectorXd* zeta);

}  // namespace fleetrhc

#endif  // FLEETRHC_SAFETY_ENCOUNTERS_H_
