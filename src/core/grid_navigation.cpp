#include "trinocular_nbv/core/grid_navigation.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <functional>
#include <queue>
#include <sstream>
#include <stdexcept>
#include <utility>

namespace trinocular_nbv
{

namespace
{

constexpr int32_t kFar = std::numeric_limits<int32_t>::max();
constexpr int kMaxSideCells = 32767;  // keeps every squared distance of a grid within int32
constexpr double kInf = std::numeric_limits<double>::infinity();
// SearchSpace cell flags.
constexpr uint8_t kTraversable = 1;
constexpr uint8_t kStandable = 2;
// Steps to the 8 neighbours, straight ones first.
constexpr int kMoves[8][2] = { { 1, 0 }, { -1, 0 }, { 0, 1 }, { 0, -1 }, { 1, 1 }, { -1, 1 }, { 1, -1 }, { -1, -1 } };
// Map cell flags.
constexpr uint8_t kValid = 1;
constexpr uint8_t kClearOfOccupied = 2;
// A cell centre exactly at a threshold distance counts as within it, despite rounding in radius / resolution.
constexpr double kThresholdSlack = 1e-9;
// Discs wider than this use the full distance transforms: the row test costs one pass per disc column, and the
// capped column distances must stay below 128 for the byte-parallel compare [cells].
constexpr int kMaxRowTestRadiusCells = 32;
// The cell walk of segmentClear() strays from the segment by at most its corner tolerance, 1e-9 of its length (5e-5
// cells on the longest); boxes proving a segment clear are widened by this much, more than that [cells].
constexpr double kBoxSlackCells = 1e-3;
// Halvings of a segment tried before walking its cells.
constexpr int kMaxSegmentSplits = 16;

bool emptyValue(int8_t v) { return v >= 0 && v < 50; }
bool occupiedValue(int8_t v) { return v >= 50; }

void setError(std::string* error, const std::string& message)
{
  if (error)
    *error = message;
}

/// Cell of (x, y) when it lies inside the grid (false for non-finite or far-off coordinates).
bool cellInside(const PlanningGrid& grid, double x_m, double y_m, int* ix, int* iy)
{
  const double u = std::floor((x_m - grid.origin_x_m) / grid.resolution_m);
  const double v = std::floor((y_m - grid.origin_y_m) / grid.resolution_m);
  if (!(u >= 0.0 && v >= 0.0 && u < grid.width && v < grid.height))
    return false;
  *ix = static_cast<int>(u);
  *iy = static_cast<int>(v);
  return true;
}

/**
 * Exact squared Euclidean distance transform in cell units (Felzenszwalb & Huttenlocher, Theory of
 * Computing 2012): per column the distance to the nearest feature in that column, then per row the lower
 * envelope of the parabolas (x - q)^2 + g(q)^2 over the columns q that have a feature. kFar where the grid
 * has no feature at all.
 */
void squaredDistanceTransform(int width, int height, const std::vector<uint8_t>& feature, std::vector<int32_t>* d2)
{
  const std::size_t n = static_cast<std::size_t>(width) * height;
  constexpr int kNone = -1;
  std::vector<int> g(n, kNone);
  for (int x = 0; x < width; ++x)
  {
    int last = kNone;
    for (int y = 0; y < height; ++y)
    {
      const std::size_t i = static_cast<std::size_t>(y) * width + x;
      if (feature[i])
        last = y;
      if (last != kNone)
        g[i] = y - last;
    }
    last = kNone;
    for (int y = height - 1; y >= 0; --y)
    {
      const std::size_t i = static_cast<std::size_t>(y) * width + x;
      if (feature[i])
        last = y;
      if (last != kNone && (g[i] == kNone || last - y < g[i]))
        g[i] = last - y;
    }
  }

  d2->assign(n, kFar);
  std::vector<int> site(width);
  std::vector<double> boundary(width + 1);
  for (int y = 0; y < height; ++y)
  {
    const int* row = &g[static_cast<std::size_t>(y) * width];
    const auto f = [row](int q) { return static_cast<int64_t>(row[q]) * row[q]; };
    // Abscissa where the parabolas of sites p < q intersect.
    const auto meet = [&f](int p, int q)
    {
      return static_cast<double>((f(q) + static_cast<int64_t>(q) * q) - (f(p) + static_cast<int64_t>(p) * p)) /
             (2.0 * (q - p));
    };
    int k = -1;
    for (int q = 0; q < width; ++q)
    {
      if (row[q] == kNone)
        continue;
      double s = -kInf;
      while (k >= 0)
      {
        s = meet(site[k], q);
        if (s > boundary[k])
          break;
        --k;
      }
      ++k;
      site[k] = q;
      boundary[k] = k == 0 ? -kInf : s;
      boundary[k + 1] = kInf;
    }
    if (k < 0)
      continue;
    int j = 0;
    int32_t* out = &(*d2)[static_cast<std::size_t>(y) * width];
    for (int x = 0; x < width; ++x)
    {
      while (boundary[j + 1] < x)
        ++j;
      const int64_t dx = x - site[j];
      out[x] = static_cast<int32_t>(dx * dx + f(site[j]));
    }
  }
}

/// Per |dx| = 0, 1, ..., K (the largest with dx^2 <= limit_d2) the largest |dy| with dx^2 + dy^2 <= limit_d2:
/// the cell offsets whose integer squared length compares as at most limit_d2, for limit_d2 up to a few thousand.
std::vector<int> discHalfHeights(double limit_d2)
{
  std::vector<int> half;
  for (int dx = 0; static_cast<double>(dx * dx) <= limit_d2; ++dx)
  {
    int dy = 0;
    while (static_cast<double>(dx * dx + (dy + 1) * (dy + 1)) <= limit_d2)
      ++dy;
    half.push_back(dy);
  }
  return half;
}

/// A rectangle of cells, bounds included, in grid cell coordinates.
struct CellBox
{
  int x0, y0, x1, y1;

