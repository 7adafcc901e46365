#include "trinocular_nbv/core/world.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <limits>
#include <set>
#include <sstream>

#include <yaml-cpp/yaml.h>

namespace trinocular_nbv
{
namespace
{

// Below this a polygon is taken as degenerate [m^2].
constexpr double kMinPolygonAreaM2 = 1e-9;

double cross2(const Eigen::Vector2d& a, const Eigen::Vector2d& b)
{
  return a.x() * b.y() - a.y() * b.x();
}

double signedArea(const std::vector<Eigen::Vector2d>& polygon)
{
  double twice_area = 0.0;
  for (std::size_t i = 0; i < polygon.size(); ++i)
  {
    twice_area += cross2(polygon[i], polygon[(i + 1) % polygon.size()]);
  }
  return 0.5 * twice_area;
}

double distanceToSegment(const Eigen::Vector2d& p, const Eigen::Vector2d& a, const Eigen::Vector2d& b)
{
  const Eigen::Vector2d ab = b - a;
  const double len2 = ab.squaredNorm();
  const double s = len2 > 0.0 ? std::clamp((p - a).dot(ab) / len2, 0.0, 1.0) : 0.0;
  return (a + s * ab - p).norm();
}

double distanceToBoundary(const std::vector<Eigen::Vector2d>& polygon, const Eigen::Vector2d& p)
{
  double d = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < polygon.size(); ++i)
  {
    d = std::min(d, distanceToSegment(p, polygon[i], polygon[(i + 1) % polygon.size()]));
  }
  return d;
}

// Closed segments [p1, p2] and [q1, q2] share at least one point.
bool segmentsTouch(const Eigen::Vector2d& p1, const Eigen::Vector2d& p2, const Eigen::Vector2d& q1,
                   const Eigen::Vector2d& q2)
{
  const double d1 = cross2(q2 - q1, p1 - q1);
  const double d2 = cross2(q2 - q1, p2 - q1);
  const double d3 = cross2(p2 - p1, q1 - p1);
  const double d4 = cross2(p2 - p1, q2 - p1);
  if (((d1 > 0 && d2 < 0) || (d1 < 0 && d2 > 0)) && ((d3 > 0 && d4 < 0) || (d3 < 0 && d4 > 0)))
  {
    return true;
  }
  auto on_segment = [](const Eigen::Vector2d& a, const Eigen::Vector2d& b, const Eigen::Vector2d& p, double c) {
    return c == 0.0 && std::min(a.x(), b.x()) <= p.x() && p.x() <= std::max(a.x(), b.x()) &&
           std::min(a.y(), b.y()) <= p.y() && p.y() <= std::max(a.y(), b.y());
  };
  return on_segment(q1, q2, p1, d1) || on_segment(q1, q2, p2, d2) || on_segment(p1, p2, q1, d3) ||
         on_segment(p1, p2, q2, d4);
}

bool isSimple(const std::vector<Eigen::Vector2d>& polygon)
{
  const std::size_t n = polygon.size();
  for (std::size_t i = 0; i < n; ++i)
  {
    const Eigen::Vector2d& a = polygon[i];
    const Eigen::Vector2d& b = polygon[(i + 1) % n];
    // Adjacent edges only meet at their shared vertex unless the outline folds back on itself.
    const Eigen::Vector2d& c = polygon[(i + 2) % n];
    if (cross2(b - a, c - b) == 0.0 && (b - a).dot(c - b) < 0.0)
    {
      return false;
    }
    for (std::size_t j = i + 2; j < n; ++j)
    {
      if (i == 0 && j == n - 1)
      {
        continue;
      }
      if (segmentsTouch(a, b, polygon[j], polygon[(j + 1) % n]))
      {
        return false;
      }
    }
  }
  return true;
}

std::string indexed(const std::string& key, std::size_t i)
{
  return key + "[" + std::to_string(i) + "]";
}

std::string formatMetres(double value_m)
{
  std::ostringstream s;
  s.precision(3);
  s << std::fixed << value_m << " m";
  return s.str();
}

void requireKnownKeys(const YAML::Node& map, const std::set<std::string>& known, const std::string& prefix)
{
  for (const auto& entry : map)
  {
    const std::string name = entry.first.IsScalar() ? entry.first.Scalar() : std::string("?");
    if (known.count(name) == 0)
    {
      throw WorldFileError(prefix.empty() ? name : prefix + "." + name, "unknown key");
    }
  }
}

double readNumber(const YAML::Node& node, const std::string& key)
{
  double value = 0.0;
  if (!node.IsScalar() || !YAML::convert<double>::decode(node, value))
  {
    throw WorldFileError(key, "must be a number");
  }
  if (!std::isfinite(value))
  {
    throw WorldFileError(key, "must be finite");
  }
  return value;
}

double readPositive(const YAML::Node& node, const std::string& key)
{
  const double value = readNumber(node, key);
  if (!(value > 0.0))
  {
    throw WorldFileError(key, "must be positive");
  }
  return value;
}

std::vector<double> readNumbers(const YAML::Node& node, const std::string& key, std::size_t count,
                                const std::string& what)
{
  if (!node.IsSequence() || node.size() != count)
  {
    throw WorldFileError(key, "needs " + what);
  }
  std::vector<double> values;
  for (std::size_t i = 0; i < count; ++i)
  {
    values.push_back(readNumber(node[i], indexed(key, i)));
  }
  return values;
}

std::vector<Eigen::Vector2d> readPoints(const YAML::Node& node, const std::string& key, std::size_t min_count,
                                        const std::string& count_word, bool closed)
{
  if (!node)
  {
    throw WorldFileError(key, "is required");
  }
  if (!node.IsSequence())
  {
    throw WorldFileError(key, "must be a list of [x, y] points");
  }
  if (node.size() < min_count)
  {
    throw WorldFileError(key, "needs at least " + count_word + " points");
  }
  std::vector<Eigen::Vector2d> points;
  for (std::size_t i = 0; i < node.size(); ++i)
  {
    const std::vector<double> xy = readNumbers(node[i], indexed(key, i), 2, "two numbers [x, y]");
    points.emplace_back(xy[0], xy[1]);
    if (i > 0 && points[i] == points[i - 1])
    {
      throw WorldFileError(indexed(key, i), "repeats the previous point");
    }
  }
  if (closed && points.back() == points.front())
  {
    throw WorldFileError(indexed(key, points.size() - 1), "repeats the first point (polygons close themselves)");
  }
  return points;
}

// The box of one wall segment, counter-clockwise, extended by half the thickness beyond both ends.
Prism wallSegmentBox(const Eigen::Vector2d& p0, const Eigen::Vector2d& p1, double thickness_m, double height_m)
{
  const Eigen::Vector2d along = (p1 - p0).normalized() * (0.5 * thickness_m);
  const Eigen::Vector2d across(-along.y(), along.x());
  Prism box;
  box.footprint = { p0 - along - across, p1 + along - across, p1 + along + across, p0 - along + across };
  box.height_m = height_m;
  return box;
}

// Refuses a position inside or too close to any solid; `key` names the position in messages.
void requireFreeSpace(const World& world, const Eigen::Vector2d& p, const std::string& key, double min_clearance_m)
{
  auto check = [&](const Prism& solid, const std::string& solid_key) {
    const double d = distanceToBoundary(solid.footprint, p);
    if (d == 0.0 || pointInPolygon(solid.footprint, p))
    {
      throw WorldFileError(key, "lies inside " + solid_key);
    }
    if (d < min_clearance_m)
    {
      throw WorldFileError(key, "is only " + formatMetres(d) + " from " + solid_key + ", needs " +
                                    formatMetres(min_clearance_m) + " of free space");
    }
  };
  for (std::size_t i = 0; i < world.walls.size(); ++i)
  {
    const Wall& wall = world.walls[i];
    for (std::size_t j = 0; j + 1 < wall.points.size(); ++j)
    {
      check(wallSegmentBox(wall.points[j], wall.points[j + 1], wall.thickness_m, wall.height_m), indexed("walls", i));
    }
  }
  for (std::size_t i = 0; i < world.obstacles.size(); ++i)
  {
    check(world.obstacles[i], indexed("obstacles", i));
  }
}

World parseDocument(const YAML::Node& root, double min_clearance_m)
{
  if (!root.IsMap())
  {
    throw WorldFileError("yaml", "the document must be a mapping of keys");
  }
  requireKnownKeys(root, { "format", "name", "wall_height", "walls", "obstacles", "start", "target" }, "");

  const YAML::Node format = root["format"];
  if (!format)
  {
    throw WorldFileError("format", "is required (format: 1)");
  }
  int format_version = 0;
  if (!format.IsScalar() || !YAML::convert<int>::decode(format, format_version))
  {
    throw WorldFileError("format", "must be the integer 1");
  }
  if (format_version != 1)
  {
    throw WorldFileError("format", "unsupported version " + std::to_string(format_version) + ", expected 1");
  }

  World world;
  if (const YAML::Node name = root["name"])
  {
    if (!name.IsScalar())
    {
      throw WorldFileError("name", "must be a string");
    }
    world.name = name.Scalar();
  }
  if (const YAML::Node wall_height = root["wall_height"])
  {
    world.wall_height_m = readPositive(wall_height, "wall_height");
  }

  if (const YAML::Node walls = root["walls"])
  {
    if (!walls.IsSequence())
    {
      throw WorldFileError("walls", "must be a list");
    }
    for (std::size_t i = 0; i < walls.size(); ++i)
    {
      const std::string key = indexed("walls", i);
      const YAML::Node node = walls[i];
      if (!node.IsMap())
      {
        throw WorldFileError(key, "must be a mapping with points, thickness, height");
      }
      requireKnownKeys(node, { "points", "thickness", "height" }, key);
      Wall wall;
      wall.points = readPoints(node["points"], key + ".points", 2, "two", false);
      wall.thickness_m = node["thickness"] ? readPositive(node["thickness"], key + ".thickness") : 0.1;
      wall.height_m = node["height"] ? readPositive(node["height"], key + ".height") : world.wall_height_m;
      world.walls.push_back(wall);
    }
  }

  if (const YAML::Node obstacles = root["obstacles"])
  {
    if (!obstacles.IsSequence())
    {
      throw WorldFileError("obstacles", "must be a list");
    }
    for (std::size_t i = 0; i < obstacles.size(); ++i)
    {
      const std::string key = indexed("obstacles", i);
      const YAML::Node node = obstacles[i];
      if (!node.IsMap())
      {
        throw WorldFileError(key, "must be a mapping with points, height");
      }
      requireKnownKeys(node, { "points", "height" }, key);
      Prism prism;
      prism.footprint = readPoints(node["points"], key + ".points", 3, "three", true);
      if (std::abs(signedArea(prism.footprint)) < kMinPolygonAreaM2)
      {
        throw WorldFileError(key + ".points", "polygon has zero area");
      }
      if (!isSimple(prism.footprint))
      {
        throw WorldFileError(key + ".points", "polygon intersects itself");
      }
      if (signedArea(prism.footprint) < 0.0)
      {
        std::reverse(prism.footprint.begin(), prism.footprint.end());
      }
      prism.height_m = node["height"] ? readPositive(node["height"], key + ".height") : world.wall_height_m;
      world.obstacles.push_back(prism);
    }
  }

  const YAML::Node start = root["start"];
  if (!start)
  {
    throw WorldFileError("start", "is required ([x, y, yaw])");
  }
  const std::vector<double> pose = readNumbers(start, "start", 3, "three numbers [x, y, yaw]");
  world.start = Pose2D{ pose[0], pose[1], pose[2] };
  requireFreeSpace(world, Eigen::Vector2d(pose[0], pose[1]), "start", min_clearance_m);

  if (const YAML::Node target = root["target"])
  {
    const std::vector<double> xy = readNumbers(target, "target", 2, "two numbers [x, y]");
    world.target = Eigen::Vector2d(xy[0], xy[1]);
    requireFreeSpace(world, *world.target, "target", min_clearance_m);
  }
  return world;
}

}  // namespace

