#include "fleetrhc/safety/encounters.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace fleetrhc {

namespace {

Eigen::VectorXd Planar(int d, double x, double y) {
  Eigen::VectorXd v = Eigen::VectorXd::Zero(d);
  v(0) = x;
  v(1) = y;
  return v;
}

double MidSpeed(const VehicleModel& model) {
  double lo = 0.0, hi = 0.0;
  if (!model.SpeedRange(&lo, &hi)) return 0.0;
  return 0.5 * (lo + hi);
}

}  // namespace

void PairGeometry(const PairEncounter& e, const Eigen::VectorXd& centre, double heading,
                  Eigen::VectorXd* position_a, Eigen::VectorXd* velocity_a,
                  Eigen::VectorXd* position_b, Eigen::VectorXd* velocity_b) {
  const int d = static_cast<int>(centre.size());
  // In A's frame: A at the origin moving along +x.
  const Eigen::Vector2d va(e.speed_a, 0.0);
  const Eigen::Vector2d vb(e.speed_b * std::cos(e.angle), e.speed_b * std::sin(e.angle));
  const Eigen::Vector2d w = vb - va;
  Eigen::Vector2d pb;
  const double speed = w.norm();
  // A hair beyond D, so that rounding cannot put a pair meant to be exactly r apart below r.
  const double distance = e.distance * (1.0 + 1e-12) + 1e-12;
  const double miss = std::clamp(e.miss, -distance, distance);
  if (speed > 1e-9 * (1.0 + e.speed_a + e.speed_b)) {
    const Eigen::Vector2d along = w / speed;
    const Eigen::Vector2d across(-along(1), along(0));
    pb = -along * std::sqrt(std::max(0.0, distance * distance - miss * miss)) + across * miss;
  } else {
    pb = Eigen::Vector2d(0.0, distance);  // no relative motion: abreast
  }
  // Rotate by the heading and put the midpoint at the centre.
  const double c = std::cos(heading), s = std::sin(heading);
  auto rotate = [&](const Eigen::Vector2d& v) {
    return Eigen::Vector2d(c * v(0) - s * v(1), s * v(0) + c * v(1));
  };
  const Eigen::Vector2d mid = 0.5 * rotate(pb);
  const Eigen::Vector2d a = -mid, b = rotate(pb) - mid;
  *position_a = centre;
  *position_b = centre;
  position_a->head<2>() += a;
  position_b->head<2>() += b;
  const Eigen::Vector2d ra = rotate(va), rb = rotate(vb);
  *velocity_a = Planar(d, ra(0), ra(1));
  *velocity_b = Planar(d, rb(0), rb(1));
}

bool PlaceFleet(const InitialStateDomain& domain, const std::vector<Placement>& placed,
                Eigen::VectorXd* zeta) {
  const Fleet& fleet = domain.fleet();
  const int nv = fleet.size(), d = fleet.position_dim();
  const TerminalSet& region = domain.region();
  zeta->setZero(fleet.total_state_dim());
  std::vector<bool> done(nv, false);
  std::vector<Eigen::VectorXd> taken;
  for (const Placement& p : placed) {
    if (p.vehicle < 0 || p.vehicle >= nv || done[p.vehicle]) return false;
    auto x = zeta->segment(fleet.state_offset(p.vehicle), fleet.state_dim(p.vehicle));
    if (!fleet.model(p.vehicle).StateWithVelocity(p.position, p.velocity, x)) return false;
    done[p.vehicle] = true;
    taken.push_back(p.position);
  }
  // Candidate spots on rings of the region's disk (in its first two axes), the farthest from
  // everything placed first, each taken by the next vehicle.
  std::vector<Eigen::VectorXd> spots;
  for (double ring : {0.92, 0.7, 0.48, 0.26}) {
    for (int k = 0; k < 36; ++k) {
      const double angle = 2.0 * M_PI * k / 36.0;
      Eigen::VectorXd p = region.center;
      p(0) += ring * region.radius * std::cos(angle);
      p(1) += ring * region.radius * std::sin(angle);
      spots.push_back(p);
    }
  }
  spots.push_back(region.center);
  for (int i = 0; i < nv; ++i) {
    if (done[i]) continue;
    double best = -1.0;
    int pick = -1;
    for (size_t s = 0; s < spots.size(); ++s) {
      double nearest = std::numeric_limits<double>::infinity();
      for (const Eigen::VectorXd& q : taken) nearest = std::min(nearest, (spots[s] - q).norm());
      if (nearest > best) {
        best = nearest;
        pick = static_cast<int>(s);
      }
    }
    if (pick < 0) return false;
    const Eigen::VectorXd p = spots[pick];
    // Round the centre, counterclockwise: vehicles on a ring keep their spacing.
    const Eigen::VectorXd out = p - region.center;
    Eigen::VectorXd v = out.norm() > 0.0 ? Planar(d, -out(1), out(0)) : Planar(d, 1.0, 0.0);
    if (v.norm() > 0.0) v *= MidSpeed(fleet.model(i)) / v.norm();
    auto x = zeta->segment(fleet.state_offset(i), fleet.state_dim(i));
    if (!fleet.model(i).StateWithVelocity(p, v, x)) return false;
    taken.push_back(p);
    done[i] = true;
  }
  return domain.Contains(*zeta);
}

