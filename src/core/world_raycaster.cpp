#include "trinocular_nbv/core/world_raycaster.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace trinocular_nbv
{
namespace
{

constexpr double kInf = std::numeric_limits<double>::infinity();
// isVisible() ignores hits this close to either end, so that a point on a surface sees past itself [m].
constexpr double kVisibilityToleranceM = 1e-6;
// Above this many cells the grid would cost more memory than it saves time.
constexpr long kMaxGridCells = 1L << 24;

// Bearings are binned by a pseudo-angle: monotonic in the angle, in [0, 4), and free of trigonometry.
constexpr double kPseudoAngleRange = 4.0;
// Bins are widened by this much so that a ray on a bin boundary still meets the edges on either side.
constexpr double kPseudoAngleSlack = 1e-7;

double cross2(const Eigen::Vector2d& a, const Eigen::Vector2d& b)
{
  return a.x() * b.y() - a.y() * b.x();
}

double pseudoAngle(const Eigen::Vector2d& d)
{
  const double p = d.x() / (std::abs(d.x()) + std::abs(d.y()));
  return d.y() >= 0.0 ? 1.0 - p : 3.0 + p;
}

// A direction (not unit) of the given pseudo-angle.
Eigen::Vector2d pseudoAngleDirection(double q)
{
  const double p = q < 2.0 ? 1.0 - q : q - 3.0;
  const double y = 1.0 - std::abs(p);
  return Eigen::Vector2d(p, q < 2.0 ? y : -y);
}

double distanceToSegment(const Eigen::Vector2d& p, const Eigen::Vector2d& a, const Eigen::Vector2d& b)
{
  const Eigen::Vector2d ab = b - a;
  const double len2 = ab.squaredNorm();
  const double s = len2 > 0.0 ? std::clamp((p - a).dot(ab) / len2, 0.0, 1.0) : 0.0;
  return (a + s * ab - p).norm();
}

// Closed segment [a, a + ab] meets the closed box [lo, hi] (separating axes: the box's axes and the
// segment's normal).
bool segmentTouchesBox(const Eigen::Vector2d& a, const Eigen::Vector2d& ab, const Eigen::Vector2d& lo,
                       const Eigen::Vector2d& hi)
{
  const Eigen::Vector2d b = a + ab;
  if (std::max(a.x(), b.x()) < lo.x() || std::min(a.x(), b.x()) > hi.x() || std::max(a.y(), b.y()) < lo.y() ||
      std::min(a.y(), b.y()) > hi.y())
  {
    return false;
  }
  const double c0 = cross2(ab, Eigen::Vector2d(lo.x(), lo.y()) - a);
  const double c1 = cross2(ab, Eigen::Vector2d(hi.x(), lo.y()) - a);
  const double c2 = cross2(ab, Eigen::Vector2d(hi.x(), hi.y()) - a);
  const double c3 = cross2(ab, Eigen::Vector2d(lo.x(), hi.y()) - a);
  return !((c0 > 0 && c1 > 0 && c2 > 0 && c3 > 0) || (c0 < 0 && c1 < 0 && c2 < 0 && c3 < 0));
}

}  // namespace

WorldRaycaster::WorldRaycaster(const World& world, double grid_cell_m) : solids_(world.solids()), cell_m_(grid_cell_m)
{
  if (!std::isfinite(grid_cell_m) || !(grid_cell_m > 0.0))
  {
    throw std::invalid_argument("WorldRaycaster: grid_cell_m must be positive");
  }
  for (std::size_t s = 0; s < solids_.size(); ++s)
  {
    const Prism& solid = solids_[s];
    max_height_m_ = std::max(max_height_m_, solid.height_m);
    for (std::size_t i = 0; i < solid.footprint.size(); ++i)
    {
      const Eigen::Vector2d& a = solid.footprint[i];
      const Eigen::Vector2d& b = solid.footprint[(i + 1) % solid.footprint.size()];
      edges_.push_back(Edge{ a, b - a, solid.height_m, static_cast<int>(s) });
    }
  }
  if (solids_.empty())
  {
    return;
  }

  Eigen::Vector2d lo, hi;
  world.bounds(&lo, &hi);
  // Pad so that no vertex lies on the grid's outer boundary.
  const double pad = 1e-6 * std::max(1.0, (hi - lo).maxCoeff()) + 1e-9;
  grid_origin_ = lo - Eigen::Vector2d::Constant(pad);
  const Eigen::Vector2d extent = hi - lo + Eigen::Vector2d::Constant(2.0 * pad);
  const double nx = std::ceil(extent.x() / cell_m_), ny = std::ceil(extent.y() / cell_m_);
  if (nx * ny > static_cast<double>(kMaxGridCells))
  {
    throw std::invalid_argument("WorldRaycaster: grid_cell_m is too small for the world's extent");
  }
  cells_x_ = std::max(1, static_cast<int>(nx));
  cells_y_ = std::max(1, static_cast<int>(ny));
  const int cell_count = cells_x_ * cells_y_;

  // An edge is listed in every cell it touches, grown by a hair so that a ray slipping through a cell
  // corner still meets it in a neighbouring cell.
  const double slack = 1e-9 * std::max(1.0, extent.maxCoeff());
  std::vector<std::vector<int>> edges_of_cell(cell_count), solids_of_cell(cell_count);
  auto cell_range = [&](double lo_m, double hi_m, double origin_m, int count, int* first, int* last) {
    *first = std::clamp(static_cast<int>(std::floor((lo_m - slack - origin_m) / cell_m_)), 0, count - 1);
    *last = std::clamp(static_cast<int>(std::floor((hi_m + slack - origin_m) / cell_m_)), 0, count - 1);
  };
  for (std::size_t e = 0; e < edges_.size(); ++e)
  {
    const Edge& edge = edges_[e];
    const Eigen::Vector2d b = edge.a + edge.ab;
    int x0, x1, y0, y1;
    cell_range(std::min(edge.a.x(), b.x()), std::max(edge.a.x(), b.x()), grid_origin_.x(), cells_x_, &x0, &x1);
    cell_range(std::min(edge.a.y(), b.y()), std::max(edge.a.y(), b.y()), grid_origin_.y(), cells_y_, &y0, &y1);
    for (int iy = y0; iy <= y1; ++iy)
    {
      for (int ix = x0; ix <= x1; ++ix)
      {
        const Eigen::Vector2d cell_lo = grid_origin_ + cell_m_ * Eigen::Vector2d(ix, iy);
        const Eigen::Vector2d cell_hi = cell_lo + Eigen::Vector2d::Constant(cell_m_);
        if (segmentTouchesBox(edge.a, edge.ab, cell_lo - Eigen::Vector2d::Constant(slack),
                              cell_hi + Eigen::Vector2d::Constant(slack)))
        {
          std::vector<int>& list = edges_of_cell[cellIndex(ix, iy)];
          list.push_back(static_cast<int>(e));
          std::vector<int>& owners = solids_of_cell[cellIndex(ix, iy)];
          if (owners.empty() || owners.back() != edge.solid)
          {
            owners.push_back(edge.solid);
          }
        }
      }
    }
  }
  // A cell no edge of a solid touches lies wholly inside or wholly outside its footprint.
  for (std::size_t s = 0; s < solids_.size(); ++s)
  {
    Eigen::Vector2d s_lo = solids_[s].footprint.front(), s_hi = s_lo;
    for (const Eigen::Vector2d& p : solids_[s].footprint)
    {
      s_lo = s_lo.cwiseMin(p);
      s_hi = s_hi.cwiseMax(p);
    }
    int x0, x1, y0, y1;
    cell_range(s_lo.x(), s_hi.x(), grid_origin_.x(), cells_x_, &x0, &x1);
    cell_range(s_lo.y(), s_hi.y(), grid_origin_.y(), cells_y_, &y0, &y1);
    for (int iy = y0; iy <= y1; ++iy)
    {
      for (int ix = x0; ix <= x1; ++ix)
      {
        std::vector<int>& owners = solids_of_cell[cellIndex(ix, iy)];
        if (std::find(owners.begin(), owners.end(), static_cast<int>(s)) != owners.end())
        {
          continue;
        }
        const Eigen::Vector2d centre = grid_origin_ + cell_m_ * Eigen::Vector2d(ix + 0.5, iy + 0.5);
        if (pointInPolygon(solids_[s].footprint, centre))
        {
          owners.push_back(static_cast<int>(s));
        }
      }
    }
  }

  cell_edge_begin_.assign(1, 0);
  cell_solid_begin_.assign(1, 0);
  for (int c = 0; c < cell_count; ++c)
  {
    cell_edges_.insert(cell_edges_.end(), edges_of_cell[c].begin(), edges_of_cell[c].end());
    cell_edge_begin_.push_back(static_cast<int>(cell_edges_.size()));
    cell_solids_.insert(cell_solids_.end(), solids_of_cell[c].begin(), solids_of_cell[c].end());
    cell_solid_begin_.push_back(static_cast<int>(cell_solids_.size()));
  }
}

struct WorldRaycaster::Search
{
  enum class Found
  {
    kNothing,
    kFloor,
    kSide,
    kTop
  };
  Search(const Eigen::Vector3d& o, const Eigen::Vector3d& d, double t_lo, double t_hi, bool any)
    : origin(o), direction(d), o2(o.head<2>()), d2(d.head<2>()), t_min(t_lo), best_t(t_hi), t_end(t_hi), any_hit(any)
  {
  }
  // The query is answered: the nearest hit cannot change, or any hit will do and there is one.
  bool settled() const { return any_hit && found != Found::kNothing; }
  // Nothing at a larger distance than this can still matter.
  double limit() const { return std::min(best_t, t_end); }

  Eigen::Vector3d origin, direction;
  Eigen::Vector2d o2, d2;
  double t_min, best_t, t_end;
  bool any_hit;
  Found found = Found::kNothing;
  int index = -1;  // the edge of a side hit, the solid of a top hit
};

bool WorldRaycaster::beginSearch(Search* search) const
{
  const double oz = search->origin.z(), dz = search->direction.z();
  if (dz != 0.0)
  {
    const double t_floor = -oz / dz;
    if (t_floor > search->t_min && t_floor < search->best_t)
    {
      search->best_t = t_floor;
      search->found = Search::Found::kFloor;
    }
  }
  search->t_end = search->best_t;
  // Past this the ray rises above every solid and can only go on to the sky.
  if (dz > 0.0)
  {
    search->t_end = std::min(search->t_end, std::max(0.0, (max_height_m_ - oz) / dz));
  }
  return search->settled();
}

void WorldRaycaster::testTop(int solid, double t_after, Search* search) const
{
  const double t_top = (solids_[solid].height_m - search->origin.z()) / search->direction.z();
  if (t_top > t_after && t_top > search->t_min && t_top < search->best_t &&
      pointInPolygon(solids_[solid].footprint, search->o2 + t_top * search->d2))
  {
    search->best_t = t_top;
    search->index = solid;
    search->found = Search::Found::kTop;
  }
}

void WorldRaycaster::testEdge(int edge_index, Search* search) const
{
  const Edge& edge = edges_[edge_index];
  const Eigen::Vector2d& d2 = search->d2;
  const double denom = d2.x() * edge.ab.y() - d2.y() * edge.ab.x();
  if (denom == 0.0)
  {
    return;
  }
  const Eigen::Vector2d w = edge.a - search->o2;
  const double s = (w.x() * d2.y() - w.y() * d2.x()) / denom;
  if (s < 0.0 || s > 1.0)
  {
    return;
  }
  const double t = (w.x() * edge.ab.y() - w.y() * edge.ab.x()) / denom;
  if (t < 0.0 || t >= search->best_t)
  {
    return;
  }
  const double z = search->origin.z() + t * search->direction.z();
  if (z > edge.height_m)
  {
    // A top face is reached either from a start above its footprint or by crossing one of its edges
    // above its height first, so it is tested only then.
    if (search->direction.z() < 0.0)
    {
      testTop(edge.solid, t, search);
    }
    return;
  }
  if (z < 0.0 || t <= search->t_min)
  {
    return;
  }
  search->best_t = t;
  search->index = edge_index;
  search->found = Search::Found::kSide;
}

bool WorldRaycaster::finishSearch(const Search& search, RayHit* hit) const
{
  if (search.found == Search::Found::kNothing)
  {
    return false;
  }
  if (hit == nullptr)
  {
    return true;
  }
  hit->distance_m = search.best_t;
  hit->point = search.origin + search.best_t * search.direction;
  const Eigen::Vector3d facing_up(0.0, 0.0, search.direction.z() < 0.0 ? 1.0 : -1.0);
  switch (search.found)
  {
    case Search::Found::kFloor:
      hit->surface = RayHit::Surface::kFloor;
      hit->normal = facing_up;
      hit->solid_index = -1;
      break;
    case Search::Found::kTop:
      hit->surface = RayHit::Surface::kTop;
      hit->normal = facing_up;
      hit->solid_index = search.index;
      break;
    default:
    {
      const Edge& edge = edges_[search.index];
      const Eigen::Vector3d n = Eigen::Vector3d(edge.ab.y(), -edge.ab.x(), 0.0).normalized();
      hit->surface = RayHit::Surface::kSide;
      hit->normal = n.dot(search.direction) > 0.0 ? -n : n;
      hit->solid_index = edge.solid;
      break;
    }
  }
  return true;
}

bool WorldRaycaster::cast(const Eigen::Vector3d& origin, const Eigen::Vector3d& direction, double max_distance_m,
                          RayHit* hit) const
{
  return castRay(origin, direction, 0.0, std::nextafter(max_distance_m, kInf), false, hit);
}

bool WorldRaycaster::isVisible(const Eigen::Vector3d& a, const Eigen::Vector3d& b) const
{
  const double length_m = (b - a).norm();
  if (length_m <= 2.0 * kVisibilityToleranceM)
  {
    return true;
  }
  return !castRay(a, (b - a) / length_m, kVisibilityToleranceM, length_m - kVisibilityToleranceM, true, nullptr);
}

bool WorldRaycaster::castRay(const Eigen::Vector3d& origin, const Eigen::Vector3d& direction, double t_min,
                             double t_max, bool any_hit, RayHit* hit) const
{
  Search search(origin, direction, t_min, t_max, any_hit);
  if (beginSearch(&search) || cells_x_ == 0)
  {
    return finishSearch(search, hit);
  }
  const Eigen::Vector2d& o2 = search.o2;
  const Eigen::Vector2d& d2 = search.d2;

  const Eigen::Vector2d g = (o2 - grid_origin_) / cell_m_;
  if (direction.z() != 0.0 && g.x() >= 0.0 && g.y() >= 0.0 && g.x() < cells_x_ && g.y() < cells_y_)
  {
    const int c = cellIndex(static_cast<int>(g.x()), static_cast<int>(g.y()));
    for (int i = cell_solid_begin_[c]; i < cell_solid_begin_[c + 1]; ++i)
    {
      if (pointInPolygon(solids_[cell_solids_[i]].footprint, o2))
      {
        testTop(cell_solids_[i], 0.0, &search);
      }
    }
    if (search.settled())
    {
      return finishSearch(search, hit);
    }
  }
  if (d2.x() == 0.0 && d2.y() == 0.0)
  {
    return finishSearch(search, hit);
  }

  // Clip the planar ray to the grid.
  double t0 = 0.0, t1 = search.t_end;
  const double lo[2] = { grid_origin_.x(), grid_origin_.y() };
  const double hi[2] = { grid_origin_.x() + cells_x_ * cell_m_, grid_origin_.y() + cells_y_ * cell_m_ };
  for (int k = 0; k < 2; ++k)
  {
    if (d2[k] == 0.0)
    {
      if (o2[k] < lo[k] || o2[k] > hi[k])
      {
        return finishSearch(search, hit);
      }
      continue;
    }
    const double ta = (lo[k] - o2[k]) / d2[k], tb = (hi[k] - o2[k]) / d2[k];
    t0 = std::max(t0, std::min(ta, tb));
    t1 = std::min(t1, std::max(ta, tb));
  }
  if (t0 > t1)
  {
    return finishSearch(search, hit);
  }

  const Eigen::Vector2d start = (o2 + t0 * d2 - grid_origin_) / cell_m_;
  int ix = std::clamp(static_cast<int>(std::floor(start.x())), 0, cells_x_ - 1);
  int iy = std::clamp(static_cast<int>(std::floor(start.y())), 0, cells_y_ - 1);
  const int step_x = d2.x() > 0.0 ? 1 : -1, step_y = d2.y() > 0.0 ? 1 : -1;
  const double delta_x = d2.x() != 0.0 ? cell_m_ / std::abs(d2.x()) : kInf;
  const double delta_y = d2.y() != 0.0 ? cell_m_ / std::abs(d2.y()) : kInf;
  double next_x = d2.x() != 0.0 ? (grid_origin_.x() + (ix + (step_x > 0 ? 1 : 0)) * cell_m_ - o2.x()) / d2.x() : kInf;
  double next_y = d2.y() != 0.0 ? (grid_origin_.y() + (iy + (step_y > 0 ? 1 : 0)) * cell_m_ - o2.y()) / d2.y() : kInf;
  while (true)
  {
    const int c = cellIndex(ix, iy);
    for (int i = cell_edge_begin_[c]; i < cell_edge_begin_[c + 1]; ++i)
    {
      testEdge(cell_edges_[i], &search);
    }
    if (search.settled())
    {
      break;
    }
    if (std::min(next_x, next_y) >= search.limit())
    {
      break;
    }
    if (next_x < next_y)
    {
      ix += step_x;
      next_x += delta_x;
      if (ix < 0 || ix >= cells_x_)
      {
        break;
      }
    }
    else
    {
      iy += step_y;
      next_y += delta_y;
      if (iy < 0 || iy >= cells_y_)
      {
        break;
      }
    }
  }
  return finishSearch(search, hit);
}

WorldRaycaster::Fan::Fan(const WorldRaycaster& caster, const Eigen::Vector3d& origin, int bearing_bins)
  : caster_(&caster), origin_(origin), bins_(bearing_bins)
{
  if (bearing_bins < 4)
  {
    throw std::invalid_argument("WorldRaycaster::Fan: bearing_bins must be at least 4");
  }
  const Eigen::Vector2d o2 = origin.head<2>();
  for (std::size_t s = 0; s < caster.solids_.size(); ++s)
  {
    if (pointInPolygon(caster.solids_[s].footprint, o2))
    {
      inside_solids_.push_back(static_cast<int>(s));
    }
  }

  // Each edge covers the bins of the bearings between its ends as seen from the origin; an edge through
  // the origin covers all of them.
  const double bin_width = kPseudoAngleRange / bins_;
  struct Span
  {
    int first_bin, bin_count;
  };
  std::vector<Span> spans(caster.edges_.size());
  std::vector<int> counts(bins_, 0);
  for (std::size_t e = 0; e < caster.edges_.size(); ++e)
  {
    const Edge& edge = caster.edges_[e];
    const Eigen::Vector2d a = edge.a - o2, b = a + edge.ab;
    const double cross = cross2(a, b);
    Span& span = spans[e];
    if (a.isZero() || b.isZero() || (cross == 0.0 && a.dot(b) <= 0.0))
    {
      span = Span{ 0, bins_ };
    }
    else
    {
      double lo = pseudoAngle(a), hi = pseudoAngle(b);
      if (cross < 0.0)
      {
        std::swap(lo, hi);
      }
      if (hi < lo)
      {
        hi += kPseudoAngleRange;
      }
      const int first = static_cast<int>(std::floor((lo - kPseudoAngleSlack) / bin_width));
      const int last = static_cast<int>(std::floor((hi + kPseudoAngleSlack) / bin_width));
      span = Span{ first, std::min(bins_, last - first + 1) };
    }
    for (int k = 0; k < span.bin_count; ++k)
    {
      ++counts[((span.first_bin + k) % bins_ + bins_) % bins_];
    }
  }
  bin_begin_.assign(bins_ + 1, 0);
  for (int b = 0; b < bins_; ++b)
  {
    bin_begin_[b + 1] = bin_begin_[b] + counts[b];
  }
  entries_.resize(bin_begin_[bins_]);
  std::vector<int> fill(bin_begin_.begin(), bin_begin_.end() - 1);
  for (std::size_t e = 0; e < caster.edges_.size(); ++e)
  {
    const Edge& edge = caster.edges_[e];
    const Eigen::Vector2d a = edge.a - o2;
    for (int k = 0; k < spans[e].bin_count; ++k)
    {
      const int bin = ((spans[e].first_bin + k) % bins_ + bins_) % bins_;
      // Only the part of the edge inside this bin's sector can be crossed by its rays, and its distance
      // prunes far better than the whole edge's. Bins at the ends of the span, which the edge covers in
      // part, and edges through the origin keep the whole edge's distance.
      double distance = distanceToSegment(Eigen::Vector2d::Zero(), a, a + edge.ab);
      if (k > 0 && k + 1 < spans[e].bin_count && spans[e].bin_count < bins_)
      {
        const Eigen::Vector2d u0 = pseudoAngleDirection(bin * bin_width);
        const Eigen::Vector2d u1 = pseudoAngleDirection((bin + 1) * bin_width);
        const double den0 = cross2(u0, edge.ab), den1 = cross2(u1, edge.ab);
        if (den0 != 0.0 && den1 != 0.0)
        {
          const double s0 = std::clamp(-cross2(u0, a) / den0, 0.0, 1.0);
          const double s1 = std::clamp(-cross2(u1, a) / den1, 0.0, 1.0);
          distance = std::max(distance, distanceToSegment(Eigen::Vector2d::Zero(), a + std::min(s0, s1) * edge.ab,
                                                          a + std::max(s0, s1) * edge.ab));
        }
      }
      // Shrunk a hair so that rounding cannot prune an edge a ray does cross.
      entries_[fill[bin]++] = Entry{ distance * (1.0 - 1e-9) - 1e-9, static_cast<int>(e) };
    }
  }
  for (int b = 0; b < bins_; ++b)
  {
    std::sort(entries_.begin() + bin_begin_[b], entries_.begin() + bin_begin_[b + 1],
              [](const Entry& l, const Entry& r) { return l.min_distance_m < r.min_distance_m; });
  }
}

bool WorldRaycaster::Fan::cast(const Eigen::Vector3d& direction, double max_distance_m, RayHit* hit) const
{
  return castRay(direction, 0.0, std::nextafter(max_distance_m, kInf), false, hit);
}

bool WorldRaycaster::Fan::isVisible(const Eigen::Vector3d& b) const
{
  const double length_m = (b - origin_).norm();
  if (length_m <= 2.0 * kVisibilityToleranceM)
  {
    return true;
  }
  return !castRay((b - origin_) / length_m, kVisibilityToleranceM, length_m - kVisibilityToleranceM, true, nullptr);
}

bool WorldRaycaster::Fan::castRay(const Eigen::Vector3d& direction, double t_min, double t_max, bool any_hit,
                                  RayHit* hit) const
{
  Search search(origin_, direction, t_min, t_max, any_hit);
  if (caster_->beginSearch(&search))
  {
    return caster_->finishSearch(search, hit);
  }
  if (direction.z() != 0.0)
  {
    for (int solid : inside_solids_)
    {
      caster_->testTop(solid, 0.0, &search);
    }
    if (search.settled())
    {
      return caster_->finishSearch(search, hit);
    }
  }
  const Eigen::Vector2d& d2 = search.d2;
  const double planar_norm = d2.norm();
  if (planar_norm > 0.0)
  {
    const int bin = std::min(bins_ - 1, static_cast<int>(pseudoAngle(d2) * (bins_ / kPseudoAngleRange)));
    for (int i = bin_begin_[bin]; i < bin_begin_[bin + 1]; ++i)
    {
      // Entries are sorted by planar distance; planar distance is t * |d2|.
      if (entries_[i].min_distance_m >= search.limit() * planar_norm)
      {
        break;
      }
      caster_->testEdge(entries_[i].edge, &search);
      if (search.settled())
      {
        break;
      }
    }
  }
  return caster_->finishSearch(search, hit);
}

}  // namespace trinocular_nbv