WorldFileError::WorldFileError(const std::string& key, const std::string& reason)
  : std::runtime_error("world file: " + key + ": " + reason), key_(key)
{
}

std::vector<Prism> World::solids() const
{
  std::vector<Prism> result;
  for (const Wall& wall : walls)
  {
    for (std::size_t j = 0; j + 1 < wall.points.size(); ++j)
    {
      result.push_back(wallSegmentBox(wall.points[j], wall.points[j + 1], wall.thickness_m, wall.height_m));
    }
  }
  result.insert(result.end(), obstacles.begin(), obstacles.end());
  return result;
}

void World::bounds(Eigen::Vector2d* min_corner, Eigen::Vector2d* max_corner) const
{
  const std::vector<Prism> all = solids();
  if (all.empty())
  {
    *min_corner = *max_corner = Eigen::Vector2d(start.x_m, start.y_m);
    return;
  }
  min_corner->setConstant(std::numeric_limits<double>::infinity());
  max_corner->setConstant(-std::numeric_limits<double>::infinity());
  for (const Prism& solid : all)
  {
    for (const Eigen::Vector2d& p : solid.footprint)
    {
      *min_corner = min_corner->cwiseMin(p);
      *max_corner = max_corner->cwiseMax(p);
    }
  }
}

World parseWorld(const std::string& yaml_text, double min_clearance_m)
{
  if (!std::isfinite(min_clearance_m) || min_clearance_m < 0.0)
  {
    throw std::invalid_argument("parseWorld: min_clearance_m must be finite and non-negative");
  }
  YAML::Node root;
  try
  {
    root = YAML::Load(yaml_text);
  }
  catch (const YAML::ParserException& e)
  {
    throw WorldFileError("yaml", "syntax error at line " + std::to_string(e.mark.line + 1) + ", column " +
                                     std::to_string(e.mark.column + 1) + ": " + e.msg);
  }
  return parseDocument(root, min_clearance_m);
}

