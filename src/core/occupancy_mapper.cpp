#include "trinocular_nbv/core/occupancy_mapper.h"
#include "trinocular_nbv/core/map_files.h"

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cstdlib>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <limits>
#include <sstream>
#include <stdexcept>

#include <mrpt/maps/COccupancyGridMap2D.h>
#include <yaml-cpp/yaml.h>

namespace trinocular_nbv
{

namespace
{

constexpr uint8_t kMarkNone = 0;
constexpr uint8_t kMarkFree = 1;
constexpr uint8_t kMarkOccupied = 2;

constexpr uint8_t kPgmFree = 254;
constexpr uint8_t kPgmOccupied = 0;
constexpr uint8_t kPgmUnseen = 205;

/// The nearest occupied cell of an insertion around one sensor origin, per azimuth bin. Free space is marked
/// only in front of it: a ray cannot pass through a surface that the same local map saw (its frames sample
/// different azimuths, so one frame's spurious far point would otherwise clear a streak through a wall
/// another frame saw, and a chord joining two rays across a convex corner would clear the corner's inside).
struct OcclusionHorizon
{
  static constexpr int kBins = 8192;
  Eigen::Vector2d origin = Eigen::Vector2d::Zero();
  double margin_m = 0.0;  ///< half a cell: the surface cell itself and what lies in front of it stay visible
  std::vector<double> range_m = std::vector<double>(kBins, std::numeric_limits<double>::infinity());

  static int bin(double azimuth_rad)
  {
    const int b = static_cast<int>(std::floor((azimuth_rad + M_PI) * (kBins / (2.0 * M_PI))));
    return ((b % kBins) + kBins) % kBins;
  }

  OcclusionHorizon(const Eigen::Vector2d& o, const std::vector<Eigen::Vector2d>& occupied_centres, double resolution,
                   double max_range_m)
    : origin(o), margin_m(0.5 * resolution)
  {
    const double reach = max_range_m + resolution;
    for (const Eigen::Vector2d& c : occupied_centres)
    {
      const Eigen::Vector2d d = c - origin;
      const double r = d.norm();
      if (r > reach || r < 1e-9)
        continue;
      // The cell spans half a cell either side of its centre across the line of sight.
      const double half_width_rad = r <= margin_m ? M_PI : std::asin(margin_m / r);
      const double azimuth = std::atan2(d.y(), d.x());
      const int first = bin(azimuth - half_width_rad);
      const int count = std::min(kBins, static_cast<int>(std::ceil(2.0 * half_width_rad * kBins / (2.0 * M_PI))) + 1);
      for (int k = 0; k < count; ++k)
      {
        double& nearest = range_m[(first + k) % kBins];
        nearest = std::min(nearest, r);
      }
    }
  }

  /// Whether p lies in front of (or in) the nearest occupied cell in its direction.
  bool visible(const Eigen::Vector2d& p) const
  {
    const Eigen::Vector2d d = p - origin;
    return d.norm() <= range_m[bin(std::atan2(d.y(), d.x()))] + margin_m;
  }
};

/// Cell marks of one insertion over the (already grown) grid: occupied overrides free.
struct Marks
{
  int width = 0;
  int height = 0;
  double origin_x = 0.0;
  double origin_y = 0.0;
  double resolution = 1.0;
  std::vector<uint8_t> cells;

  void mark(double x, double y, uint8_t value)
  {
    const int ix = static_cast<int>(std::floor((x - origin_x) / resolution));
    const int iy = static_cast<int>(std::floor((y - origin_y) / resolution));
    if (ix < 0 || iy < 0 || ix >= width || iy >= height)
      return;
    uint8_t& cell = cells[static_cast<std::size_t>(iy) * width + ix];
    cell = std::max(cell, value);
  }

  // Samples at a quarter cell, so every cell the segment crosses more than a corner is marked; with a horizon,
  // free marking stops where the segment passes behind an occupied cell.
  void markSegment(const Eigen::Vector2d& a, const Eigen::Vector2d& b, uint8_t value,
                   const OcclusionHorizon* horizon = nullptr);