  void add(const CellBox& b)
  {
    x0 = std::min(x0, b.x0);
    y0 = std::min(y0, b.y0);
    x1 = std::max(x1, b.x1);
    y1 = std::max(y1, b.y1);
  }
};

// Byte lanes of a 64-bit word hold eight cells; every lane stays below 128 where it is compared, so no lane
// borrows from the next.
constexpr uint64_t kOnes = 0x0101010101010101ull;
constexpr uint64_t kTops = 0x8080808080808080ull;

uint64_t load8(const void* p)
{
  uint64_t v;
  std::memcpy(&v, p, sizeof v);
  return v;
}

void store8(void* p, uint64_t v) { std::memcpy(p, &v, sizeof v); }

/// 0xff in the lanes whose top bit is set, 0 in the others.
uint64_t lanes(uint64_t tops) { return ((tops & kTops) >> 7) * 0xff; }

/// Top bits of the lanes of grid values (int8 bytes) that are not empty, as !emptyValue().
uint64_t nonEmptyTops(uint64_t v) { return (((v | kTops) - kOnes * 50) | v) & kTops; }

/// Top bits of the lanes of grid values that are occupied, as occupiedValue().
uint64_t occupiedTops(uint64_t v) { return ((v | kTops) - kOnes * 50) & ~v & kTops; }

/**
 * kValid / kClearOfOccupied flags of the cells of the window [ex0, ex0 + ew) x [ey0, ey0 + eh) inside the grid,
 * row-major: exactly the comparisons of the squared distances to the nearest occupied and non-empty cells with the
 * discs clearance_half and footprint_half (discHalfHeights; footprint_half no wider than clearance_half, empty
 * when unseen cells may be overhung). Per column the distance to the nearest feature, capped at K + 1 (K the clearance disc's half width),
 * scanned down and up over bands of rows; then per row whether some column dx of a disc has a feature within its
 * half-height. Reads only the window and K + 1 cells around it, eight cells at a time. Widens *valid_box to the
 * valid cells.
 */
void validityFlags(const PlanningGrid& g, int ex0, int ey0, int ew, int eh, const std::vector<int>& clearance_half,
                   const std::vector<int>& footprint_half, uint8_t* flags, CellBox* valid_box)
{
  static_assert(kValid == 1 && kClearOfOccupied == 2, "flags are assembled from lane bits");
  const int k = static_cast<int>(clearance_half.size()) - 1;
  const uint8_t cap = static_cast<uint8_t>(k + 1);
  const int cols = ew + 2 * k;  // column c is grid column ex0 - k + c
  const int c0 = std::max(0, k - ex0), c1 = std::min(cols, g.width - ex0 + k);  // the columns inside the grid

  struct Field
  {
    bool occupied;                 // occupied cells are the features, else the non-empty ones and the outside
    const std::vector<int>* half;  // the disc
    std::vector<uint64_t> limits;  // per disc column, (0x80 | half-height) in every lane
    std::vector<uint8_t> run, above, merged;
  };
  std::array<Field, 2> fields{ { { true, &clearance_half, {}, {}, {}, {} },
                                 { false, &footprint_half, {}, {}, {}, {} } } };
  const int field_count = footprint_half.empty() ? 1 : 2;
  constexpr int kBandRows = 64;
  for (int f = 0; f < field_count; ++f)
  {
    Field& field = fields[f];
    const int kf = static_cast<int>(field.half->size()) - 1;
    for (int j = 0; j <= 2 * kf; ++j)
      field.limits.push_back(kOnes * (0x80u | static_cast<unsigned>((*field.half)[std::abs(j - kf)])));
    field.run.resize(cols);
    field.merged.resize(cols);
    field.above.resize(static_cast<std::size_t>(kBandRows) * cols);
  }

  // One row of a field's column distances: 0 at a feature, else one more than the row before, at most cap.
  const auto step = [&](Field& field, int iy)
  {
    const int8_t* row = g.values.data() + static_cast<std::size_t>(iy) * g.width + (ex0 - k + c0);
    uint8_t* run = field.run.data() + c0;
    const int count = c1 - c0;
    const uint64_t cap_tops = kOnes * (0x80u | cap), caps = kOnes * cap;
    int c = 0;
    for (; c + 8 <= count; c += 8)
    {
      const uint64_t v = load8(row + c);
      const uint64_t feature = field.occupied ? occupiedTops(v) : nonEmptyTops(v);
      const uint64_t more = load8(run + c) + kOnes;
      const uint64_t within = lanes(cap_tops - more);
      store8(run + c, ((more & within) | (caps & ~within)) & ~lanes(feature));
    }
    for (; c < count; ++c)
    {
      const bool feature = field.occupied ? occupiedValue(row[c]) : !emptyValue(row[c]);
      run[c] = feature ? 0 : std::min<uint8_t>(static_cast<uint8_t>(run[c] + 1), cap);
    }
  };
  // Rows beyond a scan's first hold no feature within reach, unless they lie outside the grid.
  const auto restart = [&](Field& field, bool from_outside)
  {
    const uint8_t outside = field.occupied ? cap : 0;
    std::fill(field.run.begin(), field.run.end(), outside);
    std::fill(field.run.begin() + c0, field.run.begin() + c1, from_outside ? outside : cap);
  };

  for (int b0 = ey0; b0 < ey0 + eh; b0 += kBandRows)
  {
    const int b1 = std::min(ey0 + eh, b0 + kBandRows);
    const int top = std::min(g.height - 1, b1 + k), bottom = std::max(0, b0 - k - 1);
    for (int f = 0; f < field_count; ++f)
    {
      Field& field = fields[f];
      restart(field, top == g.height - 1);
      for (int iy = top; iy >= b0; --iy)
      {
        step(field, iy);
        if (iy < b1)
          std::copy(field.run.begin(), field.run.end(), field.above.begin() + static_cast<std::size_t>(iy - b0) * cols);
      }
      restart(field, bottom == 0);
      for (int iy = bottom; iy < b0; ++iy)
        step(field, iy);
    }
    for (int iy = b0; iy < b1; ++iy)
    {
      for (int f = 0; f < field_count; ++f)
      {
        Field& field = fields[f];
        step(field, iy);
        const uint8_t* above = &field.above[static_cast<std::size_t>(iy - b0) * cols];
        int c = 0;
        for (; c + 8 <= cols; c += 8)
        {
          const uint64_t a = load8(&field.run[c]), b = load8(above + c);
          const uint64_t a_not_less = lanes((a | kTops) - b);
          store8(&field.merged[c], (b & a_not_less) | (a & ~a_not_less));
        }
        for (; c < cols; ++c)
          field.merged[c] = std::min(field.run[c], above[c]);
      }
      // Whether cell x of this row has a feature of the field within its disc.
      const auto near = [&](const Field& field, int x)
      {
        const int kf = static_cast<int>(field.half->size()) - 1;
        for (int dx = -kf; dx <= kf; ++dx)
          if (field.merged[x + k + dx] <= (*field.half)[std::abs(dx)])
            return true;
        return false;
      };
      const auto nearTops = [&](const Field& field, int x)
      {
        const int kf = static_cast<int>(field.half->size()) - 1;
        const uint8_t* d = &field.merged[x + k - kf];
        uint64_t hit = 0;
        for (int j = 0; j <= 2 * kf; ++j)
          hit |= field.limits[j] - load8(d + j);
        return hit & kTops;
      };
      const int8_t* values = &g.values[static_cast<std::size_t>(iy) * g.width + ex0];
      uint8_t* out = flags + static_cast<std::size_t>(iy - ey0) * ew;
      int first = ew, last = -1;
      int x = 0;
      for (; x + 8 <= ew; x += 8)
      {
        const uint64_t near_occupied = nearTops(fields[0], x);
        const uint64_t blocked = near_occupied | nonEmptyTops(load8(values + x)) |
                                 (field_count == 2 ? nearTops(fields[1], x) : 0);
        const uint64_t valid = ~blocked & kTops;
        store8(out + x, (valid >> 7) | ((~near_occupied & kTops) >> 6));
        if (valid)
        {
          first = std::min(first, x);
          last = x + 7;
        }
      }
      for (; x < ew; ++x)
      {
        const bool clear = !near(fields[0], x);
        const bool valid = clear && emptyValue(values[x]) && (field_count == 1 || !near(fields[1], x));
        out[x] = (valid ? kValid : 0) | (clear ? kClearOfOccupied : 0);
        if (valid)
        {
          first = std::min(first, x);
          last = x;
        }
      }
      if (last < 0)
        continue;
      while (!(out[first] & kValid))
        ++first;
      while (!(out[last] & kValid))
        --last;
      valid_box->add({ ex0 + first, iy, ex0 + last, iy });
    }
  }
}

/// floor() for coordinates well within int: std::floor is a library call without SSE 4.1.
int floorToInt(double x)
{
  const int i = static_cast<int>(x);
  return i - (x < i);
}

/// The cells within kBoxSlackCells of the point (u, v) [cells, grid frame].
CellBox cellsAround(double u, double v)
{
  return { floorToInt(u - kBoxSlackCells), floorToInt(v - kBoxSlackCells), floorToInt(u + kBoxSlackCells),
           floorToInt(v + kBoxSlackCells) };
}

/// Counts of non-traversable cells over a search window, to prove boxes of cells traversable in O(1).
struct BlockedCells
{
  const uint16_t* sum;  // summed-area table modulo 2^16, (width + 1) x (height + 1)
  int x0, y0, width, height;