World loadWorld(const std::string& path, double min_clearance_m)
{
  std::ifstream file(path);
  if (!file)
  {
    throw WorldFileError("file", "cannot read '" + path + "'");
  }
  std::stringstream text;
  text << file.rdbuf();
  return parseWorld(text.str(), min_clearance_m);
}

bool pointInPolygon(const std::vector<Eigen::Vector2d>& polygon, const Eigen::Vector2d& point)
{
  bool inside = false;
  const std::size_t n = polygon.size();
  for (std::size_t i = 0, j = n - 1; i < n; j = i++)
  {
    const Eigen::Vector2d& a = polygon[i];
    const Eigen::Vector2d& b = polygon[j];
    if ((a.y() > point.y()) != (b.y() > point.y()))
    {
      const double x_cross = a.x() + (point.y() - a.y()) * (b.x() - a.x()) / (b.y() - a.y());
      if (point.x() == x_cross)
      {
        return false;  // on the boundary: not strictly inside
      }
      if (point.x() < x_cross)
      {
        inside = !inside;
      }
    }
    else if (a.y() == point.y() && b.y() == point.y() && std::min(a.x(), b.x()) <= point.x() &&
             point.x() <= std::max(a.x(), b.x()))
    {
      return false;  // on a horizontal edge
    }
  }
  return inside;
}

}  // namespace trinocular_nbv