bool EmbedPair(const InitialStateDomain& domain, int a, int b, const PairEncounter& e,
               const Eigen::VectorXd& centre, double heading, Eigen::VectorXd* zeta) {
  Placement pa, pb;
  pa.vehicle = a;
  pb.vehicle = b;
  PairGeometry(e, centre, heading, &pa.position, &pa.velocity, &pb.position, &pb.velocity);
  return PlaceFleet(domain, {pa, pb}, zeta);
}

void ClusterGeometry(const ClusterEncounter& e, const Eigen::VectorXd& centre, double rotation,
                     std::vector<Eigen::VectorXd>* positions,
                     std::vector<Eigen::VectorXd>* velocities) {
  const int k = static_cast<int>(e.speeds.size());
  const int d = static_cast<int>(centre.size());
  positions->clear();
  velocities->clear();
  if (!e.polygon.empty()) {
    std::vector<double> x(k, 0.0), y(k, 0.0);
    for (int m = 1; m < k; ++m) {
      const size_t at = m == 1 ? 0 : static_cast<size_t>(2 * m - 3);
      // A hair beyond, as below: a distance held at exactly r stays at least r after rounding.
      const double distance = at < e.polygon.size() ? e.polygon[at] * (1.0 + 1e-12) + 1e-12 : NAN;
      const double angle = m == 1 ? 0.0 : at + 1 < e.polygon.size() ? e.polygon[at + 1] : NAN;
      x[m] = distance * std::cos(rotation + angle);
      y[m] = distance * std::sin(rotation + angle);
    }
    double cx = 0.0, cy = 0.0;
    for (int m = 0; m < k; ++m) {
      cx += x[m] / k;
      cy += y[m] / k;
    }
    for (int m = 0; m < k; ++m) {
      Eigen::VectorXd p = centre;
      p(0) += x[m] - cx;
      p(1) += y[m] - cy;
      const double toward = std::atan2(cy - y[m], cx - x[m]) +
                            (m < static_cast<int>(e.twists.size()) ? e.twists[m] : 0.0);
      positions->push_back(p);
      velocities->push_back(
          Planar(d, e.speeds[m] * std::cos(toward), e.speeds[m] * std::sin(toward)));
    }
    return;
  }
  // A hair beyond the side, as for pairs: rounding cannot put a neighbour below r.
  const double side = e.side * (1.0 + 1e-12) + 1e-12;
  std::vector<double> angles(k);
  for (int m = 0; m < k; ++m) {
    angles[m] = 2.0 * M_PI * m / k + (m < static_cast<int>(e.offsets.size()) ? e.offsets[m] : 0.0);
  }
  // The closest two: chord 2 R sin(|angle difference| / 2), the difference wrapped to [0, pi].
  double chord = INFINITY;
  for (int a = 0; a < k; ++a) {
    for (int b = a + 1; b < k; ++b) {
      const double apart = std::remainder(angles[b] - angles[a], 2.0 * M_PI);
      chord = std::min(chord, 2.0 * std::sin(std::abs(apart) / 2.0));
    }
  }
  const double radius = chord > 1e-9 ? side / chord : INFINITY;
  for (int m = 0; m < k; ++m) {
    const double angle = rotation + angles[m];
    Eigen::VectorXd p = centre;
    p(0) += radius * std::cos(angle);
    p(1) += radius * std::sin(angle);
    const double toward = angle + M_PI + (m < static_cast<int>(e.twists.size()) ? e.twists[m] : 0.0);
    positions->push_back(p);
    velocities->push_back(Planar(d, e.speeds[m] * std::cos(toward), e.speeds[m] * std::sin(toward)));
  }
}

bool EmbedCluster(const InitialStateDomain& domain, const std::vector<int>& members,
                  const ClusterEncounter& e, const Eigen::VectorXd& centre, double rotation,
                  Eigen::VectorXd* zeta) {
  if (members.size() < 2 || members.size() != e.speeds.size()) return false;
  std::vector<Eigen::VectorXd> positions, velocities;
  ClusterGeometry(e, centre, rotation, &positions, &velocities);
  std::vector<Placement> placed;
  for (size_t m = 0; m < members.size(); ++m) {
    if (!positions[m].allFinite()) return false;
    placed.push_back({members[m], positions[m], velocities[m]});
  }
  return PlaceFleet(domain, placed, zeta);
}

bool ConvergingCluster(const InitialStateDomain& domain, const std::vector<int>& members,
                       double side, double speed, double twist, const Eigen::VectorXd& centre,
                       double rotation, Eigen::VectorXd* zeta) {
  const Fleet& fleet = domain.fleet();
  ClusterEncounter e;
  e.side = side;
  for (int i : members) {
    if (i < 0 || i >= fleet.size()) return false;
    double lo = 0.0, hi = 0.0;
    if (!fleet.model(i).SpeedRange(&lo, &hi)) return false;
    e.speeds.push_back(lo + std::clamp(speed, 0.0, 1.0) * (hi - lo));
    e.twists.push_back(twist);
  }
  return EmbedCluster(domain, members, e, centre, rotation, zeta);
}

}  // namespace fleetrhc