  /// True when every cell of the box (grid cell coordinates) is traversable; cells off the window are not. Boxes of
  /// 2^16 cells or more could count a multiple of 2^16 as none: false for them.
  bool clear(const CellBox& box) const
  {
    const int bx0 = box.x0 - x0, by0 = box.y0 - y0, bx1 = box.x1 - x0 + 1, by1 = box.y1 - y0 + 1;
    if (bx0 < 0 || by0 < 0 || bx1 > width || by1 > height ||
        static_cast<int64_t>(bx1 - bx0) * (by1 - by0) >= (int64_t{ 1 } << 16))
      return false;
    const std::size_t stride = static_cast<std::size_t>(width) + 1;
    return static_cast<uint16_t>(sum[by1 * stride + bx1] - sum[by0 * stride + bx1] - sum[by1 * stride + bx0] +
                                 sum[by0 * stride + bx0]) == 0;
  }
};

/// True when the cells around the segment from (ua, va) to (ub, vb) are traversable: its box of cells (of the boxes
/// a and b around its ends), or the boxes of its halves, recursively [cells, grid frame]. The cells a segment
/// touches lie in its box, so this proves the segment clear; false proves nothing.
bool provenClear(const BlockedCells& blocked, double ua, double va, const CellBox& a, double ub, double vb,
                 const CellBox& b, int splits)
{
  CellBox box = a;
  box.add(b);
  if (blocked.clear(box))
    return true;
  if (splits == 0 || (box.x1 - box.x0 <= 1 && box.y1 - box.y0 <= 1))
    return false;
  const double um = 0.5 * (ua + ub), vm = 0.5 * (va + vb);
  const CellBox m = cellsAround(um, vm);
  return provenClear(blocked, ua, va, a, um, vm, m, splits - 1) &&
         provenClear(blocked, um, vm, m, ub, vb, b, splits - 1);
}

}  // namespace

std::string GridNavigatorConfig::validate() const
{
  if (!(std::isfinite(robot_radius_m) && robot_radius_m > 0.0 && robot_radius_m <= 10.0))
    return "robot_radius_m must be in (0, 10] m";
  if (!(std::isfinite(clearance_m) && clearance_m >= 0.0 && clearance_m <= 10.0))
    return "clearance_m must be in [0, 10] m";
  if (!(std::isfinite(view_clearance_m) && view_clearance_m >= 0.0 && view_clearance_m <= 10.0))
    return "view_clearance_m must be in [0, 10] m";
  if (!(std::isfinite(max_shift_m) && max_shift_m >= 0.0))
    return "max_shift_m must be finite and non-negative";
  if (!(std::isfinite(shift_step_m) && shift_step_m >= 1e-3))
    return "shift_step_m must be at least 0.001 m";
  // Bounds the ring search to about pi * 1000^2 positions per candidate.
  if (max_shift_m > 1000.0 * shift_step_m)
    return "max_shift_m must be at most 1000 * shift_step_m";
  // Beyond that, escape cells would let the robot cross unseen space it never stood on.
  if (!(std::isfinite(start_escape_radius_m) && start_escape_radius_m >= 0.0 &&
        start_escape_radius_m <= 2.0 * robot_radius_m))
    return "start_escape_radius_m must be in [0, 2 * robot_radius_m]";
  return "";
}

GridNavigator::GridNavigator(const GridNavigatorConfig& config)
  : config_(config), fields_(std::make_shared<DistanceFields>())
{
  const std::string error = config_.validate();
  if (!error.empty())
    throw std::invalid_argument("grid navigator: " + error);
}

void GridNavigator::setMap(const PlanningGrid& grid)
{
  if (grid.width < 0 || grid.height < 0 || grid.width > kMaxSideCells || grid.height > kMaxSideCells)
    throw std::invalid_argument("grid navigator: grid sides must be in [0, 32767] cells");
  if (grid.values.size() != static_cast<std::size_t>(grid.width) * grid.height)
    throw std::invalid_argument("grid navigator: grid values must hold width * height cells");
  if (!(std::isfinite(grid.resolution_m) && grid.resolution_m > 0.0) || !std::isfinite(grid.origin_x_m) ||
      !std::isfinite(grid.origin_y_m))
    throw std::invalid_argument("grid navigator: grid resolution must be positive, origin finite");
  grid_ = grid;
  fields_ = std::make_shared<DistanceFields>();
  has_robot_ = false;
  robot_space_.window = CellWindow();
  robot_space_.start = -1;
  robot_cost_m_.clear();
  const int w = grid_.width;
  const int h = grid_.height;

  const double r = config_.robot_radius_m / grid_.resolution_m;
  const double rc = (config_.robot_radius_m + config_.clearance_m) / grid_.resolution_m;
  const double footprint_d2 = r * r * (1.0 + kThresholdSlack);
  const double clearance_d2 = rc * rc * (1.0 + kThresholdSlack);
  const int beyond_row_test = kMaxRowTestRadiusCells + 1;
  const bool row_test = clearance_d2 < beyond_row_test * beyond_row_test;
  clearance_half_heights_ = row_test ? discHalfHeights(clearance_d2) : std::vector<int>();

  // A valid cell is known-empty, so only their bounding box can hold one.
  CellBox empty_box = { w, h, -1, -1 };
  for (int iy = 0; iy < h; ++iy)
  {
    const int8_t* row = &grid_.values[static_cast<std::size_t>(iy) * w];
    int first = 0;
    while (first < w && !emptyValue(row[first]))
      ++first;
    if (first == w)
      continue;
    int last = w - 1;
    while (!emptyValue(row[last]))
      --last;
    empty_box.add({ first, iy, last, iy });
  }
  flag_window_ = CellWindow();
  valid_box_ = CellWindow();
  flags_.clear();
  if (empty_box.x1 < 0)
    return;
  flag_window_ = { empty_box.x0, empty_box.y0, empty_box.x1 - empty_box.x0 + 1, empty_box.y1 - empty_box.y0 + 1 };
  const CellWindow& e = flag_window_;
  flags_.assign(static_cast<std::size_t>(e.width) * e.height, 0);

  CellBox valid_box = { w, h, -1, -1 };
  if (row_test)
  {
    validityFlags(grid_, e.x0, e.y0, e.width, e.height, clearance_half_heights_,
                  config_.unseen_is_obstacle ? discHalfHeights(footprint_d2) : std::vector<int>(), flags_.data(),
                  &valid_box);
  }
  else
  {
    const DistanceFields& fields = distanceFields();
    for (int iy = e.y0; iy < e.y0 + e.height; ++iy)
      for (int ix = e.x0; ix < e.x0 + e.width; ++ix)
      {
        const std::size_t i = grid_.index(ix, iy);
        const bool clear = fields.d2_occupied[i] > clearance_d2;
        const bool valid = emptyValue(grid_.values[i]) && clear &&
                           (!config_.unseen_is_obstacle || fields.d2_non_empty[i] > footprint_d2);
        flags_[e.index(ix, iy)] = (valid ? kValid : 0) | (clear ? kClearOfOccupied : 0);
        if (valid)
          valid_box.add({ ix, iy, ix, iy });
      }
  }
  if (valid_box.x1 >= 0)
    valid_box_ = { valid_box.x0, valid_box.y0, valid_box.x1 - valid_box.x0 + 1, valid_box.y1 - valid_box.y0 + 1 };

  view_clearance_ = config_.view_clearance_m > config_.robot_radius_m + config_.clearance_m;
  column_window_ = CellWindow();
  non_empty_below_.clear();
  if (!view_clearance_ || valid_box.x1 < 0)
    return;
  const double rp = config_.view_clearance_m / grid_.resolution_m;
  view_clearance_half_heights_ = discHalfHeights(rp * rp * (1.0 + kThresholdSlack));
  // Only valid cells are asked about: the column counts over their box and the disc around it.
  const int k = static_cast<int>(view_clearance_half_heights_.size()) - 1;
  const int x0 = std::max(0, valid_box_.x0 - k), y0 = std::max(0, valid_box_.y0 - k);
  column_window_ = { x0, y0, std::min(w, valid_box_.x0 + valid_box_.width + k) - x0,
                     std::min(h, valid_box_.y0 + valid_box_.height + k) - y0 };
  const CellWindow& cw = column_window_;
  non_empty_below_.assign(static_cast<std::size_t>(cw.width) * (cw.height + 1), 0);
  for (int iy = cw.y0; iy < cw.y0 + cw.height; ++iy)
  {
    const int8_t* row = &grid_.values[grid_.index(cw.x0, iy)];
    const uint16_t* below = &non_empty_below_[static_cast<std::size_t>(iy - cw.y0) * cw.width];
    uint16_t* above = &non_empty_below_[static_cast<std::size_t>(iy - cw.y0 + 1) * cw.width];
    for (int x = 0; x < cw.width; ++x)
      above[x] = static_cast<uint16_t>(below[x] + (emptyValue(row[x]) ? 0 : 1));
  }
}

const GridNavigator::DistanceFields& GridNavigator::distanceFields() const
{
  std::call_once(fields_->computed,
                 [this]
                 {
                   const int w = grid_.width;
                   const int h = grid_.height;
                   const std::size_t n = grid_.values.size();
                   std::vector<uint8_t> non_empty(n), occupied(n);
                   for (std::size_t i = 0; i < n; ++i)
                   {
                     non_empty[i] = !emptyValue(grid_.values[i]);
                     occupied[i] = occupiedValue(grid_.values[i]);
                   }
                   squaredDistanceTransform(w, h, non_empty, &fields_->d2_non_empty);
                   squaredDistanceTransform(w, h, occupied, &fields_->d2_occupied);
                   // The nearest cell outside the grid lies straight across the nearest border.
                   for (int iy = 0; iy < h; ++iy)
                     for (int ix = 0; ix < w; ++ix)
                     {
                       const int32_t b = std::min(std::min(ix + 1, w - ix), std::min(iy + 1, h - iy));
                       int32_t& d2 = fields_->d2_non_empty[grid_.index(ix, iy)];
                       d2 = std::min(d2, b * b);
                     }
                 });
  return *fields_;
}

bool GridNavigator::clearOfOccupied(int ix, int iy) const
{
  if (flag_window_.contains(ix, iy))
    return flags_[flag_window_.index(ix, iy)] & kClearOfOccupied;
  if (clearance_half_heights_.empty())
  {
    const double rc = (config_.robot_radius_m + config_.clearance_m) / grid_.resolution_m;
    return distanceFields().d2_occupied[grid_.index(ix, iy)] > rc * rc * (1.0 + kThresholdSlack);
  }
  const int k = static_cast<int>(clearance_half_heights_.size()) - 1;
  for (int dx = -k; dx <= k; ++dx)
  {
    const int half = clearance_half_heights_[std::abs(dx)];
    for (int dy = -half; dy <= half; ++dy)
      if (grid_.occupied(ix + dx, iy + dy))
        return false;
  }
  return true;
}

bool GridNavigator::preferredClear(int ix, int iy) const
{
  if (!view_clearance_)
    return true;
  // Only valid cells can have the clearance (it is wider than the validity's); the counts cover only their box.
  if (!validCell(ix, iy))
    return false;
  // Per column of the disc, no non-empty cell in its run of rows; the outside of the grid counts as non-empty.
  const int k = static_cast<int>(view_clearance_half_heights_.size()) - 1;
  const CellWindow& cw = column_window_;
  for (int dx = -k; dx <= k; ++dx)
  {
    const int x = ix + dx;
    const int half = view_clearance_half_heights_[std::abs(dx)];
    if (x < 0 || x >= grid_.width || iy - half < 0 || iy + half >= grid_.height)
      return false;
    const std::size_t column = static_cast<std::size_t>(x - cw.x0);
    if (non_empty_below_[static_cast<std::size_t>(iy + half + 1 - cw.y0) * cw.width + column] !=
        non_empty_below_[static_cast<std::size_t>(iy - half - cw.y0) * cw.width + column])
      return false;
  }
  return true;
}

bool GridNavigator::validCell(int ix, int iy) const
{
  return flag_window_.contains(ix, iy) && (flags_[flag_window_.index(ix, iy)] & kValid);
}

bool GridNavigator::validAt(double x_m, double y_m) const
{
  int ix = 0, iy = 0;
  return cellInside(grid_, x_m, y_m, &ix, &iy) && validCell(ix, iy);
}

double GridNavigator::distanceToNonEmptyM(int ix, int iy) const
{
  if (!grid_.inside(ix, iy))
    throw std::out_of_range("grid navigator: cell outside the grid");
  return std::sqrt(static_cast<double>(distanceFields().d2_non_empty[grid_.index(ix, iy)])) * grid_.resolution_m;
}

double GridNavigator::distanceToOccupiedM(int ix, int iy) const
{
  if (!grid_.inside(ix, iy))
    throw std::out_of_range("grid navigator: cell outside the grid");
  const int32_t d2 = distanceFields().d2_occupied[grid_.index(ix, iy)];
  return d2 == kFar ? kInf : std::sqrt(static_cast<double>(d2)) * grid_.resolution_m;
}

double GridNavigator::gridPathLengthM(int ix, int iy) const
{
  if (!has_robot_ || robot_cost_m_.empty() || !robot_space_.window.contains(ix, iy))
    return kInf;
  return robot_cost_m_[robot_space_.window.index(ix, iy)];
}

GridNavigator::StartZone GridNavigator::makeStartZone(const Eigen::Vector2d& position_m) const
{
  StartZone zone;
  zone.position_m = position_m;
  if (!cellInside(grid_, position_m.x(), position_m.y(), &zone.ix, &zone.iy) || validCell(zone.ix, zone.iy))
    return zone;

  const double res = grid_.resolution_m;
  const double r = config_.robot_radius_m;
  const double footprint_m2 = r * r * (1.0 + kThresholdSlack);
  const double escape_m2 = config_.start_escape_radius_m * config_.start_escape_radius_m * (1.0 + kThresholdSlack);
  const auto near_start = [&](int ix, int iy, double limit_m2)
  { return (Eigen::Vector2d(grid_.centreX(ix), grid_.centreY(iy)) - position_m).squaredNorm() <= limit_m2; };
  // Empty, or unseen under the robot: the start footprint only ever turns unseen cells empty.
  const auto free_for_start = [&](int ix, int iy)
  { return grid_.empty(ix, iy) || (!grid_.occupied(ix, iy) && near_start(ix, iy, footprint_m2)); };

  // Cells within the footprint of a start-footprint cell, and the escape cells, lie within this window.
  const int half = static_cast<int>(std::ceil(std::max(2.0 * r, config_.start_escape_radius_m) / res)) + 1;
  const int foot = static_cast<int>(std::ceil(r / res));
  const double foot_cells2 = (r / res) * (r / res) * (1.0 + kThresholdSlack);
  zone.x0 = zone.ix - half;
  zone.y0 = zone.iy - half;
  zone.size = 2 * half + 1;
  zone.cells.assign(static_cast<std::size_t>(zone.size) * zone.size, 0);
  for (int wy = 0; wy < zone.size; ++wy)
    for (int wx = 0; wx < zone.size; ++wx)
    {
      const int ix = zone.x0 + wx;
      const int iy = zone.y0 + wy;
      if (!grid_.inside(ix, iy))
        continue;
      uint8_t flags = 0;
      if ((ix == zone.ix && iy == zone.iy) || (!grid_.occupied(ix, iy) && near_start(ix, iy, escape_m2)))
        flags |= kTraversable;
      // Only cells within two radii of the start have a footprint that reaches the start footprint.
      if (!validCell(ix, iy) && free_for_start(ix, iy) && near_start(ix, iy, 4.0 * footprint_m2) &&
          clearOfOccupied(ix, iy))
      {
        bool standable = true;
        if (config_.unseen_is_obstacle)
          for (int dy = -foot; dy <= foot && standable; ++dy)
            for (int dx = -foot; dx <= foot && standable; ++dx)
              if (dx * dx + dy * dy <= foot_cells2 && !free_for_start(ix + dx, iy + dy))
                standable = false;
        if (standable)
          flags |= kTraversable | kStandable;
      }
      zone.cells[static_cast<std::size_t>(wy) * zone.size + wx] = flags;
    }
  return zone;
}

void GridNavigator::makeSearchSpace(const Eigen::Vector2d& start_m, SearchSpace* space) const
{
  space->zone = makeStartZone(start_m);
  const StartZone& zone = space->zone;
  // The bounding box of the traversable cells: the valid ones and the start zone's, inside the grid.
  CellBox box = { grid_.width, grid_.height, -1, -1 };
  if (valid_box_.width > 0)
    box.add({ valid_box_.x0, valid_box_.y0, valid_box_.x0 + valid_box_.width - 1,
              valid_box_.y0 + valid_box_.height - 1 });
  if (zone.size > 0)
    box.add({ std::max(0, zone.x0), std::max(0, zone.y0), std::min(grid_.width, zone.x0 + zone.size) - 1,
              std::min(grid_.height, zone.y0 + zone.size) - 1 });
  space->start = -1;
  if (box.x1 < 0)
  {
    space->window = CellWindow();
    space->cells.clear();
    space->blocked_sum.clear();
    return;
  }
  CellWindow& win = space->window;
  win = { box.x0 - 1, box.y0 - 1, box.x1 - box.x0 + 3, box.y1 - box.y0 + 3 };
  space->cells.assign(static_cast<std::size_t>(win.width) * win.height, 0);
  for (int iy = valid_box_.y0; iy < valid_box_.y0 + valid_box_.height; ++iy)
  {
    const uint8_t* from = &flags_[flag_window_.index(valid_box_.x0, iy)];
    uint8_t* to = &space->cells[win.index(valid_box_.x0, iy)];
    for (int k = 0; k < valid_box_.width; ++k)
      to[k] = (from[k] & kValid) ? (kTraversable | kStandable) : 0;
  }
  for (int wy = 0; wy < zone.size; ++wy)
    for (int wx = 0; wx < zone.size; ++wx)
    {
      const uint8_t flags = zone.cells[static_cast<std::size_t>(wy) * zone.size + wx];
      if (flags)
        space->cells[win.index(zone.x0 + wx, zone.y0 + wy)] |= flags;
    }
  int sx = 0, sy = 0;
  if (cellInside(grid_, start_m.x(), start_m.y(), &sx, &sy))
    space->start = static_cast<int32_t>(win.index(sx, sy));

  const std::size_t stride = static_cast<std::size_t>(win.width) + 1;
  space->blocked_sum.assign(stride * (win.height + 1), 0);
  for (int y = 0; y < win.height; ++y)
  {
    const uint8_t* row = &space->cells[static_cast<std::size_t>(y) * win.width];
    const uint16_t* below = &space->blocked_sum[y * stride];
    uint16_t* sum = &space->blocked_sum[(y + 1) * stride];
    uint16_t run = 0;
    for (int x = 0; x < win.width; ++x)
    {
      run = static_cast<uint16_t>(run + !(row[x] & kTraversable));
      sum[x + 1] = static_cast<uint16_t>(below[x + 1] + run);
    }
  }
}

bool GridNavigator::standable(int ix, int iy, const SearchSpace& space) const
{
  return space.window.contains(ix, iy) && (space.cells[space.window.index(ix, iy)] & kStandable);
}

void GridNavigator::dijkstra(double resolution_m, const SearchSpace& space, std::vector<double>* cost_m)
{
  const int w = space.window.width;
  const std::size_t n = space.cells.size();
  cost_m->resize(n);
  double* const cost = cost_m->data();
  // The search reads lengths alone, one cache line fewer per row: NaN marks a cell that is not traversable and a
  // settled cell holds its length negated (-0 at the start), so c < cost[j] holds only for a cell still open.
  const double initial[2] = { std::numeric_limits<double>::quiet_NaN(), kInf };
  for (std::size_t k = 0; k < n; ++k)
    cost[k] = initial[space.cells[k] & kTraversable];
  if (space.start >= 0)
  {
    const double diagonal = std::sqrt(2.0) * resolution_m;
    // Dial's buckets of width resolution_m / 2: a step (at least twice that) never lands in the bucket being
    // settled, so any order within it is exact, and none reaches more than 4 buckets ahead. Every cell ends at
    // the least sum of steps, added from the start, over all paths: the length a priority queue gives.
    const double buckets_per_m = 2.0 / resolution_m;
    constexpr unsigned kBuckets = 8;
    struct Bucket
    {
      std::vector<int32_t> cells;  // [0, size) queued; beyond, room for one cell's steps
      std::size_t size = 0;
    };
    std::array<Bucket, kBuckets> buckets;
    const auto bucketOf = [&](double c) -> Bucket&
    {
      Bucket& bucket = buckets[static_cast<int64_t>(c * buckets_per_m) & (kBuckets - 1)];
      if (bucket.cells.size() < bucket.size + 4)
        bucket.cells.resize(2 * bucket.size + 64);
      return bucket;
    };
    cost[space.start] = 0.0;  // the start is traversable, off the window's border like every traversable cell
    Bucket& first = bucketOf(0.0);
    first.cells[first.size++] = space.start;
    unsigned idle = 0;  // buckets in a row found empty
    for (uint64_t b = 0; idle < kBuckets; ++b)
    {
      Bucket& bucket = buckets[b % kBuckets];
      const std::size_t count = bucket.size;
      idle = count == 0 ? idle + 1 : 0;
      const int32_t* const entries = bucket.cells.data();  // steps land in other buckets: this one stays put
      for (std::size_t k = 0; k < count; ++k)
      {
        const int32_t i = entries[k];
        const double ci = cost[i];
        if (std::signbit(ci))
          continue;
        cost[i] = -ci;
        // Branch-free: whether a step improves a cell is as good as random. A diagonal step needs both cells
        // beside it traversable; when it may not be taken, its length is infinite.
        int32_t* out = nullptr;
        const auto step = [&](int32_t j, double c)
        {
          const double cj = cost[j];
          cost[j] = std::min(cj, c);
          *out = j;
          out += c < cj;
          return cj;
        };
        const double straight_c = ci + resolution_m;
        Bucket& straight_to = bucketOf(straight_c);
        out = straight_to.cells.data() + straight_to.size;
        const bool east = !std::isnan(step(i + 1, straight_c)), west = !std::isnan(step(i - 1, straight_c));
        const bool north = !std::isnan(step(i + w, straight_c)), south = !std::isnan(step(i - w, straight_c));
        straight_to.size = static_cast<std::size_t>(out - straight_to.cells.data());
        const double diagonal_c[2] = { kInf, ci + diagonal };
        Bucket& diagonal_to = bucketOf(diagonal_c[1]);
        out = diagonal_to.cells.data() + diagonal_to.size;
        step(i + 1 + w, diagonal_c[east && north]);
        step(i - 1 + w, diagonal_c[west && north]);
        step(i + 1 - w, diagonal_c[east && south]);
        step(i - 1 - w, diagonal_c[west && south]);
        diagonal_to.size = static_cast<std::size_t>(out - diagonal_to.cells.data());
      }
      bucket.size = 0;
    }
  }
  for (std::size_t k = 0; k < n; ++k)
    cost[k] = std::min(kInf, std::abs(cost[k]));  // NaN to infinity
}

void GridNavigator::aStar(double resolution_m, const SearchSpace& space, int32_t goal, std::vector<double>* cost_m,
                          std::vector<int32_t>* parent)
{
  const int w = space.window.width;
  const std::size_t n = space.cells.size();
  cost_m->assign(n, kInf);
  parent->assign(n, -1);
  const uint8_t* cells = space.cells.data();
  const double res = resolution_m;
  const double diagonal = std::sqrt(2.0) * res;
  const int gx = goal % w, gy = goal / w;
  // Octile distance: admissible and consistent for these step costs, so A* stays optimal.
  const auto heuristic = [&](int ix, int iy)
  {
    const int ax = std::abs(ix - gx), ay = std::abs(iy - gy);
    return res * std::abs(ax - ay) + diagonal * std::min(ax, ay);
  };

  // Window indices order cells as grid indices do: ties break by grid index.
  using Entry = std::pair<double, int32_t>;
  std::priority_queue<Entry, std::vector<Entry>, std::greater<Entry>> open;
  std::vector<uint8_t> closed(n, 0);
  const int32_t start = space.start;
  (*cost_m)[start] = 0.0;
  open.emplace(heuristic(start % w, start / w), start);
  while (!open.empty())
  {
    const int32_t i = open.top().second;
    open.pop();
    if (closed[i])
      continue;
    closed[i] = 1;
    if (i == goal)
      return;
    const int ix = i % w, iy = i / w;
    for (int dy = -1; dy <= 1; ++dy)
      for (int dx = -1; dx <= 1; ++dx)
      {
        if (dx == 0 && dy == 0)
          continue;
        const int32_t j = i + dy * w + dx;
        if (!(cells[j] & kTraversable))
          continue;
        const bool diagonal_step = dx != 0 && dy != 0;
        if (diagonal_step && (!(cells[i + dx] & kTraversable) || !(cells[i + dy * w] & kTraversable)))
          continue;
        const double c = (*cost_m)[i] + (diagonal_step ? diagonal : res);
        if (c < (*cost_m)[j])
        {
          (*cost_m)[j] = c;
          (*parent)[j] = i;
          open.emplace(c + heuristic(ix + dx, iy + dy), j);
        }
      }
  }
}

int32_t GridNavigator::robotParent(int32_t i) const
{
  // The Dijkstra pass keeps no parents: a priority queue settles cells by (length, index), so the first to relax
  // cell i to its length, its parent, is the legal neighbour reaching it exactly with the least (length, index).
  if (i == robot_space_.start)
    return -1;
  const int w = robot_space_.window.width;
  const uint8_t* cells = robot_space_.cells.data();
  const double* cost = robot_cost_m_.data();
  const double diagonal = std::sqrt(2.0) * grid_.resolution_m;
  int32_t best = -1;
  for (unsigned m = 0; m < 8; ++m)
  {
    const int dx = kMoves[m][0], dy = kMoves[m][1];
    const int32_t p = i - dx - dy * w;
    const bool diagonal_step = m >= 4;
    if (!std::isfinite(cost[p]) ||
        (diagonal_step && (!(cells[p + dx] & kTraversable) || !(cells[p + dy * w] & kTraversable))) ||
        cost[p] + (diagonal_step ? diagonal : grid_.resolution_m) != cost[i])
      continue;
    if (best < 0 || cost[p] < cost[best] || (cost[p] == cost[best] && p < best))
      best = p;
  }
  return best;
}

bool GridNavigator::segmentClear(const Eigen::Vector2d& a_m, const Eigen::Vector2d& b_m, const SearchSpace& space) const
{
  const CellWindow& win = space.window;
  const auto traversable = [&](int ix, int iy)
  { return win.contains(ix, iy) && (space.cells[win.index(ix, iy)] & kTraversable); };
  // Grid traversal (Amanatides & Woo) in cell units, taking both side cells where it passes a corner.
  const double res = grid_.resolution_m;
  const double ax = (a_m.x() - grid_.origin_x_m) / res, ay = (a_m.y() - grid_.origin_y_m) / res;
  const double bx = (b_m.x() - grid_.origin_x_m) / res, by = (b_m.y() - grid_.origin_y_m) / res;
  int ix = static_cast<int>(std::floor(ax)), iy = static_cast<int>(std::floor(ay));
  const int jx = static_cast<int>(std::floor(bx)), jy = static_cast<int>(std::floor(by));
  if (!traversable(ix, iy))
    return false;
  const double dx = bx - ax, dy = by - ay;
  const int sx = dx > 0.0 ? 1 : -1, sy = dy > 0.0 ? 1 : -1;
  const double step_tx = dx != 0.0 ? 1.0 / std::abs(dx) : kInf;
  const double step_ty = dy != 0.0 ? 1.0 / std::abs(dy) : kInf;
  double tx = dx > 0.0 ? (ix + 1 - ax) * step_tx : dx < 0.0 ? (ax - ix) * step_tx : kInf;
  double ty = dy > 0.0 ? (iy + 1 - ay) * step_ty : dy < 0.0 ? (ay - iy) * step_ty : kInf;
  // Each move changes one coordinate by one (a corner move both), so this bounds the loop despite rounding.
  int moves = std::abs(jx - ix) + std::abs(jy - iy);
  while ((ix != jx || iy != jy) && moves > 0)
  {
    if (std::abs(tx - ty) < 1e-9)
    {
      if (!traversable(ix + sx, iy) || !traversable(ix, iy + sy))
        return false;
      ix += sx;
      iy += sy;
      tx += step_tx;
      ty += step_ty;
      moves -= 2;
    }
    else if (tx < ty)
    {
      ix += sx;
      tx += step_tx;
      --moves;
    }
    else
    {
      iy += sy;
      ty += step_ty;
      --moves;
    }
    if (!traversable(ix, iy))
      return false;
  }
  return true;
}

bool GridNavigator::segmentClearFast(const Eigen::Vector2d& a_m, const Eigen::Vector2d& b_m,
                                     const SearchSpace& space) const
{
  const CellWindow& win = space.window;
  const BlockedCells blocked{ space.blocked_sum.data(), win.x0, win.y0, win.width, win.height };
  const double res = grid_.resolution_m;
  const double ua = (a_m.x() - grid_.origin_x_m) / res, va = (a_m.y() - grid_.origin_y_m) / res;
  const double ub = (b_m.x() - grid_.origin_x_m) / res, vb = (b_m.y() - grid_.origin_y_m) / res;
  return provenClear(blocked, ua, va, cellsAround(ua, va), ub, vb, cellsAround(ub, vb), kMaxSegmentSplits) ||
         segmentClear(a_m, b_m, space);
}

double GridNavigator::tracePath(const SearchSpace& space, const std::vector<int32_t>& cells,
                                const Eigen::Vector2d& goal_m, std::vector<Eigen::Vector2d>* waypoints_m) const
{
  const CellWindow& win = space.window;
  std::vector<Eigen::Vector2d> points;
  points.reserve(cells.size() + 2);
  points.push_back(space.zone.position_m);
  for (auto i = cells.rbegin(); i != cells.rend(); ++i)
    points.emplace_back(grid_.centreX(win.x0 + *i % win.width), grid_.centreY(win.y0 + *i / win.width));
  points.push_back(goal_m);

  // Greedy string pulling: consecutive points are always in line of sight (8-neighbour cells, no corner
  // cutting), so each point is kept only when the segment from the last kept one to its successor is not.
  waypoints_m->clear();
  waypoints_m->push_back(points.front());
  for (std::size_t k = 1; k + 1 < points.size(); ++k)
    if (!segmentClearFast(waypoints_m->back(), points[k + 1], space))
      waypoints_m->push_back(points[k]);
  waypoints_m->push_back(points.back());

  double length_m = 0.0;
  for (std::size_t k = 1; k < waypoints_m->size(); ++k)
    length_m += ((*waypoints_m)[k] - (*waypoints_m)[k - 1]).norm();
  return length_m;
}

bool GridNavigator::setRobot(const Eigen::Vector2d& position_m)
{
  has_robot_ = true;
  makeSearchSpace(position_m, &robot_space_);
  // The memory of the last pose's paths is reused unless a copy shares it.
  if (!robot_paths_ || robot_paths_.use_count() > 1)
    robot_paths_ = std::make_shared<PathMemo>();
  robot_paths_->known.clear();
  if (robot_space_.start < 0)
  {
    robot_cost_m_.clear();
    return false;
  }
  dijkstra(grid_.resolution_m, robot_space_, &robot_cost_m_);
  // Left uninitialised: only the cells marked known are ever read, so only their pages are touched.
  const std::size_t n = robot_space_.cells.size();
  robot_paths_->known.assign((n + 63) / 64, 0);
  if (robot_paths_->anchor_size < n)
  {
    robot_paths_->anchor.reset(new int32_t[n]);
    robot_paths_->anchor_size = n;
  }
  return true;
}

double GridNavigator::robotPathLength(int32_t goal, const Eigen::Vector2d& goal_m) const
{
  const CellWindow& win = robot_space_.window;
  const int32_t start = robot_space_.start;
  const Eigen::Vector2d& start_m = robot_space_.zone.position_m;
  const auto centre = [&](int32_t i)
  { return Eigen::Vector2d(grid_.centreX(win.x0 + i % win.width), grid_.centreY(win.y0 + i / win.width)); };
  // Sums as tracePath() does, from the start, so the lengths are the same to the last bit.
  const int32_t last = robotParent(goal);
  if (last < 0 || last == start)
    return (goal_m - start_m).norm();

  PathMemo& memo = *robot_paths_;
  const std::lock_guard<std::mutex> lock(memo.mutex);
  const auto known = [&](int32_t i) { return (memo.known[i / 64] >> (i % 64)) & 1; };
  const auto point_m = [&](int32_t i) { return i < 0 ? start_m : centre(i); };
  // Back from the goal's parent to the first cell with a known state, then forwards: tracePath()'s loop, from
  // the point before each cell to the cell.
  std::vector<std::pair<int32_t, int32_t>> todo;  // (cell, its parent)
  for (int32_t c = last; !known(c);)
  {
    const int32_t p = robotParent(c);
    todo.emplace_back(c, p);
    if (p == start)
      break;
    c = p;
  }
  // A box of traversable cells around a kept point and the cells tried from it since proves those segments clear
  // at once.
  const BlockedCells blocked{ robot_space_.blocked_sum.data(), win.x0, win.y0, win.width, win.height };
  const double res = grid_.resolution_m;
  const auto around = [&](const Eigen::Vector2d& p)
  { return cellsAround((p.x() - grid_.origin_x_m) / res, (p.y() - grid_.origin_y_m) / res); };
  int32_t seen_from = -2;  // the kept point the box grows from; -2 before the first
  CellBox seen = { 0, 0, -1, -1 };
  bool seen_clear = false;
  for (auto t = todo.rbegin(); t != todo.rend(); ++t)
  {
    const int32_t c = t->first, p = t->second;
    memo.known[c / 64] |= uint64_t{ 1 } << (c % 64);
    if (p == start)
    {
      memo.anchor[c] = -1;
      continue;
    }
    const Eigen::Vector2d from_m = point_m(memo.anchor[p]), to_m = centre(c);
    if (memo.anchor[p] != seen_from)
    {
      seen_from = memo.anchor[p];
      seen = around(from_m);
      seen_clear = true;
    }
    if (seen_clear)
    {
      seen.add(around(to_m));
      seen_clear = blocked.clear(seen);
    }
    memo.anchor[c] = seen_clear || segmentClearFast(from_m, to_m, robot_space_) ? memo.anchor[p] : p;
  }

  // The kept points, each the anchor of the one after it, from the start.
  std::vector<int32_t> kept;
  for (int32_t a = memo.anchor[last]; a >= 0; a = memo.anchor[a])
    kept.push_back(a);
  double length_m = 0.0;
  Eigen::Vector2d at_m = start_m;
  for (auto a = kept.rbegin(); a != kept.rend(); ++a)
  {
    length_m += (centre(*a) - at_m).norm();
    at_m = centre(*a);
  }
  if (!segmentClearFast(at_m, goal_m, robot_space_))
  {
    length_m += (centre(last) - at_m).norm();
    at_m = centre(last);
  }
  return length_m + (goal_m - at_m).norm();
}

Positioning GridNavigator::checkPositioning(const Pose2D& candidate) const
{
  if (!has_robot_)
    throw std::logic_error("grid navigator: checkPositioning() needs setRobot() on the current map");
  Positioning result;
  result.pose = candidate;
  const auto no_valid = [this]
  {
    std::ostringstream reason;
    reason << "no valid position within " << config_.max_shift_m << " m";
    return reason.str();
  };
  if (!std::isfinite(candidate.x_m) || !std::isfinite(candidate.y_m) || !std::isfinite(candidate.yaw_rad))
  {
    result.rejection = no_valid();
    return result;
  }

  const Eigen::Vector2d centre(candidate.x_m, candidate.y_m);
  bool any_valid = false;
  // The first valid, reachable position with unseen or occupied cells within the view clearance: taken when no
  // position has only known-empty ones there.
  bool has_fallback = false;
  Eigen::Vector2d fallback_position;
  double fallback_shift_m = 0.0;
  int32_t fallback_cell = -1;
  const auto take = [&](const Eigen::Vector2d& p, double shift_m, int32_t i, bool preferred)
  {
    result.accepted = true;
    result.pose.x_m = p.x();
    result.pose.y_m = p.y();
    result.shift_m = shift_m;
    result.path_length_m = robotPathLength(i, p);
    result.preferred_clearance = preferred;
  };
  // True (and result filled) when the position is valid, reachable and has only known-empty cells within the view
  // clearance.
  const auto accept = [&](const Eigen::Vector2d& p, double shift_m)
  {
    int ix = 0, iy = 0;
    if (!cellInside(grid_, p.x(), p.y(), &ix, &iy) || !standable(ix, iy, robot_space_))
      return false;
    any_valid = true;
    const int32_t i = static_cast<int32_t>(robot_space_.window.index(ix, iy));
    if (robot_cost_m_.empty() || !std::isfinite(robot_cost_m_[i]))
      return false;
    if (preferredClear(ix, iy))
    {
      take(p, shift_m, i, true);
      return true;
    }
    if (!has_fallback)
    {
      has_fallback = true;
      fallback_position = p;
      fallback_shift_m = shift_m;
      fallback_cell = i;
    }
    return false;
  };

  if (accept(centre, 0.0))
    return result;
  const int rings = static_cast<int>(std::floor(config_.max_shift_m / config_.shift_step_m + 1e-9));
  for (int k = 1; k <= rings; ++k)
  {
    const double radius_m = k * config_.shift_step_m;
    const int count = std::max(8, static_cast<int>(std::ceil(2.0 * M_PI * radius_m / config_.shift_step_m)));
    const double step_rad = 2.0 * M_PI / count;
    for (int j = 0; j < count; ++j)
    {
      // 0, +1, -1, +2, -2, ... steps from straight behind.
      const int m = (j + 1) / 2 * (j % 2 == 1 ? 1 : -1);
      const double a = candidate.yaw_rad + M_PI + m * step_rad;
      if (accept(centre + radius_m * Eigen::Vector2d(std::cos(a), std::sin(a)), radius_m))
        return result;
    }
  }
  if (has_fallback)
  {
    take(fallback_position, fallback_shift_m, fallback_cell, false);
    return result;
  }
  result.rejection = any_valid ? "unreachable" : no_valid();
  return result;
}

bool GridNavigator::planPath(const Eigen::Vector2d& start_m, const Eigen::Vector2d& goal_m,
                             std::vector<Eigen::Vector2d>* waypoints_m, double* length_m, std::string* error) const
{
  int sx = 0, sy = 0, gx = 0, gy = 0;
  if (!cellInside(grid_, start_m.x(), start_m.y(), &sx, &sy))
  {
    setError(error, "start outside the map");
    return false;
  }
  if (!cellInside(grid_, goal_m.x(), goal_m.y(), &gx, &gy))
  {
    setError(error, "goal outside the map");
    return false;
  }
  // The space depends on the start alone, so the robot's serves a start at its position.
  SearchSpace own;
  const bool from_robot = has_robot_ && start_m == robot_space_.zone.position_m;
  if (!from_robot)
    makeSearchSpace(start_m, &own);
  const SearchSpace& space = from_robot ? robot_space_ : own;
  if (!standable(gx, gy, space))
  {
    setError(error, "goal is not a valid robot position (too close to an obstacle or not known to be empty)");
    return false;
  }
  std::vector<double> cost_m;
  std::vector<int32_t> parent;
  const int32_t goal = static_cast<int32_t>(space.window.index(gx, gy));
  aStar(grid_.resolution_m, space, goal, &cost_m, &parent);
  if (!std::isfinite(cost_m[goal]))
  {
    setError(error, "goal unreachable");
    return false;
  }
  std::vector<int32_t> cells;
  for (int32_t i = parent[goal]; i >= 0 && parent[i] >= 0; i = parent[i])
    cells.push_back(i);
  std::vector<Eigen::Vector2d> waypoints;
  const double length = tracePath(space, cells, goal_m, &waypoints);
  if (waypoints_m)
    *waypoints_m = std::move(waypoints);
  if (length_m)
    *length_m = length;
  return true;
}

std::optional<double> headingAwayFromObstacle(const PlanningGrid& grid, const Eigen::Vector2d& position_m,
                                              double search_m)
{
  if (!position_m.allFinite() || !(search_m > 0.0) || !std::isfinite(search_m))
    return std::nullopt;
  int cx = 0, cy = 0;
  grid.cellOf(position_m.x(), position_m.y(), &cx, &cy);
  const int reach = static_cast<int>(std::ceil(search_m / grid.resolution_m));
  double best = std::numeric_limits<double>::infinity();
  std::optional<double> away;
  for (int iy = cy - reach; iy <= cy + reach; ++iy)
    for (int ix = cx - reach; ix <= cx + reach; ++ix)
    {
      if (grid.empty(ix, iy))
        continue;
      const double dx = position_m.x() - grid.centreX(ix), dy = position_m.y() - grid.centreY(iy);
      const double d = std::hypot(dx, dy);
      if (d < best && d > 1e-9)
      {
        best = d;
        away = std::atan2(dy, dx);
      }
    }
  return best <= search_m ? away : std::nullopt;
}

}  // namespace trinocular_nbv