  // Free for every cell whose centre lies inside the triangle (edges included) and in front of the horizon.
  void fillTriangle(const Eigen::Vector2d& a, const Eigen::Vector2d& b, const Eigen::Vector2d& c,
                    const OcclusionHorizon& horizon)
  {
    const auto cross = [](const Eigen::Vector2d& u, const Eigen::Vector2d& v) { return u.x() * v.y() - u.y() * v.x(); };
    const double area2 = cross(b - a, c - a);
    if (std::abs(area2) < 1e-12)
      return;
    const double sign = area2 > 0.0 ? 1.0 : -1.0;
    const double eps = 1e-9;
    const int ix0 = std::max(0, static_cast<int>(std::floor((std::min({a.x(), b.x(), c.x()}) - origin_x) / resolution)));
    const int ix1 = std::min(width - 1, static_cast<int>(std::floor((std::max({a.x(), b.x(), c.x()}) - origin_x) / resolution)));
    const int iy0 = std::max(0, static_cast<int>(std::floor((std::min({a.y(), b.y(), c.y()}) - origin_y) / resolution)));
    const int iy1 = std::min(height - 1, static_cast<int>(std::floor((std::max({a.y(), b.y(), c.y()}) - origin_y) / resolution)));
    for (int iy = iy0; iy <= iy1; ++iy)
      for (int ix = ix0; ix <= ix1; ++ix)
      {
        const Eigen::Vector2d p(origin_x + (ix + 0.5) * resolution, origin_y + (iy + 0.5) * resolution);
        if (sign * cross(b - a, p - a) >= -eps && sign * cross(c - b, p - b) >= -eps &&
            sign * cross(a - c, p - c) >= -eps && horizon.visible(p))
        {
          uint8_t& cell = cells[static_cast<std::size_t>(iy) * width + ix];
          cell = std::max(cell, kMarkFree);
        }
      }
  }
};

void Marks::markSegment(const Eigen::Vector2d& a, const Eigen::Vector2d& b, uint8_t value,
                        const OcclusionHorizon* horizon)
{
  const double length = (b - a).norm();
  const int steps = std::max(1, static_cast<int>(std::ceil(length / (0.25 * resolution))));
  for (int k = 0; k <= steps; ++k)
  {
    const Eigen::Vector2d p = a + (b - a) * (static_cast<double>(k) / steps);
    if (horizon && !horizon->visible(p))
      return;
    mark(p.x(), p.y(), value);
  }
}

/// One ray of a frame: its end and what lies beyond it.
struct Ray
{
  double azimuth_rad = 0.0;
  Eigen::Vector2d end = Eigen::Vector2d::Zero();
  bool end_is_hit = false;
  std::vector<Eigen::Vector2d> far_hits;   ///< hits beyond the end, within range (seen over a low object)
  std::vector<Eigen::Vector2d> far_floor;  ///< floor points beyond the end, within range
};

struct FrameRays
{
  Eigen::Vector2d origin = Eigen::Vector2d::Zero();
  std::vector<Ray> rays;  ///< ascending azimuth
};

struct PolarPoint
{
  double azimuth_rad;
  double range_m;
  Eigen::Vector2d xy;
  bool hit;
};

FrameRays buildRays(const MapFrame& frame, const OccupancyMapperConfig& config)
{
  FrameRays out;
  out.origin = frame.sensor_origin_map.head<2>();
  std::vector<PolarPoint> points;
  points.reserve(frame.points_map.size());
  for (const Eigen::Vector3f& p : frame.points_map)
  {
    if (!p.allFinite() || p.z() > config.max_obstacle_height_m)
      continue;
    const Eigen::Vector2d xy = p.head<2>().cast<double>();
    const Eigen::Vector2d d = xy - out.origin;
    const double range = d.norm();
    if (range < 1e-6)
      continue;
    const double azimuth = std::atan2(d.y(), d.x());
    points.push_back({azimuth, range, xy, p.z() >= config.min_obstacle_height_m});
  }
  std::sort(points.begin(), points.end(),
            [](const PolarPoint& a, const PolarPoint& b) { return a.azimuth_rad < b.azimuth_rad; });

  std::size_t begin = 0;
  while (begin < points.size())
  {
    std::size_t end = begin + 1;
    while (end < points.size() && points[end].azimuth_rad - points[begin].azimuth_rad <= config.ray_width_rad)
      ++end;
    // The ray ends at its nearest hit in range; otherwise at its farthest free evidence.
    const PolarPoint* nearest_hit = nullptr;
    for (std::size_t i = begin; i < end; ++i)
      if (points[i].hit && points[i].range_m <= config.max_range_m &&
          (nearest_hit == nullptr || points[i].range_m < nearest_hit->range_m))
        nearest_hit = &points[i];
    Ray ray;
    if (nearest_hit != nullptr)
    {
      ray.end = nearest_hit->xy;
      ray.end_is_hit = true;
      ray.azimuth_rad = nearest_hit->azimuth_rad;
      for (std::size_t i = begin; i < end; ++i)
      {
        const PolarPoint& q = points[i];
        if (&q == nearest_hit || q.range_m > config.max_range_m || q.range_m <= nearest_hit->range_m)
          continue;
        (q.hit ? ray.far_hits : ray.far_floor).push_back(q.xy);
      }
    }
    else
    {
      double best_range = -1.0;
      for (std::size_t i = begin; i < end; ++i)
      {
        const PolarPoint& q = points[i];
        const double range = std::min(q.range_m, config.max_range_m);
        if (range > best_range)
        {
          best_range = range;
          ray.end = out.origin + (q.xy - out.origin) * (range / q.range_m);
          ray.azimuth_rad = q.azimuth_rad;
        }
      }
    }
    out.rays.push_back(std::move(ray));
    begin = end;
  }
  return out;
}

/// How two neighbouring rays of a frame connect.
enum class RayPair
{
  kApart,          ///< too far apart in azimuth: nothing between them is known
  kJoined,         ///< ends on one surface: the triangle up to it is free, the segment between the ends a surface
  kDiscontinuity,  ///< a depth step: only the sector up to the nearer end is free
};

RayPair connect(const Eigen::Vector2d& o, const Ray& a, const Ray& b, double gap_rad, const OccupancyMapperConfig& config)
{
  if (gap_rad > config.max_ray_gap_rad || gap_rad <= 0.0)
    return RayPair::kApart;
  const Eigen::Vector2d segment = b.end - a.end;
  const double length = segment.norm();
  if (length > config.join_gap_m)
    return RayPair::kDiscontinuity;
  if (length > 1e-9)
  {
    const double range_a = (a.end - o).norm();
    const double range_b = (b.end - o).norm();
    const Eigen::Vector2d far_dir = ((range_a > range_b ? a.end : b.end) - o).normalized();
    const double cos_angle = std::min(1.0, std::abs(segment.dot(far_dir)) / length);
    if (std::acos(cos_angle) < config.min_join_angle_rad)
      return RayPair::kDiscontinuity;
  }
  return RayPair::kJoined;
}

/// Calls f(a, b, how) for every pair of neighbouring rays (the last with the first, across +-pi).
template <typename F>
void forEachRayPair(const FrameRays& frame, const OccupancyMapperConfig& config, F f)
{
  const std::size_t n = frame.rays.size();
  if (n < 2)
    return;
  for (std::size_t k = 0; k < n; ++k)
  {
    const std::size_t next = (k + 1) % n;
    if (next == 0 && n < 3)
      break;
    const Ray& a = frame.rays[k];
    const Ray& b = frame.rays[next];
    const double gap = b.azimuth_rad - a.azimuth_rad + (next == 0 ? 2.0 * M_PI : 0.0);
    f(a, b, connect(frame.origin, a, b, gap, config));
  }
}

/// First pass: the surfaces a frame saw.
void markOccupied(const FrameRays& frame, const OccupancyMapperConfig& config, Marks* marks)
{
  for (const Ray& ray : frame.rays)
  {
    if (ray.end_is_hit)
      marks->mark(ray.end.x(), ray.end.y(), kMarkOccupied);
    for (const Eigen::Vector2d& p : ray.far_hits)
      marks->mark(p.x(), p.y(), kMarkOccupied);
  }
  forEachRayPair(frame, config, [&](const Ray& a, const Ray& b, RayPair how) {
    if (how == RayPair::kJoined && a.end_is_hit && b.end_is_hit)
      marks->markSegment(a.end, b.end, kMarkOccupied);
  });
}

/// Second pass: the free space a frame saw, in front of every surface of the insertion.
void markFree(const FrameRays& frame, const OccupancyMapperConfig& config, const OcclusionHorizon& horizon,
              Marks* marks)
{
  const Eigen::Vector2d& o = frame.origin;
  for (const Ray& ray : frame.rays)
  {
    marks->markSegment(o, ray.end, kMarkFree, &horizon);
    // Floor seen over a low object: measured, so free whatever lies in front.
    for (const Eigen::Vector2d& p : ray.far_floor)
      marks->mark(p.x(), p.y(), kMarkFree);
  }
  forEachRayPair(frame, config, [&](const Ray& a, const Ray& b, RayPair how) {
    if (how == RayPair::kJoined)
    {
      marks->fillTriangle(o, a.end, b.end, horizon);
    }
    else if (how == RayPair::kDiscontinuity)
    {
      const double range_a = (a.end - o).norm();
      const double range_b = (b.end - o).norm();
      const double r = std::min(range_a, range_b);
      marks->fillTriangle(o, o + (a.end - o) * (r / range_a), o + (b.end - o) * (r / range_b), horizon);
    }
  });
}

void setError(std::string* error, const std::string& text)
{
  if (error)
    *error = text;
}

// Reads the next PGM header token, skipping whitespace and '#' comments.
bool readPgmToken(std::istream& in, std::string* token)
{
  token->clear();
  int c;
  while ((c = in.get()) != EOF)
  {
    if (c == '#')
    {
      while ((c = in.get()) != EOF && c != '\n')
      {
      }
      continue;
    }
    if (!std::isspace(c))
      break;
  }
  if (c == EOF)
    return false;
  token->push_back(static_cast<char>(c));
  while ((c = in.peek()) != EOF && !std::isspace(c) && c != '#')
    token->push_back(static_cast<char>(in.get()));
  return true;
}

}  // namespace

std::string OccupancyMapperConfig::validate() const
{
  const auto finite_positive = [](double v) { return std::isfinite(v) && v > 0.0; };
  if (!(std::isfinite(resolution_m) && resolution_m >= 1e-3 && resolution_m <= 10.0))
    return "resolution_m must be in [0.001, 10] m";
  if (!(finite_positive(initial_half_extent_m) && initial_half_extent_m >= resolution_m && initial_half_extent_m <= 1e4))
    return "initial_half_extent_m must be in [resolution_m, 10000] m";
  if (!(std::isfinite(max_half_extent_m) && max_half_extent_m >= initial_half_extent_m && max_half_extent_m <= 1e4))
    return "max_half_extent_m must be in [initial_half_extent_m, 10000] m";
  if (!(std::isfinite(min_obstacle_height_m) && std::isfinite(max_obstacle_height_m) &&
        min_obstacle_height_m < max_obstacle_height_m))
    return "needs finite min_obstacle_height_m < max_obstacle_height_m";
  if (!(finite_positive(max_range_m) && max_range_m < max_half_extent_m))
    return "max_range_m must be positive and below max_half_extent_m";
  if (!finite_positive(ray_width_rad) || ray_width_rad >= max_ray_gap_rad)
    return "ray_width_rad must be positive and below max_ray_gap_rad";
  if (!(std::isfinite(max_ray_gap_rad) && max_ray_gap_rad < M_PI))
    return "max_ray_gap_rad must be below pi";
  if (!(std::isfinite(join_gap_m) && join_gap_m >= 0.0))
    return "join_gap_m must be non-negative";
  if (!(std::isfinite(min_join_angle_rad) && min_join_angle_rad >= 0.0 && min_join_angle_rad <= M_PI / 2))
    return "min_join_angle_rad must be in [0, pi/2]";
  if (!(std::isfinite(blind_range_m) && blind_range_m >= 0.0 && blind_range_m < max_range_m))
    return "blind_range_m must be in [0, max_range_m)";
  if (!(free_threshold > 0.0 && free_threshold < 0.5 && occupied_threshold > 0.5 && occupied_threshold < 1.0))
    return "needs 0 < free_threshold < 0.5 < occupied_threshold < 1";
  // One observation must decide a fresh cell, else a single sweep would leave cells undecided.
  if (!(hit_probability >= occupied_threshold && hit_probability < 1.0))
    return "hit_probability must be in [occupied_threshold, 1)";
  if (!(miss_probability <= free_threshold && miss_probability > 0.0))
    return "miss_probability must be in (0, free_threshold]";
  return "";
}

OccupancyMapper::OccupancyMapper(const OccupancyMapperConfig& config) : config_(config)
{
  const std::string error = config_.validate();
  if (!error.empty())
    throw std::invalid_argument("occupancy mapper: " + error);
  reset();
}

OccupancyMapper::~OccupancyMapper() = default;

OccupancyMapper::OccupancyMapper(const OccupancyMapper& other)
  : config_(other.config_)
  , grid_(std::make_unique<mrpt::maps::COccupancyGridMap2D>(*other.grid_))
  , observed_(other.observed_)
  , offset_x_m_(other.offset_x_m_)
  , offset_y_m_(other.offset_y_m_)
{
}

OccupancyMapper::OccupancyMapper(OccupancyMapper&& other) noexcept = default;
OccupancyMapper& OccupancyMapper::operator=(OccupancyMapper&& other) noexcept = default;

OccupancyMapper& OccupancyMapper::operator=(const OccupancyMapper& other)
{
  if (this != &other)
  {
    config_ = other.config_;
    grid_ = std::make_unique<mrpt::maps::COccupancyGridMap2D>(*other.grid_);
    observed_ = other.observed_;
    offset_x_m_ = other.offset_x_m_;
    offset_y_m_ = other.offset_y_m_;
  }
  return *this;
}

void OccupancyMapper::reset()
{
  const float h = static_cast<float>(config_.initial_half_extent_m);
  grid_ = std::make_unique<mrpt::maps::COccupancyGridMap2D>(-h, h, -h, h, static_cast<float>(config_.resolution_m));
  observed_.assign(static_cast<std::size_t>(width()) * height(), 0);
  offset_x_m_ = 0.0;
  offset_y_m_ = 0.0;
}

int OccupancyMapper::width() const { return static_cast<int>(grid_->getSizeX()); }
int OccupancyMapper::height() const { return static_cast<int>(grid_->getSizeY()); }
double OccupancyMapper::resolution() const { return grid_->getResolution(); }
double OccupancyMapper::origin_x() const { return grid_->getXMin() + offset_x_m_; }
double OccupancyMapper::origin_y() const { return grid_->getYMin() + offset_y_m_; }

void OccupancyMapper::cellOf(double x_m, double y_m, int* ix, int* iy) const
{
  *ix = static_cast<int>(std::floor((x_m - origin_x()) / resolution()));
  *iy = static_cast<int>(std::floor((y_m - origin_y()) / resolution()));
}

bool OccupancyMapper::inside(int ix, int iy) const { return ix >= 0 && iy >= 0 && ix < width() && iy < height(); }

CellState OccupancyMapper::state(int ix, int iy) const
{
  if (!inside(ix, iy) || !observed_[static_cast<std::size_t>(iy) * width() + ix])
    return CellState::kUnseen;
  // MRPT cells hold the probability of being free.
  const double p_occupied = 1.0 - grid_->getCell(ix, iy);
  if (p_occupied <= config_.free_threshold)
    return CellState::kEmpty;
  return CellState::kOccupied;
}

CellState OccupancyMapper::stateAt(double x_m, double y_m) const
{
  int ix, iy;
  cellOf(x_m, y_m, &ix, &iy);
  return state(ix, iy);
}

void OccupancyMapper::setState(int ix, int iy, CellState state)
{
  if (!inside(ix, iy))
    throw std::out_of_range("occupancy mapper: setState outside the grid");
  const std::size_t index = static_cast<std::size_t>(iy) * width() + ix;
  switch (state)
  {
    case CellState::kUnseen:
      observed_[index] = 0;
      grid_->setCell(ix, iy, 0.5f);
      break;
    case CellState::kEmpty:
      observed_[index] = 1;
      grid_->setCell(ix, iy, static_cast<float>(1.0 - config_.miss_probability));
      break;
    case CellState::kOccupied:
      observed_[index] = 1;
      grid_->setCell(ix, iy, static_cast<float>(1.0 - config_.hit_probability));
      break;
  }
}

void OccupancyMapper::growToInclude(double x_min, double x_max, double y_min, double y_max)
{
  const double res = resolution();
  if (x_min >= origin_x() + res && y_min >= origin_y() + res && x_max < origin_x() + (width() - 1) * res &&
      y_max < origin_y() + (height() - 1) * res)
    return;
  const int old_width = width();
  const int old_height = height();
  const double old_x = origin_x();
  const double old_y = origin_y();
  // resizeGrid takes MRPT's own coordinates, which differ from ours by the offset.
  grid_->resizeGrid(static_cast<float>(std::min(x_min - res, old_x) - offset_x_m_),
                    static_cast<float>(std::max(x_max + res, old_x + old_width * res) - offset_x_m_),
                    static_cast<float>(std::min(y_min - res, old_y) - offset_y_m_),
                    static_cast<float>(std::max(y_max + res, old_y + old_height * res) - offset_y_m_), 0.5f, true);
  std::vector<uint8_t> observed(static_cast<std::size_t>(width()) * height(), 0);
  for (int iy = 0; iy < old_height; ++iy)
    for (int ix = 0; ix < old_width; ++ix)
    {
      if (!observed_[static_cast<std::size_t>(iy) * old_width + ix])
        continue;
      int nx, ny;
      cellOf(old_x + (ix + 0.5) * res, old_y + (iy + 0.5) * res, &nx, &ny);
      if (inside(nx, ny))
        observed[static_cast<std::size_t>(ny) * width() + nx] = 1;
    }
  observed_ = std::move(observed);
}

std::size_t OccupancyMapper::insert(const std::vector<MapFrame>& local_map)
{
  std::vector<FrameRays> frames;
  frames.reserve(local_map.size());
  double x_min = std::numeric_limits<double>::infinity(), y_min = x_min;
  double x_max = -x_min, y_max = -x_min;
  const auto extend = [&](const Eigen::Vector2d& p) {
    x_min = std::min(x_min, p.x());
    x_max = std::max(x_max, p.x());
    y_min = std::min(y_min, p.y());
    y_max = std::max(y_max, p.y());
  };
  for (const MapFrame& frame : local_map)
  {
    const double reach = config_.max_half_extent_m - config_.max_range_m;
    if (!frame.sensor_origin_map.allFinite() || std::abs(frame.sensor_origin_map.x()) > reach ||
        std::abs(frame.sensor_origin_map.y()) > reach)
      continue;
    frames.push_back(buildRays(frame, config_));
    extend(frames.back().origin);
    for (const Ray& ray : frames.back().rays)
    {
      extend(ray.end);
      for (const Eigen::Vector2d& p : ray.far_hits)
        extend(p);
      for (const Eigen::Vector2d& p : ray.far_floor)
        extend(p);
    }
  }
  if (frames.empty())
    return 0;
  growToInclude(x_min, x_max, y_min, y_max);

  Marks marks;
  marks.width = width();
  marks.height = height();
  marks.origin_x = origin_x();
  marks.origin_y = origin_y();
  marks.resolution = resolution();
  marks.cells.assign(static_cast<std::size_t>(marks.width) * marks.height, kMarkNone);
  for (const FrameRays& frame : frames)
    markOccupied(frame, config_, &marks);
  std::vector<Eigen::Vector2d> occupied_centres;
  for (int iy = 0; iy < marks.height; ++iy)
    for (int ix = 0; ix < marks.width; ++ix)
      if (marks.cells[static_cast<std::size_t>(iy) * marks.width + ix] == kMarkOccupied)
        occupied_centres.emplace_back(marks.origin_x + (ix + 0.5) * marks.resolution,
                                      marks.origin_y + (iy + 0.5) * marks.resolution);
  for (const FrameRays& frame : frames)
    markFree(frame, config_, OcclusionHorizon(frame.origin, occupied_centres, marks.resolution, config_.max_range_m),
             &marks);

  // MRPT fuses probabilities of being free.
  const float p_free_hit = static_cast<float>(1.0 - config_.hit_probability);
  const float p_free_miss = static_cast<float>(1.0 - config_.miss_probability);
  for (int iy = 0; iy < marks.height; ++iy)
    for (int ix = 0; ix < marks.width; ++ix)
    {
      const std::size_t index = static_cast<std::size_t>(iy) * marks.width + ix;
      if (marks.cells[index] == kMarkNone)
        continue;
      grid_->updateCell(ix, iy, marks.cells[index] == kMarkOccupied ? p_free_hit : p_free_miss);
      observed_[index] = 1;
    }
  return frames.size();
}

std::size_t OccupancyMapper::dropBlindPoints(std::vector<MapFrame>* local_map) const
{
  std::size_t dropped = 0;
  for (MapFrame& frame : *local_map)
  {
    if (!frame.sensor_origin_map.allFinite())
      continue;
    const Eigen::Vector2d origin = frame.sensor_origin_map.head<2>();
    const std::vector<uint8_t> blind = blindDirections(origin);
    if (blind.empty())
      continue;
    const auto is_blind = [&](const Eigen::Vector3f& p)
    {
      const Eigen::Vector2d d = p.head<2>().cast<double>() - origin;
      return p.allFinite() && d.squaredNorm() > 0.0 && blind[OcclusionHorizon::bin(std::atan2(d.y(), d.x()))];
    };
    std::vector<Eigen::Vector3f>& points = frame.points_map;
    const auto kept_end = std::remove_if(points.begin(), points.end(), is_blind);
    dropped += static_cast<std::size_t>(points.end() - kept_end);
    points.erase(kept_end, points.end());
  }
  return dropped;
}

std::vector<uint8_t> OccupancyMapper::blindDirections(const Eigen::Vector2d& origin) const
{
  std::vector<uint8_t> blind;
  const double res = resolution();
  const double range = config_.blind_range_m;
  if (!(range > 0.0))
    return blind;
  int cx = 0, cy = 0;
  cellOf(origin.x(), origin.y(), &cx, &cy);
  const int reach = static_cast<int>(std::ceil(range / res)) + 1;
  const double half_diagonal = res * M_SQRT1_2;
  constexpr double kBinRad = 2.0 * M_PI / OcclusionHorizon::kBins;
  for (int iy = cy - reach; iy <= cy + reach; ++iy)
    for (int ix = cx - reach; ix <= cx + reach; ++ix)
    {
      if (state(ix, iy) != CellState::kOccupied)
        continue;
      const Eigen::Vector2d d(origin_x() + (ix + 0.5) * res - origin.x(), origin_y() + (iy + 0.5) * res - origin.y());
      const double r = d.norm();
      // The sensor's own cell (a robot never stands on an occupied cell) says nothing about a direction.
      if (r > range || r < res)
        continue;
      if (blind.empty())
        blind.assign(OcclusionHorizon::kBins, 0);
      const double azimuth = std::atan2(d.y(), d.x());
      const double half_width = std::asin(std::min(1.0, half_diagonal / r));
      const int bins = static_cast<int>(std::ceil(half_width / kBinRad));
      const int centre = OcclusionHorizon::bin(azimuth);
      for (int k = -bins; k <= bins; ++k)
        blind[(centre + k + OcclusionHorizon::kBins) % OcclusionHorizon::kBins] = 1;
    }
  return blind;
}

std::vector<std::pair<int, int>> OccupancyMapper::occlusionBoundary() const
{
  std::vector<std::pair<int, int>> boundary;
  for (int iy = 0; iy < height(); ++iy)
    for (int ix = 0; ix < width(); ++ix)
    {
      if (state(ix, iy) != CellState::kEmpty)
        continue;
      if (state(ix - 1, iy) == CellState::kUnseen || state(ix + 1, iy) == CellState::kUnseen ||
          state(ix, iy - 1) == CellState::kUnseen || state(ix, iy + 1) == CellState::kUnseen)
        boundary.emplace_back(ix, iy);
    }
  return boundary;
}

void OccupancyMapper::toOccupancyValues(std::vector<int8_t>* values) const
{
  values->resize(static_cast<std::size_t>(width()) * height());
  for (int iy = 0; iy < height(); ++iy)
    for (int ix = 0; ix < width(); ++ix)
    {
      const CellState s = state(ix, iy);
      (*values)[static_cast<std::size_t>(iy) * width() + ix] =
          s == CellState::kUnseen ? int8_t(-1) : (s == CellState::kEmpty ? int8_t(0) : int8_t(100));
    }
}

bool OccupancyMapper::save(const std::string& basename, std::string* error) const
{
  if (!isSafeMapBasename(basename))
  {
    setError(error, "refused map basename '" + basename + "': only [A-Za-z0-9_./-] without '..'");
    return false;
  }
  const int w = width();
  const int h = height();
  std::string pgm = "P5\n" + std::to_string(w) + " " + std::to_string(h) + "\n255\n";
  const std::size_t header = pgm.size();
  pgm.resize(header + static_cast<std::size_t>(w) * h);
  for (int row = 0; row < h; ++row)
  {
    const int iy = h - 1 - row;  // image row 0 is the top of the map
    for (int ix = 0; ix < w; ++ix)
    {
      const CellState s = state(ix, iy);
      pgm[header + static_cast<std::size_t>(row) * w + ix] =
          static_cast<char>(s == CellState::kUnseen ? kPgmUnseen : (s == CellState::kEmpty ? kPgmFree : kPgmOccupied));
    }
  }
  const std::size_t slash = basename.find_last_of('/');
  const std::string image = (slash == std::string::npos ? basename : basename.substr(slash + 1)) + ".pgm";
  std::ostringstream yaml;
  // MRPT keeps floats: round to a micrometre so 0.05 is written as 0.05, not 0.0500000007.
  const auto micro = [](double v) { return std::round(v * 1e6) / 1e6; };
  yaml.precision(12);
  yaml << "image: " << image << "\n"
       << "resolution: " << micro(resolution()) << "\n"
       << "origin: [" << micro(origin_x()) << ", " << micro(origin_y()) << ", 0.0]\n"
       << "negate: 0\n"
       << "occupied_thresh: 0.65\n"
       << "free_thresh: 0.196\n";
  // The image first, so the YAML never names a missing or stale image.
  return writeFileAtomically(basename + ".pgm", pgm, error) && writeFileAtomically(basename + ".yaml", yaml.str(), error);
}

bool OccupancyMapper::load(const std::string& yaml_path, OccupancyMapper* out, std::string* error)
{
  if (out == nullptr)
  {
    setError(error, "no output mapper");
    return false;
  }
  std::string image;
  double res = 0.0, ox = 0.0, oy = 0.0, occupied_thresh = 0.65, free_thresh = 0.196;
  int negate = 0;
  try
  {
    const YAML::Node node = YAML::LoadFile(yaml_path);
    image = node["image"].as<std::string>();
    res = node["resolution"].as<double>();
    const YAML::Node origin = node["origin"];
    if (!origin.IsSequence() || origin.size() < 2)
    {
      setError(error, yaml_path + ": origin must be [x, y, yaw]");
      return false;
    }
    ox = origin[0].as<double>();
    oy = origin[1].as<double>();
    if (origin.size() > 2 && std::abs(origin[2].as<double>()) > 1e-9)
    {
      setError(error, yaml_path + ": rotated map origins are not supported");
      return false;
    }
    if (node["negate"])
      negate = node["negate"].as<int>();
    if (node["occupied_thresh"])
      occupied_thresh = node["occupied_thresh"].as<double>();
    if (node["free_thresh"])
      free_thresh = node["free_thresh"].as<double>();
  }
  catch (const YAML::Exception& e)
  {
    setError(error, yaml_path + ": " + e.what());
    return false;
  }
  if (negate != 0)
  {
    setError(error, yaml_path + ": negate must be 0");
    return false;
  }
  OccupancyMapperConfig config = out->config_;
  config.resolution_m = res;
  if (!config.validate().empty() || !std::isfinite(ox) || !std::isfinite(oy))
  {
    setError(error, yaml_path + ": bad resolution or origin");
    return false;
  }
  if (image.empty() || image.front() != '/')
  {
    const std::size_t slash = yaml_path.find_last_of('/');
    if (slash != std::string::npos)
      image = yaml_path.substr(0, slash + 1) + image;
  }
  std::ifstream in(image, std::ios::binary);
  std::string magic, token;
  int w = 0, h = 0, maxval = 0;
  try
  {
    if (!in || !readPgmToken(in, &magic) || magic != "P5" || !readPgmToken(in, &token) || (w = std::stoi(token)) <= 0 ||
        !readPgmToken(in, &token) || (h = std::stoi(token)) <= 0 || !readPgmToken(in, &token) ||
        (maxval = std::stoi(token)) != 255)
    {
      setError(error, image + ": not an 8-bit binary PGM (P5, maxval 255)");
      return false;
    }
  }
  catch (const std::exception&)
  {
    setError(error, image + ": bad PGM header");
    return false;
  }
  in.get();  // the single whitespace after maxval
  std::vector<unsigned char> pixels(static_cast<std::size_t>(w) * h);
  if (!in.read(reinterpret_cast<char*>(pixels.data()), static_cast<std::streamsize>(pixels.size())))
  {
    setError(error, image + ": truncated PGM");
    return false;
  }

  OccupancyMapper loaded(config);
  loaded.grid_->setSize(static_cast<float>(ox), static_cast<float>(ox + w * res), static_cast<float>(oy),
                        static_cast<float>(oy + h * res), static_cast<float>(res), 0.5f);
  if (loaded.width() != w || loaded.height() != h)
  {
    setError(error, image + ": grid size mismatch after setSize");
    return false;
  }
  // MRPT rounds its origin to a multiple of the resolution; map_server origins need not be one.
  loaded.offset_x_m_ = ox - loaded.grid_->getXMin();
  loaded.offset_y_m_ = oy - loaded.grid_->getYMin();
  loaded.observed_.assign(static_cast<std::size_t>(w) * h, 0);
  for (int row = 0; row < h; ++row)
    for (int ix = 0; ix < w; ++ix)
    {
      // map_server (negate 0): occupancy = (255 - value) / 255.
      const double p = (255.0 - pixels[static_cast<std::size_t>(row) * w + ix]) / 255.0;
      const int iy = h - 1 - row;
      if (p > occupied_thresh)
        loaded.setState(ix, iy, CellState::kOccupied);
      else if (p < free_thresh)
        loaded.setState(ix, iy, CellState::kEmpty);
    }
  *out = std::move(loaded);
  return true;
}

}  // namespace trinocular_nbv
