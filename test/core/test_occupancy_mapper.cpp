#include "trinocular_nbv/core/map_files.h"
#include "trinocular_nbv/core/occupancy_mapper.h"

#include <cmath>
#include <cstdio>
#include <fstream>
#include <iterator>
#include <set>
#include <stdexcept>
#include <string>

#include <gtest/gtest.h>
#include <dirent.h>
#include <sys/wait.h>
#include <unistd.h>

#include <csignal>
#include <thread>

namespace trinocular_nbv
{
namespace
{

constexpr double kDeg = M_PI / 180.0;

// One frame of stripe rays from (0,0) at sensor height: each ray a floor point just before a wall at x = wall_x,
// plus wall points at several heights on the ray.
MapFrame wallFrame(double pan_rad, double wall_x, int stripes = 31, double fov_rad = 50.0 * kDeg)
{
  MapFrame frame;
  frame.sensor_origin_map = Eigen::Vector3d(0.0, 0.0, 0.5);
  for (int s = 0; s < stripes; ++s)
  {
    const double a = pan_rad - 0.5 * fov_rad + fov_rad * s / (stripes - 1);
    const double r = wall_x / std::cos(a);
    const Eigen::Vector2d u(std::cos(a), std::sin(a));
    for (double z : {0.3, 0.8, 1.5})
      frame.points_map.emplace_back(static_cast<float>(r * u.x()), static_cast<float>(r * u.y()), static_cast<float>(z));
    for (double f : {0.4, 0.7, 0.9})
      frame.points_map.emplace_back(static_cast<float>(f * r * u.x()), static_cast<float>(f * r * u.y()), 0.0f);
  }
  return frame;
}

TEST(OccupancyMapper, InvalidConfigRefused)
{
  OccupancyMapperConfig c;
  EXPECT_TRUE(c.validate().empty());
  c.resolution_m = 0.0;
  EXPECT_FALSE(c.validate().empty());
  EXPECT_THROW(OccupancyMapper{c}, std::invalid_argument);
  c = OccupancyMapperConfig();
  c.min_obstacle_height_m = 3.0;
  EXPECT_THROW(OccupancyMapper{c}, std::invalid_argument);
  c = OccupancyMapperConfig();
  c.miss_probability = 0.45;  // one free observation would not make a cell empty
  EXPECT_THROW(OccupancyMapper{c}, std::invalid_argument);
  c = OccupancyMapperConfig();
  c.ray_width_rad = 0.1;
  EXPECT_THROW(OccupancyMapper{c}, std::invalid_argument);
}

TEST(OccupancyMapper, FreshMapIsUnseenWithoutBoundary)
{
  OccupancyMapper m;
  EXPECT_EQ(m.width(), 200);
  EXPECT_EQ(m.height(), 200);
  EXPECT_NEAR(m.origin_x(), -5.0, 1e-6);
  EXPECT_EQ(m.stateAt(0.0, 0.0), CellState::kUnseen);
  EXPECT_EQ(m.state(-1, 0), CellState::kUnseen);
  EXPECT_TRUE(m.occlusionBoundary().empty());
}

TEST(OccupancyMapper, OcclusionBoundaryHandMade)
{
  OccupancyMapper m;
  // A 3x3 empty block at (10..12, 10..12): the 8 outer cells touch unseen, the centre does not.
  for (int iy = 10; iy <= 12; ++iy)
    for (int ix = 10; ix <= 12; ++ix)
      m.setState(ix, iy, CellState::kEmpty);
  auto b = m.occlusionBoundary();
  std::set<std::pair<int, int>> got(b.begin(), b.end());
  std::set<std::pair<int, int>> want;
  for (int iy = 10; iy <= 12; ++iy)
    for (int ix = 10; ix <= 12; ++ix)
      if (!(ix == 11 && iy == 11))
        want.emplace(ix, iy);
  EXPECT_EQ(got, want);

  // Wall the block in with occupied cells on all sides but the left: only the left column remains.
  for (int i = 9; i <= 13; ++i)
  {
    m.setState(i, 9, CellState::kOccupied);
    m.setState(i, 13, CellState::kOccupied);
    m.setState(13, i, CellState::kOccupied);
  }
  b = m.occlusionBoundary();
  got = std::set<std::pair<int, int>>(b.begin(), b.end());
  want = {{10, 10}, {10, 11}, {10, 12}};
  EXPECT_EQ(got, want);

  // Diagonal contact does not count (4-neighbourhood): an empty cell walled in on its four sides, with unseen
  // diagonal neighbours, is not on the boundary; an empty cell beside it with an unseen side is.
  OccupancyMapper d;
  d.setState(51, 51, CellState::kEmpty);
  for (const auto& n : {std::make_pair(50, 51), std::make_pair(52, 51), std::make_pair(51, 50), std::make_pair(51, 52)})
    d.setState(n.first, n.second, CellState::kOccupied);
  d.setState(53, 51, CellState::kEmpty);
  b = d.occlusionBoundary();
  got = std::set<std::pair<int, int>>(b.begin(), b.end());
  want = {{53, 51}};
  EXPECT_EQ(got, want);

  // Cells at the grid edge touch the unseen outside.
  OccupancyMapper e;
  e.setState(0, 0, CellState::kEmpty);
  e.setState(1, 0, CellState::kOccupied);
  e.setState(0, 1, CellState::kOccupied);
  b = e.occlusionBoundary();
  ASSERT_EQ(b.size(), 1u);
  EXPECT_EQ(b[0], std::make_pair(0, 0));
  EXPECT_THROW(e.setState(-1, 0, CellState::kEmpty), std::out_of_range);
}

TEST(OccupancyMapper, FreeSpaceInsertionAgainstWall)
{
  OccupancyMapper m;
  m.insert({wallFrame(0.0, 2.02)});
  for (double x = 0.1; x < 1.9; x += 0.05)
    EXPECT_EQ(m.stateAt(x, 0.0), CellState::kEmpty) << x;
  EXPECT_EQ(m.stateAt(2.02, 0.0), CellState::kOccupied);
  EXPECT_EQ(m.stateAt(2.02, 0.5), CellState::kOccupied);
  for (double x = 2.1; x < 4.5; x += 0.05)
    EXPECT_EQ(m.stateAt(x, 0.0), CellState::kUnseen) << x;
  EXPECT_EQ(m.stateAt(-0.5, 0.0), CellState::kUnseen);  // behind the sensor
  EXPECT_FALSE(m.occlusionBoundary().empty());           // the wedge's sides
  std::vector<int8_t> v;
  m.toOccupancyValues(&v);
  ASSERT_EQ(v.size(), static_cast<std::size_t>(m.width() * m.height()));
  int ix, iy;
  m.cellOf(1.0, 0.0, &ix, &iy);
  EXPECT_EQ(v[iy * m.width() + ix], 0);
  m.cellOf(2.02, 0.0, &ix, &iy);
  EXPECT_EQ(v[iy * m.width() + ix], 100);
  m.cellOf(3.0, 0.0, &ix, &iy);
  EXPECT_EQ(v[iy * m.width() + ix], -1);
  m.reset();
  EXPECT_EQ(m.stateAt(1.0, 0.0), CellState::kUnseen);
}

// Unseen cells inside the angular interval [a0, a1], in front of the wall x = wall_x and within the default
// max range (one cell margin each).
int unseenInWedge(const OccupancyMapper& m, double a0, double a1, double wall_x)
{
  int unseen = 0;
  for (int iy = 0; iy < m.height(); ++iy)
    for (int ix = 0; ix < m.width(); ++ix)
    {
      const double x = m.origin_x() + (ix + 0.5) * m.resolution();
      const double y = m.origin_y() + (iy + 0.5) * m.resolution();
      const double a = std::atan2(y, x);
      if (x <= 0.0 || x > wall_x - m.resolution() || a < a0 || a > a1 ||
          std::hypot(x, y) > m.config().max_range_m - m.resolution())
        continue;
      if (m.state(ix, iy) == CellState::kUnseen)
        ++unseen;
    }
  return unseen;
}

TEST(OccupancyMapper, SparseStripesLeaveNoSlivers)
{
  OccupancyMapper single;
  single.insert({wallFrame(0.0, 2.02)});
  EXPECT_EQ(unseenInWedge(single, -24.0 * kDeg, 24.0 * kDeg, 2.02), 0);

  OccupancyMapper sweep;
  std::vector<MapFrame> local_map;
  for (double pan : {-40.0, -20.0, 0.0, 20.0, 40.0})
    local_map.push_back(wallFrame(pan * kDeg, 2.02));
  sweep.insert(local_map);
  EXPECT_EQ(unseenInWedge(sweep, -63.0 * kDeg, 63.0 * kDeg, 2.02), 0);
  // The wall is continuous where rays are less than join_gap_m apart.
  for (double y = -2.0; y <= 2.0; y += 0.05)
    EXPECT_EQ(sweep.stateAt(2.02, y), CellState::kOccupied) << y;
  // Nothing behind the wall was marked.
  for (double y = -2.0; y <= 2.0; y += 0.05)
    EXPECT_EQ(sweep.stateAt(2.2, y), CellState::kUnseen) << y;

  // Without joining, the same sweep leaves slivers: the test can fail.
  OccupancyMapperConfig c;
  c.join_gap_m = 0.0;
  c.max_ray_gap_rad = 0.008;
  OccupancyMapper unjoined(c);
  unjoined.insert({wallFrame(0.0, 2.02)});
  EXPECT_GT(unseenInWedge(unjoined, -24.0 * kDeg, 24.0 * kDeg, 2.02), 0);
}

TEST(OccupancyMapper, DepthDiscontinuityKeepsShadowUnseen)
{
  // Left half of the rays hit a box face at x = 1.02, right half a wall at x = 2.52: behind the box stays unseen.
  MapFrame f;
  for (int s = 0; s < 31; ++s)
  {
    const double a = -25.0 * kDeg + 50.0 * kDeg * s / 30;
    const double wall = a > 0.0 ? 1.02 : 2.52;
    const double r = wall / std::cos(a);
    f.points_map.emplace_back(static_cast<float>(r * std::cos(a)), static_cast<float>(r * std::sin(a)), 0.5f);
  }
  OccupancyMapper m;
  m.insert({f});
  EXPECT_EQ(m.stateAt(1.02, 0.2), CellState::kOccupied);
  EXPECT_EQ(m.stateAt(2.52, -0.3), CellState::kOccupied);
  EXPECT_EQ(m.stateAt(1.8, 0.3), CellState::kUnseen);  // in the box's shadow
  EXPECT_EQ(m.stateAt(1.8, -0.3), CellState::kEmpty);
}

TEST(OccupancyMapper, HeightBand)
{
  MapFrame f;
  f.sensor_origin_map = Eigen::Vector3d(0.0, 0.0, 0.5);
  f.points_map.emplace_back(1.52f, 0.02f, 0.0f);   // floor: free only
  f.points_map.emplace_back(0.02f, 1.52f, 2.5f);   // above the band: ignored
  f.points_map.emplace_back(-1.52f, 0.02f, 1.0f);  // in the band: obstacle
  OccupancyMapper m;
  m.insert({f});
  EXPECT_EQ(m.stateAt(1.0, 0.02), CellState::kEmpty);
  EXPECT_EQ(m.stateAt(1.52, 0.02), CellState::kEmpty);
  EXPECT_EQ(m.stateAt(0.02, 1.0), CellState::kUnseen);
  EXPECT_EQ(m.stateAt(0.02, 1.52), CellState::kUnseen);
  EXPECT_EQ(m.stateAt(-1.0, 0.02), CellState::kEmpty);
  EXPECT_EQ(m.stateAt(-1.52, 0.02), CellState::kOccupied);
}

TEST(OccupancyMapper, MaxRange)
{
  MapFrame f;
  f.points_map.emplace_back(4.02f, 0.02f, 1.0f);  // beyond 3 m: free up to 3 m only
  OccupancyMapper m;
  m.insert({f});
  EXPECT_EQ(m.stateAt(2.9, 0.02), CellState::kEmpty);
  EXPECT_EQ(m.stateAt(3.2, 0.02), CellState::kUnseen);
  EXPECT_EQ(m.stateAt(4.02, 0.02), CellState::kUnseen);
}

TEST(OccupancyMapper, GrowsWhenPointsFallOutside)
{
  OccupancyMapper m;
  m.insert({wallFrame(0.0, 2.02)});
  const int w0 = m.width();
  MapFrame f;
  f.sensor_origin_map = Eigen::Vector3d(6.0, -6.5, 0.5);
  f.points_map.emplace_back(8.02f, -6.48f, 1.0f);
  m.insert({f});
  EXPECT_GT(m.width(), w0);
  EXPECT_LE(m.origin_y(), -6.5);
  EXPECT_EQ(m.stateAt(7.0, -6.48), CellState::kEmpty);
  EXPECT_EQ(m.stateAt(8.02, -6.48), CellState::kOccupied);
  // Earlier cells kept their place.
  EXPECT_EQ(m.stateAt(1.0, 0.0), CellState::kEmpty);
  EXPECT_EQ(m.stateAt(2.02, 0.0), CellState::kOccupied);
  EXPECT_EQ(m.stateAt(3.0, 0.0), CellState::kUnseen);
  // A frame from a wild registration is skipped, not grown to.
  MapFrame wild = f;
  wild.sensor_origin_map = Eigen::Vector3d(1e6, 0.0, 0.5);
  const int w1 = m.width();
  EXPECT_EQ(m.insert({wild, f}), 1u);
  EXPECT_EQ(m.width(), w1);
}

TEST(OccupancyMapper, ARayStopsAtASurfaceAnotherFrameSaw)
{
  // Frame 1 hits a wall cell at (1.02, 1.02); frame 2's ray from (0, 1.02) to a point 1.5 m behind it passes
  // through that cell. Within one local map the surface wins: free up to it, nothing cleared behind it.
  MapFrame hit;
  hit.points_map.emplace_back(1.02f, 1.02f, 1.0f);
  MapFrame through;
  through.sensor_origin_map = Eigen::Vector3d(0.0, 1.02, 0.5);
  through.points_map.emplace_back(2.52f, 1.04f, 1.0f);
  OccupancyMapper m;
  m.insert({ hit, through });
  EXPECT_EQ(m.stateAt(1.02, 1.02), CellState::kOccupied);
  EXPECT_EQ(m.stateAt(0.5, 1.03), CellState::kEmpty);
  EXPECT_EQ(m.stateAt(1.8, 1.03), CellState::kUnseen) << "a ray through a seen surface must not clear behind it";
  // Frame 2 alone clears its whole ray.
  OccupancyMapper alone;
  alone.insert({ through });
  EXPECT_EQ(alone.stateAt(1.8, 1.03), CellState::kEmpty);
  // In separate insertions the free update is fused: the cell is no longer clearly occupied, but never empty.
  OccupancyMapper n;
  n.insert({ hit });
  n.insert({ through });
  EXPECT_EQ(n.stateAt(1.02, 1.02), CellState::kOccupied);
}

TEST(OccupancyMapper, SpuriousPointsBehindAWallClearNothingBehindIt)
{
  // Three pan views see a wall at x = 2; a fourth frame's rays end at wrong matches 1 m behind the wall.
  std::vector<MapFrame> local_map;
  for (double pan : { -20.0, 0.0, 20.0 })
    local_map.push_back(wallFrame(pan * kDeg, 2.02));
  MapFrame ghosts;
  ghosts.sensor_origin_map = Eigen::Vector3d(0.0, 0.0, 0.5);
  for (double a = -30.0; a <= 30.0; a += 3.0)
    ghosts.points_map.emplace_back(static_cast<float>(3.0 * std::cos(a * kDeg)),
                                   static_cast<float>(3.0 * std::sin(a * kDeg)), 1.0f);
  local_map.push_back(ghosts);
  OccupancyMapper m;
  m.insert(local_map);
  int cleared_behind = 0, free_in_front = 0;
  for (double y = -1.0; y <= 1.0; y += 0.05)
  {
    free_in_front += m.stateAt(1.5, y) == CellState::kEmpty;
    cleared_behind += m.stateAt(2.5, y) == CellState::kEmpty;
  }
  EXPECT_EQ(cleared_behind, 0);
  EXPECT_GT(free_in_front, 35);
}

TEST(OccupancyMapper, AMappedSurfaceInTheBlindRangeDropsItsDirections)
{
  // A wall mapped at x = 0.33 m (seen from 1.5 m back); then a frame from the origin, 0.3 m from it: its stripes
  // on the wall, nearer than the triangulation measures, matched to wrong planes 1 m behind it, and true points
  // on a far wall at x = -2 behind the sensor.
  const auto frameAt = [](double x, const std::vector<Eigen::Vector2d>& points)
  {
    MapFrame frame;
    frame.sensor_origin_map = Eigen::Vector3d(x, 0.0, 0.9);
    for (const Eigen::Vector2d& p : points)
      frame.points_map.emplace_back(static_cast<float>(p.x()), static_cast<float>(p.y()), 1.0f);
    return frame;
  };
  std::vector<Eigen::Vector2d> wall, ghosts, far_wall;
  for (double y = -0.4; y <= 0.4; y += 0.02)
  {
    wall.emplace_back(0.33, y);
    ghosts.emplace_back(1.33, 3.0 * y);
    far_wall.emplace_back(-2.0, 3.0 * y);
  }
  std::vector<Eigen::Vector2d> seen = ghosts;
  seen.insert(seen.end(), far_wall.begin(), far_wall.end());
  for (const double blind_range_m : { 0.45, 0.0 })
  {
    OccupancyMapperConfig config;
    config.blind_range_m = blind_range_m;
    OccupancyMapper m(config);
    m.insert({ frameAt(-1.5, wall) });
    ASSERT_EQ(m.stateAt(0.33, 0.0), CellState::kOccupied);
    std::vector<MapFrame> local_map = { frameAt(0.0, seen) };
    const std::size_t dropped = m.dropBlindPoints(&local_map);
    // Only ghosts go: the far wall lies in directions with nothing near.
    EXPECT_LE(dropped, ghosts.size());
    if (blind_range_m > 0.0)
      EXPECT_GT(dropped, ghosts.size() / 2);
    else
      EXPECT_EQ(dropped, 0u);
    m.insert(local_map);
    int cleared_behind = 0, ghost_walls = 0;
    for (double y = -0.3; y <= 0.3; y += 0.05)
    {
      cleared_behind += m.stateAt(0.8, y) == CellState::kEmpty;
      ghost_walls += m.stateAt(1.33, 3.0 * y) == CellState::kOccupied;
    }
    if (blind_range_m > 0.0)
    {
      EXPECT_EQ(cleared_behind, 0);
      EXPECT_EQ(ghost_walls, 0);
      EXPECT_EQ(m.stateAt(0.33, 0.0), CellState::kOccupied);
    }
    else
    {
      EXPECT_GT(cleared_behind, 5) << "without the blind range the ghosts clear the wall's inside";
      EXPECT_GT(ghost_walls, 5);
    }
    // The other directions are mapped either way.
    EXPECT_EQ(m.stateAt(-1.0, 0.0), CellState::kEmpty);
    EXPECT_EQ(m.stateAt(-2.0, 0.0), CellState::kOccupied);
  }
  OccupancyMapperConfig invalid;
  invalid.blind_range_m = -0.1;
  EXPECT_THROW(OccupancyMapper{ invalid }, std::invalid_argument);
}

std::string tempBase(const std::string& name)
{
  return "/tmp/test_occupancy_mapper_" + std::to_string(::getpid()) + "_" + name;
}

TEST(OccupancyMapper, SaveReloadRoundTrip)
{
  OccupancyMapper m;
  std::vector<MapFrame> local_map;
  for (double pan : {-20.0, 0.0, 20.0})
    local_map.push_back(wallFrame(pan * kDeg, 2.02));
  m.insert(local_map);
  const std::string base = tempBase("map");
  std::string error;
  ASSERT_TRUE(m.save(base, &error)) << error;

  OccupancyMapper r;
  ASSERT_TRUE(OccupancyMapper::load(base + ".yaml", &r, &error)) << error;
  ASSERT_EQ(r.width(), m.width());
  ASSERT_EQ(r.height(), m.height());
  EXPECT_NEAR(r.origin_x(), m.origin_x(), 1e-6);
  EXPECT_NEAR(r.origin_y(), m.origin_y(), 1e-6);
  EXPECT_NEAR(r.resolution(), m.resolution(), 1e-9);
  int differ = 0, free = 0, occupied = 0;
  for (int iy = 0; iy < m.height(); ++iy)
    for (int ix = 0; ix < m.width(); ++ix)
    {
      differ += r.state(ix, iy) != m.state(ix, iy);
      free += m.state(ix, iy) == CellState::kEmpty;
      occupied += m.state(ix, iy) == CellState::kOccupied;
    }
  EXPECT_EQ(differ, 0);
  EXPECT_GT(free, 100);
  EXPECT_GT(occupied, 20);

  // PGM values, top row first.
  std::ifstream in(base + ".pgm", std::ios::binary);
  std::string data((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const std::string header = "P5\n" + std::to_string(m.width()) + " " + std::to_string(m.height()) + "\n255\n";
  ASSERT_EQ(data.size(), header.size() + static_cast<std::size_t>(m.width()) * m.height());
  EXPECT_EQ(data.substr(0, header.size()), header);
  const auto pixel = [&](double x, double y) {
    int ix, iy;
    m.cellOf(x, y, &ix, &iy);
    return static_cast<unsigned char>(data[header.size() + static_cast<std::size_t>(m.height() - 1 - iy) * m.width() + ix]);
  };
  EXPECT_EQ(pixel(1.0, 0.0), 254);
  EXPECT_EQ(pixel(2.02, 0.0), 0);
  EXPECT_EQ(pixel(3.0, 0.0), 205);
  EXPECT_EQ(pixel(1.0, 0.8), 254);  // above the x axis: checks the row flip together with the next line
  EXPECT_EQ(pixel(1.0, -3.0), 205);

  std::ifstream yaml(base + ".yaml");
  std::string text((std::istreambuf_iterator<char>(yaml)), std::istreambuf_iterator<char>());
  EXPECT_NE(text.find("image: test_occupancy_mapper_"), std::string::npos) << text;
  EXPECT_NE(text.find("negate: 0"), std::string::npos);
  EXPECT_NE(text.find("free_thresh: 0.196"), std::string::npos);
  std::remove((base + ".pgm").c_str());
  std::remove((base + ".yaml").c_str());

  EXPECT_FALSE(OccupancyMapper::load(base + ".yaml", &r, &error));  // gone
  EXPECT_EQ(r.width(), m.width());                                   // unchanged on failure
}

TEST(OccupancyMapper, LoadsForeignMapWithUnalignedOrigin)
{
  // A 4 x 3 map_server map whose origin is not a multiple of the resolution; image row 0 is the top (iy = 2).
  const std::string base = tempBase("foreign");
  {
    std::ofstream pgm(base + ".pgm", std::ios::binary);
    pgm << "P5\n# a comment\n4 3\n255\n";
    const unsigned char pixels[12] = {0, 0, 0, 0, 254, 205, 254, 0, 254, 254, 205, 0};
    pgm.write(reinterpret_cast<const char*>(pixels), sizeof(pixels));
    std::ofstream yaml(base + ".yaml");
    yaml << "image: " << base.substr(base.find_last_of('/') + 1) << ".pgm\nresolution: 0.1\n"
         << "origin: [-1.025, 0.41, 0.0]\nnegate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\n";
  }
  OccupancyMapper m;
  std::string error;
  ASSERT_TRUE(OccupancyMapper::load(base + ".yaml", &m, &error)) << error;
  EXPECT_EQ(m.width(), 4);
  EXPECT_EQ(m.height(), 3);
  EXPECT_NEAR(m.resolution(), 0.1, 1e-6);
  EXPECT_NEAR(m.origin_x(), -1.025, 1e-6);
  EXPECT_NEAR(m.origin_y(), 0.41, 1e-6);
  const CellState U = CellState::kUnseen, E = CellState::kEmpty, O = CellState::kOccupied;
  const CellState want[3][4] = {{E, E, U, O}, {E, U, E, O}, {O, O, O, O}};  // [iy][ix]
  for (int iy = 0; iy < 3; ++iy)
    for (int ix = 0; ix < 4; ++ix)
      EXPECT_EQ(m.state(ix, iy), want[iy][ix]) << ix << "," << iy;
  EXPECT_EQ(m.stateAt(-1.02, 0.42), E);  // just inside cell (0, 0)
  EXPECT_EQ(m.stateAt(-1.03, 0.42), U);  // just outside
  // Empty cells touching an unseen cell: (0,0) (outside left), (1,0) (right of it (2,0) is unseen), (0,1), (2,1).
  auto b = m.occlusionBoundary();
  std::set<std::pair<int, int>> got(b.begin(), b.end());
  std::set<std::pair<int, int>> expected = {{0, 0}, {1, 0}, {0, 1}, {2, 1}};
  EXPECT_EQ(got, expected);

  // Growing keeps the loaded cells where they were.
  MapFrame f;
  f.sensor_origin_map = Eigen::Vector3d(-0.5, 0.5, 0.5);
  f.points_map.emplace_back(-0.5f, -1.5f, 1.0f);
  m.insert({f});
  EXPECT_GT(m.height(), 3);
  EXPECT_EQ(m.stateAt(-1.02, 0.42), E);
  EXPECT_EQ(m.stateAt(-0.68, 0.42), O);
  EXPECT_EQ(m.stateAt(-0.73, 0.42), U);
  EXPECT_EQ(m.stateAt(-0.5, 0.0), E);
  EXPECT_EQ(m.stateAt(-0.5, -1.49), O);
  const double fx = (m.origin_x() + 1.025) / 0.1;
  EXPECT_NEAR(fx, std::round(fx), 1e-4);  // still aligned with the loaded cells

  // Corrupt inputs are refused.
  {
    std::ofstream pgm(base + ".pgm", std::ios::binary);
    pgm << "P2\n4 3\n255\n0 0 0 0 0 0 0 0 0 0 0 0\n";
  }
  EXPECT_FALSE(OccupancyMapper::load(base + ".yaml", &m, &error));
  {
    std::ofstream pgm(base + ".pgm", std::ios::binary);
    pgm << "P5\n4 3\n255\nabc";
  }
  EXPECT_FALSE(OccupancyMapper::load(base + ".yaml", &m, &error));
  EXPECT_NE(error.find("truncated"), std::string::npos) << error;
  std::remove((base + ".pgm").c_str());
  std::remove((base + ".yaml").c_str());
}

/// Files in dir whose name starts with prefix and holds ".tmp": a save under way (or one a kill cut short).
std::vector<std::string> temporaries(const std::string& dir, const std::string& prefix)
{
  std::vector<std::string> found;
  if (DIR* d = ::opendir(dir.c_str()))
  {
    while (const dirent* entry = ::readdir(d))
    {
      const std::string name = entry->d_name;
      if (name.rfind(prefix, 0) == 0 && name.find(".tmp") != std::string::npos)
        found.push_back(dir + "/" + name);
    }
    ::closedir(d);
  }
  return found;
}

bool sameMap(const OccupancyMapper& a, const OccupancyMapper& b)
{
  if (a.width() != b.width() || a.height() != b.height() || std::abs(a.origin_x() - b.origin_x()) > 1e-6 ||
      std::abs(a.origin_y() - b.origin_y()) > 1e-6)
    return false;
  for (int iy = 0; iy < a.height(); ++iy)
    for (int ix = 0; ix < a.width(); ++ix)
      if (a.state(ix, iy) != b.state(ix, iy))
        return false;
  return true;
}

// A process killed by SIGINT (default action: it dies where it stands) while saving over a map: the files
// then hold the previous map or the new one, each whole, never a cut image or a YAML of one map naming the
// image of the other. The new map is 4000 x 4000 cells (16 MB), so the kills land inside its writes.
TEST(OccupancyMapper, SaveInterruptedBySigintLeavesThePreviousMap)
{
  const std::string dir = "/tmp", prefix = "test_occupancy_mapper_" + std::to_string(::getpid()) + "_sigint";
  const std::string base = dir + "/" + prefix;
  OccupancyMapper previous;
  previous.insert({ wallFrame(0.0, 2.02) });
  OccupancyMapperConfig big;
  big.initial_half_extent_m = 100.0;
  OccupancyMapper next(big);
  next.insert({ wallFrame(0.3, 1.5) });
  std::string error;
  int cut_mid_write = 0;
  for (int round = 0; round < 6; ++round)
  {
    ASSERT_TRUE(previous.save(base, &error)) << error;
    const pid_t child = ::fork();
    ASSERT_GE(child, 0);
    if (child == 0)
    {
      for (int i = 0; i < 100; ++i)
        next.save(base, nullptr);
      ::_exit(0);
    }
    // Round 0 kills as soon as the image's temporary appears, later rounds a few milliseconds later.
    while (temporaries(dir, prefix).empty())
      std::this_thread::yield();
    std::this_thread::sleep_for(std::chrono::milliseconds(3 * round));
    const bool writing = !temporaries(dir, prefix).empty();
    ASSERT_EQ(::kill(child, SIGINT), 0);
    int status = 0;
    ASSERT_EQ(::waitpid(child, &status, 0), child);
    ASSERT_TRUE(WIFSIGNALED(status)) << "the save loop ended before the kill";

    OccupancyMapper saved;
    ASSERT_TRUE(OccupancyMapper::load(base + ".yaml", &saved, &error)) << "round " << round << ": " << error;
    const bool is_previous = sameMap(saved, previous);
    EXPECT_TRUE(is_previous || sameMap(saved, next)) << "round " << round << ": neither the previous nor the new map";
    cut_mid_write += writing && is_previous;
    for (const std::string& leftover : temporaries(dir, prefix))
      std::remove(leftover.c_str());
  }
  EXPECT_GE(cut_mid_write, 1) << "no kill landed inside a write: the test showed nothing";
  std::remove((base + ".pgm").c_str());
  std::remove((base + ".yaml").c_str());
}

TEST(OccupancyMapper, HostileBasenamesRefused)
{
  OccupancyMapper m;
  std::string error;
  for (const std::string bad : {"", "a;rm -rf x", "../etc/map", "/tmp/a/../b", "map$(id)", "a b", "dir/", "m`x`",
                                 "m\nx", "m|x"})
  {
    EXPECT_FALSE(isSafeMapBasename(bad)) << bad;
    EXPECT_FALSE(m.save(bad, &error)) << bad;
    EXPECT_FALSE(error.empty());
  }
  EXPECT_TRUE(isSafeMapBasename("/tmp/maps/office_map-1.v2"));
  EXPECT_FALSE(m.save("/nonexistent_dir_xyz/map", &error));
}

}  // namespace
}  // namespace trinocular_nbv
