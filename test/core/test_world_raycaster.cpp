#include <cmath>
#include <limits>
#include <random>
#include <vector>

#include <Eigen/Geometry>
#include <gtest/gtest.h>

#include "trinocular_nbv/core/world.h"
#include "trinocular_nbv/core/world_raycaster.h"

namespace trinocular_nbv
{
namespace
{

// Every face of every solid, tried one by one: the reference the accelerated caster must reproduce.
bool bruteForceCast(const std::vector<Prism>& solids, const Eigen::Vector3d& o, const Eigen::Vector3d& d,
                    double max_distance_m, RayHit* hit)
{
  double best = max_distance_m;
  bool found = false;
  auto take = [&](double t, RayHit::Surface surface, const Eigen::Vector3d& normal, int solid) {
    if (t > 0.0 && t <= best)
    {
      best = t;
      found = true;
      hit->distance_m = t;
      hit->point = o + t * d;
      hit->normal = normal.dot(d) > 0.0 ? -normal : normal;
      hit->surface = surface;
      hit->solid_index = solid;
    }
  };
  if (d.z() != 0.0)
  {
    take(-o.z() / d.z(), RayHit::Surface::kFloor, Eigen::Vector3d::UnitZ(), -1);
  }
  for (std::size_t s = 0; s < solids.size(); ++s)
  {
    const Prism& prism = solids[s];
    for (std::size_t i = 0; i < prism.footprint.size(); ++i)
    {
      // The side face as a vertical rectangle: plane intersection, then bounds along the edge and in z.
      const Eigen::Vector3d a(prism.footprint[i].x(), prism.footprint[i].y(), 0.0);
      const Eigen::Vector2d b2 = prism.footprint[(i + 1) % prism.footprint.size()];
      const Eigen::Vector3d edge = Eigen::Vector3d(b2.x(), b2.y(), 0.0) - a;
      const Eigen::Vector3d normal = edge.cross(Eigen::Vector3d::UnitZ()).normalized();
      const double denom = normal.dot(d);
      if (denom == 0.0)
      {
        continue;
      }
      const double t = normal.dot(a - o) / denom;
      const Eigen::Vector3d p = o + t * d;
      const double along = (p - a).dot(edge) / edge.squaredNorm();
      if (along >= 0.0 && along <= 1.0 && p.z() >= 0.0 && p.z() <= prism.height_m)
      {
        take(t, RayHit::Surface::kSide, normal, static_cast<int>(s));
      }
    }
    if (d.z() != 0.0)
    {
      const double t = (prism.height_m - o.z()) / d.z();
      const Eigen::Vector3d p = o + t * d;
      if (pointInPolygon(prism.footprint, p.head<2>()))
      {
        take(t, RayHit::Surface::kTop, Eigen::Vector3d::UnitZ(), static_cast<int>(s));
      }
    }
  }
  return found;
}

Eigen::Vector3d randomDirection(std::mt19937_64* rng)
{
  std::normal_distribution<double> normal;
  Eigen::Vector3d d(normal(*rng), normal(*rng), normal(*rng));
  return d.normalized();
}

TEST(WorldRaycaster, AgreesWithBruteForceOnRandomRays)
{
  const World world = loadWorld("worlds/office.yaml");
  const std::vector<Prism> solids = world.solids();
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> x(-1.0, 15.0), y(-1.0, 9.0), z_low(0.05, 2.3), z_high(2.5, 4.0);
  for (double cell_m : { 0.5, 0.23, 3.0 })
  {
    const WorldRaycaster caster(world, cell_m);
    int hits = 0, sides = 0, tops = 0, floors = 0;
    for (int i = 0; i < 20000; ++i)
    {
      // Half the rays start among the walls, half above them looking around and down.
      const Eigen::Vector3d origin(x(rng), y(rng), i % 2 == 0 ? z_low(rng) : z_high(rng));
      const Eigen::Vector3d direction = randomDirection(&rng);
      const double max_distance_m = i % 3 == 0 ? 2.0 : 30.0;
      RayHit expected, actual;
      const bool expect_hit = bruteForceCast(solids, origin, direction, max_distance_m, &expected);
      const bool got_hit = caster.cast(origin, direction, max_distance_m, &actual);
      ASSERT_EQ(got_hit, expect_hit) << "ray " << i << " cell " << cell_m;
      if (!got_hit)
      {
        continue;
      }
      ++hits;
      sides += actual.surface == RayHit::Surface::kSide;
      tops += actual.surface == RayHit::Surface::kTop;
      floors += actual.surface == RayHit::Surface::kFloor;
      ASSERT_NEAR(actual.distance_m, expected.distance_m, 1e-9) << "ray " << i << " cell " << cell_m;
      ASSERT_EQ(actual.surface, expected.surface) << "ray " << i;
      ASSERT_NEAR((actual.normal - expected.normal).norm(), 0.0, 1e-9) << "ray " << i;
      ASSERT_NEAR((actual.point - (origin + actual.distance_m * direction)).norm(), 0.0, 1e-9);
      ASSERT_LT(actual.normal.dot(direction), 0.0);
    }
    // The sample must exercise every kind of surface, or the comparison proves little.
    EXPECT_GT(sides, 2000);
    EXPECT_GT(tops, 200);
    EXPECT_GT(floors, 2000);
    EXPECT_LT(hits, 40000);
  }
}

TEST(WorldRaycaster, FanAgreesWithBruteForce)
{
  const World world = loadWorld("worlds/office.yaml");
  const std::vector<Prism> solids = world.solids();
  const WorldRaycaster caster(world);
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  // Origins of every kind: a camera in the corridor, one a hair from a wall's face (edges seen almost
  // edge-on), one in a door exactly on the line of two wall faces, one above a desk, one above the walls,
  // one outside the building.
  const std::vector<Eigen::Vector3d> origins = {
    { 1.07, 4.31, 0.9 }, { 3.0, 4.9500001, 0.9 }, { 2.5, 3.45, 1.0 }, { 1.2, 0.9, 1.2 }, { 7.0, 4.0, 3.0 },
    { -2.0, -1.0, 1.5 },
  };
  for (const Eigen::Vector3d& origin : origins)
  {
    for (int bins : { 16, 2048 })
    {
      const WorldRaycaster::Fan fan(caster, origin, bins);
      int hits = 0;
      for (int i = 0; i < 5000; ++i)
      {
        // Mostly near-horizontal rays, as a camera casts them, with a few in any direction.
        Eigen::Vector3d direction = randomDirection(&rng);
        if (i % 4 != 0)
        {
          direction.z() *= 0.3;
          direction.normalize();
        }
        RayHit expected, actual;
        const bool expect_hit = bruteForceCast(solids, origin, direction, 12.0, &expected);
        ASSERT_EQ(fan.cast(direction, 12.0, &actual), expect_hit)
            << "origin " << origin.transpose() << " ray " << i << " bins " << bins;
        if (expect_hit)
        {
          ++hits;
          ASSERT_NEAR(actual.distance_m, expected.distance_m, 1e-9) << "origin " << origin.transpose() << " ray " << i;
          ASSERT_EQ(actual.surface, expected.surface);
          ASSERT_NEAR((actual.normal - expected.normal).norm(), 0.0, 1e-9);
        }
        // Visibility of points along the ray, before and after the hit.
        const Eigen::Vector3d b = origin + (0.2 + 12.0 * unit(rng)) * direction;
        ASSERT_EQ(fan.isVisible(b), caster.isVisible(origin, b)) << "origin " << origin.transpose() << " ray " << i;
      }
      EXPECT_GT(hits, 1000);
    }
  }
}

TEST(WorldRaycaster, FloorHit)
{
  const World world = loadWorld("worlds/office.yaml");
  const WorldRaycaster caster(world);
  RayHit hit;
  const Eigen::Vector3d origin(1.0, 4.25, 0.9);
  const Eigen::Vector3d direction = Eigen::Vector3d(1.0, 0.0, -1.0).normalized();
  ASSERT_TRUE(caster.cast(origin, direction, 10.0, &hit));
  EXPECT_EQ(hit.surface, RayHit::Surface::kFloor);
  EXPECT_EQ(hit.solid_index, -1);
  EXPECT_NEAR(hit.distance_m, 0.9 * std::sqrt(2.0), 1e-12);
  EXPECT_NEAR((hit.point - Eigen::Vector3d(1.9, 4.25, 0.0)).norm(), 0.0, 1e-12);
  EXPECT_NEAR((hit.normal - Eigen::Vector3d::UnitZ()).norm(), 0.0, 1e-12);
  EXPECT_FALSE(caster.cast(origin, direction, 1.2, &hit));  // the floor lies 1.27 m away
}

TEST(WorldRaycaster, SideFaceTable)
{
  // A room 0.1 m walls at x = 0 and x = 6 (inner faces at 0.05 and 5.95) and a 0.5 m box.
  const World world = parseWorld(
      "format: 1\nwall_height: 2.0\nwalls:\n  - points: [[0, 0], [6, 0], [6, 5], [0, 5], [0, 0]]\n"
      "obstacles:\n  - points: [[3, 2], [3.5, 2], [3.5, 2.5], [3, 2.5]]\n    height: 0.5\nstart: [1, 2.25, 0]\n");
  const WorldRaycaster caster(world);
  struct Case
  {
    Eigen::Vector3d origin, direction;
    double distance_m;
    RayHit::Surface surface;
    Eigen::Vector3d normal;
    int solid;
  };
  const std::vector<Case> table = {
    { { 1, 2.25, 1.0 }, { 1, 0, 0 }, 4.95, RayHit::Surface::kSide, { -1, 0, 0 }, 1 },   // over the box to x = 5.95
    { { 1, 2.25, 0.3 }, { 1, 0, 0 }, 2.0, RayHit::Surface::kSide, { -1, 0, 0 }, 4 },    // the box's face x = 3
    { { 1, 2.25, 1.0 }, { -1, 0, 0 }, 0.95, RayHit::Surface::kSide, { 1, 0, 0 }, 3 },   // the wall at x = 0
    { { 1, 2.25, 1.0 }, { 0, 1, 0 }, 2.70, RayHit::Surface::kSide, { 0, -1, 0 }, 2 },   // the wall at y = 5
    { { 1, 2.25, 1.0 }, { 0, -1, 0 }, 2.20, RayHit::Surface::kSide, { 0, 1, 0 }, 0 },   // the wall at y = 0
    { { 4, 2.25, 0.3 }, { -1, 0, 0 }, 0.5, RayHit::Surface::kSide, { 1, 0, 0 }, 4 },    // the box's face x = 3.5
  };
  for (const Case& c : table)
  {
    RayHit hit;
    ASSERT_TRUE(caster.cast(c.origin, c.direction, 20.0, &hit)) << c.origin.transpose();
    EXPECT_NEAR(hit.distance_m, c.distance_m, 1e-12) << c.origin.transpose();
    EXPECT_EQ(hit.surface, c.surface);
    EXPECT_NEAR((hit.normal - c.normal).norm(), 0.0, 1e-12);
    EXPECT_EQ(hit.solid_index, c.solid);
  }
}

TEST(WorldRaycaster, TopOfLowBoxSeenFromAbove)
{
  const World world = loadWorld("worlds/office.yaml");
  const WorldRaycaster caster(world);
  const int desk = 14;  // obstacles[0] after the 14 wall segments: [0.6, 1.8] x [0.6, 1.2], 0.75 m high
  struct Case
  {
    Eigen::Vector3d origin, direction;
  };
  const std::vector<Case> table = {
    { { 1.2, 0.9, 1.5 }, { 0, 0, -1 } },                         // straight down onto it
    { { 0.3, 0.9, 1.5 }, Eigen::Vector3d(1, 0, -1).normalized() },  // from beside, over its edge
    { { 1.0, 2.0, 0.9 }, Eigen::Vector3d(0, -1, -0.15).normalized() },  // at eye height, grazing
  };
  for (const Case& c : table)
  {
    RayHit hit;
    ASSERT_TRUE(caster.cast(c.origin, c.direction, 10.0, &hit)) << c.origin.transpose();
    EXPECT_EQ(hit.surface, RayHit::Surface::kTop) << c.origin.transpose();
    EXPECT_EQ(hit.solid_index, desk);
    EXPECT_NEAR(hit.point.z(), 0.75, 1e-12);
    EXPECT_NEAR((hit.normal - Eigen::Vector3d::UnitZ()).norm(), 0.0, 1e-12);
    EXPECT_NEAR(hit.distance_m, (0.75 - c.origin.z()) / c.direction.z(), 1e-12);
  }
}

TEST(WorldRaycaster, MissesBeyondRangeAndIntoTheSky)
{
  const World world = loadWorld("worlds/office.yaml");
  const WorldRaycaster caster(world);
  RayHit hit;
  EXPECT_FALSE(caster.cast({ 1.0, 4.25, 0.9 }, Eigen::Vector3d(1, 0, 1).normalized(), 100.0, &hit));
  EXPECT_FALSE(caster.cast({ 1.0, 4.25, 0.9 }, { 1, 0, 0 }, 5.0, &hit));  // the pillar stands at x = 7
  EXPECT_TRUE(caster.cast({ 1.0, 4.25, 0.9 }, { 1, 0, 0 }, 15.0, &hit));
  EXPECT_NEAR(hit.distance_m, 6.0, 1e-12);
  EXPECT_TRUE(caster.cast({ 1.0, 4.7, 0.9 }, { 1, 0, 0 }, 15.0, &hit));  // beside it, to the far wall
  EXPECT_NEAR(hit.distance_m, 13.94 - 1.0, 1e-12);
  EXPECT_FALSE(caster.cast({ -5.0, -5.0, 0.9 }, { -1, 0, 0 }, 100.0, &hit));  // outside, looking away
}

TEST(WorldRaycaster, IsVisible)
{
  const World world = loadWorld("worlds/office.yaml");
  const WorldRaycaster caster(world);
  struct Case
  {
    Eigen::Vector3d a, b;
    bool visible;
  };
  const std::vector<Case> table = {
    { { 1.0, 4.25, 0.9 }, { 6.0, 4.25, 0.9 }, true },    // along the corridor
    { { 1.0, 4.25, 0.9 }, { 1.0, 2.0, 0.9 }, false },    // through the lower corridor wall
    { { 1.0, 4.25, 0.9 }, { 1.0, 3.55, 1.0 }, true },    // onto the wall's face: the end is excluded
    { { 1.0, 4.25, 0.9 }, { 1.0, 4.25, 0.0 }, true },    // onto the floor
    { { 6.5, 4.3, 0.9 }, { 7.9, 4.3, 0.9 }, false },     // through the pillar
    { { 6.5, 4.3, 2.6 }, { 7.9, 4.3, 2.6 }, true },      // over the pillar
    { { 1.2, 0.3, 1.0 }, { 1.2, 1.5, 1.0 }, true },      // over the desk
    { { 1.2, 0.3, 0.5 }, { 1.2, 1.5, 0.5 }, false },     // through the desk
    { { 1.2, 0.3, 1.0 }, { 1.2, 0.9, 0.75 }, true },     // onto the desk's top
    { { 1.2, 0.3, 1.0 }, { 1.2, 1.3, 0.0 }, false },     // behind the desk, on the floor
  };
  for (const Case& c : table)
  {
    EXPECT_EQ(caster.isVisible(c.a, c.b), c.visible) << c.a.transpose() << " -> " << c.b.transpose();
    EXPECT_EQ(caster.isVisible(c.b, c.a), c.visible) << c.b.transpose() << " -> " << c.a.transpose();
  }
}

TEST(WorldRaycaster, EmptyWorldHasOnlyTheFloor)
{
  const World world = parseWorld("format: 1\nstart: [0, 0, 0]\n");
  const WorldRaycaster caster(world);
  RayHit hit;
  ASSERT_TRUE(caster.cast({ 0, 0, 1 }, Eigen::Vector3d(0, 1, -1).normalized(), 10.0, &hit));
  EXPECT_EQ(hit.surface, RayHit::Surface::kFloor);
  EXPECT_FALSE(caster.cast({ 0, 0, 1 }, { 0, 1, 0 }, 10.0, &hit));
  EXPECT_THROW(WorldRaycaster(world, 0.0), std::invalid_argument);
}

}  // namespace
}  // namespace trinocular_nbv
