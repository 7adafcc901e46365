#include "trinocular_nbv/core/view_predictor.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
#include <stdexcept>

namespace trinocular_nbv
{

namespace
{

constexpr uint8_t kBlocking = 0x80;
constexpr uint8_t kWeightMask = 0x7f;
constexpr int kMaxCoarsening = 11;  // 11 * 11 map cells still fit the 7 weight bits
constexpr double kMaxRangeCells = 1000.0;
constexpr int kTileCells = 4;    // PredictionGrid::tile
// Lit intervals are checked for weight left in their reach at an octant's first swept column and every this many
// columns: a failed check costs about what a column of the interval does (4 cost more than they saved on unexplored
// maps, 16 lose little on explored ones).
constexpr int kWeightCheckColumns = 16;
constexpr double kMaxCellIndex = 1e8;  // farther poses are refused: cell indices times coarsening must fit an int
constexpr double kTwoPi = 2.0 * M_PI;
constexpr double kInf = std::numeric_limits<double>::infinity();
// The sensor's offset in its cell is rounded to this many parts, so that the cell coordinates seen from any
// octant (f and 1 - f) are exact and every cell is claimed by exactly one octant.
constexpr double kSubcellParts = 1048576.0;

std::string format(const char* format, double a, double b = 0.0)
{
  char text[160];
  std::snprintf(text, sizeof(text), format, a, b);
  return text;
}

// Floor and ceiling for the values met here (|x| < 4096): one conversion, without the library call or
// the comparison of std::floor (no SSE4.1 at the default flags). The shift rounds x to 2^-40, which only
// matters for a row bound that close to a centre or an edge, where either row is as right as rounding allows.
int floorInt(double x)
{
  return static_cast<int>(x + 4096.0) - 4096;
}
int ceilInt(double x)
{
  return 4096 - static_cast<int>(4096.0 - x);
}

/**
 * The hot loop. Reads rows b..last of a column from the cursor (on row b) on, adds the weights of rows cb..ce
 * and stops after the first blocking cell. Returns the row after the last one read, with the cursor on it;
 * *blocked: whether the last one read blocks. The weight of a cell that does not block is its value, so
 * counted rows are summed four at a time and checked for a blocking cell at once, and redone one by one only
 * when the group holds one.
 */
template <class Cursor>
int scanRows(Cursor* cursor, int b, int last, int cb, int ce, uint64_t* weight, bool* blocked)
{
  Cursor c = *cursor;  // a local copy, kept in registers
  uint64_t sum = 0;
  bool stop = false;
  const int end = std::min(ce, last);
  for (; !stop && b <= last && b < cb; ++b, c.next())
    stop = (c.value() & kBlocking) != 0;
  for (; !stop && b + 3 <= end; b += 4, c.skip(4))
  {
    const unsigned c0 = c.value(0), c1 = c.value(1), c2 = c.value(2), c3 = c.value(3);
    if ((c0 | c1 | c2 | c3) & kBlocking)
      break;
    sum += c0 + c1 + c2 + c3;
  }
  for (; !stop && b <= end; ++b, c.next())
  {
    const uint8_t v = c.value();
    sum += v & kWeightMask;
    stop = (v & kBlocking) != 0;
  }
  for (; !stop && b <= last; ++b, c.next())
    stop = (c.value() & kBlocking) != 0;
  *cursor = c;
  *weight += sum;
  *blocked = stop;
  return b;
}

// Cell access for a sweep, (i, k) in prediction cells from the sensor's cell. at(i, k, di, dk) gives a
// cursor on cell (i, k) that steps by (di, dk); scan() runs scanRows() from it.

struct DirectCursor
{
  const uint8_t* cell;
  std::ptrdiff_t step;
  uint8_t value() const { return *cell; }
  uint8_t value(int k) const { return cell[k * step]; }
  void next() { cell += step; }
  void skip(int k) { cell += k * step; }
};
/// scanRows() on the grid itself, not inlined: inside the large sweep the compiler ran out of registers and
/// kept the cursor in memory, a store and a reload per cell.
__attribute__((noinline)) int scanDirect(DirectCursor* cursor, int b, int last, int cb, int ce, uint64_t* weight,
                                         bool* blocked)
{
  return scanRows(cursor, b, last, cb, ce, weight, blocked);
}

/// A query whose whole disc lies inside the prepared grid. (Reading rows along x a word at a time, and rows along y
/// from a column-major copy, saved nothing measurable.)
struct DirectAccess
{
  const uint8_t* centre;           // the sensor's cell in PredictionGrid::cells
  int stride;                      // PredictionGrid::width
  const uint32_t* weighted_tiles;  // PredictionGrid::weighted_tiles
  const uint32_t* marked_tiles;    // PredictionGrid::marked_tiles
  int tile_stride;                 // tile_columns + 1
  int cx;                          // the sensor's cell
  int cy;
  using Cursor = DirectCursor;
  Cursor at(int i, int k, int di, int dk) const { return {centre + k * stride + i, dk * stride + di}; }
  int scan(Cursor* cursor, int b, int last, int cb, int ce, uint64_t* weight, bool* blocked) const
  {
    return scanDirect(cursor, b, last, cb, ce, weight, blocked);
  }
  uint8_t operator()(int i, int k) const { return centre[k * stride + i]; }
  /// True when no tile counted by a table meets the box [i0, i1] x [k0, k1] (inside the disc's square).
  bool noTile(const uint32_t* table, int i0, int k0, int i1, int k1) const
  {
    // Non-negative: the disc's square lies on the grid.
    const unsigned tx0 = static_cast<unsigned>(cx + i0) / kTileCells;
    const unsigned tx1 = static_cast<unsigned>(cx + i1) / kTileCells + 1;
    const unsigned ty0 = static_cast<unsigned>(cy + k0) / kTileCells;
    const unsigned ty1 = static_cast<unsigned>(cy + k1) / kTileCells + 1;
    const std::size_t w = static_cast<std::size_t>(tile_stride);
    return table[ty1 * w + tx1] - table[ty0 * w + tx1] - table[ty1 * w + tx0] + table[ty0 * w + tx0] == 0;
  }
  /// True when no cell of the box [i0, i1] x [k0, k1] (inside the disc's square) has weight.
  bool weightless(int i0, int k0, int i1, int k1) const { return noTile(weighted_tiles, i0, k0, i1, k1); }
  /// True when no cell of the box blocks or has weight.
  bool unmarked(int i0, int k0, int i1, int k1) const { return noTile(marked_tiles, i0, k0, i1, k1); }
  /// The largest d <= limit such that no cell with |i|, |k| <= d blocks or has weight (to the tile); -1 when the
  /// sensor's own tile has one.
  int clearReach(int limit) const
  {
    if (!noTile(marked_tiles, 0, 0, 0, 0))
      return -1;  // the common case on unexplored maps, found at once
    int lo = 0, hi = limit;
    while (lo < hi)
    {
      const int mid = (lo + hi + 1) / 2;
      if (noTile(marked_tiles, -mid, -mid, mid, mid))
        lo = mid;
      else
        hi = mid - 1;
    }
    return lo;
  }
};

/// Near the prepared grid's edge: cells beyond it are unseen and not blocking.
struct CheckedAccess
{
  const uint8_t* cells;
  int width;
  int height;
  int cx;
  int cy;
  uint8_t outside;
  struct Cursor
  {
    const CheckedAccess* access;
    int i, k, di, dk;
    uint8_t value() const { return (*access)(i, k); }
    uint8_t value(int n) const { return (*access)(i + n * di, k + n * dk); }
    void next() { skip(1); }
    void skip(int n)
    {
      i += n * di;
      k += n * dk;
    }
  };
  Cursor at(int i, int k, int di, int dk) const { return {this, i, k, di, dk}; }
  int scan(Cursor* cursor, int b, int last, int cb, int ce, uint64_t* weight, bool* blocked) const
  {
    return scanRows(cursor, b, last, cb, ce, weight, blocked);
  }
  bool weightless(int, int, int, int) const { return false; }  // rare enough to go without
  int clearReach(int) const { return -1; }
  bool unmarked(int, int, int, int) const { return false; }
  uint8_t operator()(int i, int k) const
  {
    const int x = cx + i, y = cy + k;
    return x >= 0 && y >= 0 && x < width && y < height ? cells[static_cast<std::size_t>(y) * width + x] : outside;
  }
};

/// A disc entirely off the prepared grid.
struct OutsideAccess
{
  uint8_t outside;
  struct Cursor
  {
    uint8_t cell;
    uint8_t value(int = 0) const { return cell; }
    void next() {}
    void skip(int) {}
  };
  Cursor at(int, int, int, int) const { return {outside}; }
  int scan(Cursor* cursor, int b, int last, int cb, int ce, uint64_t* weight, bool* blocked) const
  {
    return scanRows(cursor, b, last, cb, ce, weight, blocked);
  }
  bool weightless(int, int, int, int) const { return outside == 0; }
  int clearReach(int) const { return -1; }
  bool unmarked(int, int, int, int) const { return false; }
  uint8_t operator()(int, int) const { return outside; }
};

/// One column of an octant: its extent in u, and its row bounds.
struct Column
{
  double u0;     // near edge, from the sensor (0 for the sensor's own column) [cells]
  double u1;     // far edge [cells]
  double uc;     // centres [cells]
  int scan_top;  // last row whose square may reach into the disc, at most the octant's diagonal
  int low;       // counted rows: centres in the octant and within the range ring
  int high;
};

/// Directions v / u in [lo, hi] of an octant's frame.
struct Interval
{
  double lo;
  double hi;
};

/// A list of intervals whose push stays inline (std::vector's does not at -O2) and that keeps its storage.
class IntervalList
{
public:
  void clear() { size_ = 0; }
  bool empty() const { return size_ == 0; }
  void push(double lo, double hi)
  {
    if (size_ == storage_.size())
      storage_.resize(2 * size_ + 16);
    storage_[size_++] = {lo, hi};
  }
  const Interval* begin() const { return storage_.data(); }
  const Interval* end() const { return storage_.data() + size_; }
  std::size_t size() const { return size_; }
  Interval& operator[](std::size_t i) { return storage_[i]; }
  void swap(IntervalList& other)
  {
    storage_.swap(other.storage_);
    std::swap(size_, other.size_);
  }

private:
  std::vector<Interval> storage_;
  std::size_t size_ = 0;
};

/**
 * Octant k covers the bearings [k pi / 4, (k + 1) pi / 4). Its frame: u = su * (swap ? y : x) grows away
 * from the sensor, v = sv * (swap ? x : y) across, and its cell centres have 0 <= v < u (even k) or
 * 0 < v <= u (odd k), so a centre on a boundary bearing belongs to one octant only.
 */
struct OctantFrame
{
  bool swap;
  int su;
  int sv;
};
constexpr OctantFrame kOctants[8] = {{false, 1, 1},   {true, 1, 1},   {true, 1, -1}, {false, -1, 1},
                                     {false, -1, -1}, {true, -1, -1}, {true, -1, 1}, {false, 1, -1}};

/// The lit directions of octant k at the start: the part of the bearing wedge [start, start + width] in it.
void initialLight(int k, bool full_circle, double start_rad, double width_rad, IntervalList* lit)
{
  lit->clear();
  if (full_circle)
  {
    lit->push(0.0, 1.0);
    return;
  }
  const double o0 = k * M_PI / 4.0, o1 = (k + 1) * M_PI / 4.0;
  // Octant bearing to slope: tan of the angle from the octant's v = 0 side.
  const auto slope = [&](double bearing)
  {
    if (bearing <= o0)
      return k % 2 == 0 ? 0.0 : 1.0;
    if (bearing >= o1)
      return k % 2 == 0 ? 1.0 : 0.0;
    return std::tan(k % 2 == 0 ? bearing - o0 : o1 - bearing);
  };
  for (const double shift : {-kTwoPi, 0.0})  // start is in [0, 2 pi): the wedge may wrap past 2 pi
  {
    const double b0 = std::max(start_rad + shift, o0), b1 = std::min(start_rad + shift + width_rad, o1);
    if (b0 < b1)
    {
      const double s0 = slope(b0), s1 = slope(b1);
      lit->push(std::min(s0, s1), std::max(s0, s1));
    }
  }
  if (lit->size() == 2 && (*lit)[0].lo > (*lit)[1].lo)
    std::swap((*lit)[0], (*lit)[1]);
}

/**
 * Sweeps one octant and returns the weight of the counted visible cells; with kList, also appends them to
 * list as (i, k) from the sensor's cell. fx, fy is the sensor's position in its cell [cells], ranges in cells.
 * lit holds the initial light and is used up; next and columns are scratch.
 */
template <bool kList, class Access>
uint64_t sweepOctant(int octant, const Access& access, int first_column, double fx, double fy, double range,
                     double min_range, IntervalList* lit, IntervalList* next, std::vector<Column>* columns,
                     std::vector<std::pair<int, int>>* list)
{
  const OctantFrame& o = kOctants[octant];
  const bool even = octant % 2 == 0;
  // Local cell (a, b) spans [a - ua, a + 1 - ua] x [b - vb, b + 1 - vb] around the sensor. ua and vb are
  // multiples of 2^-20, so the coordinates below are exact and every centre is tested alike from any octant.
  const double ua = o.su > 0 ? (o.swap ? fy : fx) : 1.0 - (o.swap ? fy : fx);
  const double vb = o.sv > 0 ? (o.swap ? fx : fy) : 1.0 - (o.swap ? fx : fy);
  const int ia = o.swap ? 0 : o.su, ib = o.swap ? o.sv : 0;  // i = ia * a + ib * b
  const int ka = o.swap ? o.su : 0, kb = o.swap ? 0 : o.sv;  // k = ka * a + kb * b
  const double range2 = range * range, min_range2 = min_range * min_range;
  const double centre_offset = 0.5 - vb;
  const auto vc = [centre_offset](int b) { return b + centre_offset; };  // v of the centre of row b
  const auto v0 = [vb](int b) { return b - vb; };                        // v of its lower edge

  // Rows whose centres lie in the octant: from octant_low, and up to the diagonal, octant_high + a in column a
  // (u and v of the centres both grow by one per column and row).
  int octant_low = 0;
  while (even ? vc(octant_low - 1) >= 0.0 : vc(octant_low - 1) > 0.0)
    --octant_low;
  while (even ? vc(octant_low) < 0.0 : vc(octant_low) <= 0.0)
    ++octant_low;
  const auto onDiagonalSide = [&](int b, double uc) { return even ? vc(b) < uc : vc(b) <= uc; };
  int octant_high = 0;
  while (onDiagonalSide(octant_high + 1, 0.5 - ua))
    ++octant_high;
  while (!onDiagonalSide(octant_high, 0.5 - ua))
    --octant_high;

  // The columns within range and their row bounds, computed ahead in blocks of kWeightCheckColumns (the sweep's
  // branches are hard to predict, and would expose each column's chain of square roots and roundings; an octant
  // that goes dark early skips the blocks it does not reach). Estimates are corrected by one row either way with
  // the exact tests.
  int column_count = floorInt(range - 0.5 + ua) + 1;
  column_count -= (column_count - 1) + 0.5 - ua > range;
  column_count += column_count + 0.5 - ua <= range;
  if (columns->size() < static_cast<std::size_t>(std::max(0, column_count)))
    columns->resize(static_cast<std::size_t>(column_count));
  const auto computeColumns = [&](int begin, int end)
  {
    for (int a = begin; a < end; ++a)
    {
      Column& c = (*columns)[static_cast<std::size_t>(a)];
      c.u1 = a + 1.0 - ua;
      c.uc = a + 0.5 - ua;
      c.u0 = std::max(0.0, a - ua);
      const double uc2 = c.uc * c.uc;
      // No ray of the octant crosses rows above the diagonal. In the inner columns (u < range / sqrt(2)) the
      // whole octant is in range, which the tests below find without square roots.
      const int diagonal = floorInt(c.u1 + vb);
      // The last row whose square reaches into the disc (a superset is harmless: what lies beyond the range
      // hides nothing in range), capped at the diagonal.
      c.scan_top = diagonal;
      if (v0(diagonal) * v0(diagonal) + c.u0 * c.u0 > range2)
        c.scan_top = std::min(diagonal, floorInt(std::sqrt(std::max(0.0, range2 - c.u0 * c.u0)) + vb) + 1);
      // The last row whose centre is in range and in the octant, the first beyond min_range.
      const auto inRange = [&](int b) { return vc(b) * vc(b) + uc2 <= range2; };
      int count_top = octant_high + a;
      if (!inRange(count_top))
      {
        count_top = floorInt(std::sqrt(std::max(0.0, range2 - uc2)) - centre_offset);
        count_top -= !inRange(count_top);
        count_top += inRange(count_top + 1);
        count_top = std::min(count_top, octant_high + a);
      }
      int count_bottom = octant_low;
      if (uc2 < min_range2)
      {
        const auto beyondMin = [&](int b) { return vc(b) * vc(b) + uc2 >= min_range2; };
        count_bottom = ceilInt(std::sqrt(std::max(0.0, min_range2 - uc2)) - centre_offset);
        count_bottom += !beyondMin(count_bottom);
        count_bottom -= beyondMin(count_bottom - 1);
        count_bottom = std::max(count_bottom, octant_low);
      }
      c.low = count_bottom;
      c.high = c.uc > 0.0 ? count_top : c.low - 1;
    }
  };
  // Intervals from the octant's v = 0 side (lo = 0) start at row first_zero; the sensor's own cell (row 0 of
  // column 0) is skipped: it never blocks, and the caller counts it.
  const int first_zero = floorInt(vb);

  const int last_column = column_count - 1;
  const double far_u1 = last_column + 1.0 - ua;
  const int far_row = floorInt(range * M_SQRT1_2 + vb) + 1;

  uint64_t weight = 0;
  // Grow the clear columns of this octant beyond the square around the sensor, a tile at a time: columns 0..n - 1
  // hold rows 0..n.
  while (!kList && first_column + kTileCells <= column_count)
  {
    const int n = first_column + kTileCells;
    const int i0 = ib * n, i1 = ia * (n - 1), k0 = kb * n, k1 = ka * (n - 1);
    if (!access.unmarked(std::min(0, std::min(i0, i1)), std::min(0, std::min(k0, k1)), std::max(0, std::max(i0, i1)),
                         std::max(0, std::max(k0, k1))))
      break;
    first_column = n;
  }
  for (int a = first_column; a < column_count && !lit->empty(); ++a)
  {
    const bool block_start = a % kWeightCheckColumns == 0 || a == first_column;
    if (block_start)
      computeColumns(a, std::min(column_count, (a / kWeightCheckColumns + 1) * kWeightCheckColumns));
    const Column& c = (*columns)[static_cast<std::size_t>(a)];
    if (c.u1 <= 0.0)
      continue;  // the sensor on this column's far edge: no ray crosses it
    const double u0 = c.u0, u1 = c.u1, uc = c.uc;
    const int scan_top = c.scan_top, low = c.low, high = c.high;
    next->clear();
    for (const Interval& in : *lit)
    {
      // Counted rows [cb, ce]: in the octant and the range ring (low, high), the centre's slope in [lo, hi].
      // The octant's own sides (lo = 0, hi = 1) are left to the exact octant rule. The slope test is
      // lo * uc <= v <= hi * uc: v and uc are exact, the products rounded once and the differences below
      // exact, so the bounds need no correction, and two intervals of a column (a square's shadow apart)
      // never claim the same centre.
      int first = first_zero, last = scan_top, cb = low, ce = high;
      if (in.lo > 0.0)
      {
        first = floorInt(in.lo * u0 + vb);
        cb = std::max(cb, ceilInt(in.lo * uc - centre_offset));
      }
      if (in.hi < 1.0)
      {
        last = std::min(scan_top, floorInt(in.hi * u1 + vb));
        ce = std::min(ce, floorInt(in.hi * uc - centre_offset));
      }
      // Light whose whole reach holds no weight can only light weightless cells (intervals never interact): it is
      // dropped. Its reach: the rows from first (below every counted centre of this interval and its offspring; row
      // 0 included, which column 0 alone skips) to the last that can hold a counted centre (slope at most hi, within
      // range: v <= range / sqrt(2)), over the columns left, widened to whole tiles. Listing needs every cell.
      if (!kList && block_start)
      {
        const int top = std::min(in.hi < 1.0 ? floorInt(in.hi * far_u1 + vb) : far_row, far_row);
        const int i0 = ia * a + ib * first, i1 = ia * last_column + ib * top;
        const int k0 = ka * a + kb * first, k1 = ka * last_column + kb * top;
        if (access.weightless(std::min(i0, i1), std::min(k0, k1), std::max(i0, i1), std::max(k0, k1)))
          continue;
      }
      if (a == 0)
      {
        first = std::max(first, 1);
        cb = std::max(cb, 1);
      }
      double lit_from = in.lo;  // start of the light not yet shadowed by this column
      auto cursor = access.at(ia * a + ib * first, ka * a + kb * first, ib, kb);
      for (int b = first; b <= last;)
      {
        bool blocked = false;
        const int stop = access.scan(&cursor, b, last, cb, ce, &weight, &blocked);
        if (kList)
          for (int r = std::max(b, cb); r < std::min(stop, ce + 1); ++r)
            list->emplace_back(ia * a + ib * r, ka * a + kb * r);
        b = stop;
        if (!blocked)
          break;
        // A blocking cell: its square, corner to corner (a column starting at the sensor sees it from u = 0),
        // leaves the next column unlit. It hides nothing more in its own column: a line at a slope of at most
        // 1 enters a column at most half a cell below the centre it leads to, so inside that centre's cell.
        const double bottom = v0(b - 1), top = bottom + 1.0;
        const double smin = bottom >= 0.0 ? bottom / u1 : (u0 > 0.0 ? bottom / u0 : -kInf);
        const double smax = top > 0.0 ? (u0 > 0.0 ? top / u0 : kInf) : top / u1;
        const double gap_end = std::min(smin, in.hi);
        if (gap_end > lit_from)
          next->push(lit_from, gap_end);
        lit_from = std::max(lit_from, smax);
      }
      if (lit_from < in.hi)
        next->push(lit_from, in.hi);
    }
    lit->swap(*next);
  }
  return weight;
}

}  // namespace

std::string ViewPredictorConfig::validate() const
{
  if (!std::isfinite(max_range_m) || !std::isfinite(min_range_m) || !std::isfinite(fov_rad) ||
      !std::isfinite(pan_half_range_rad))
    return "values must be finite";
  if (!(max_range_m > 0.0))
    return format("max_range_m %.3f must be positive", max_range_m);
  if (min_range_m < 0.0 || min_range_m > max_range_m)
    return format("min_range_m %.3f must lie in [0, max_range_m %.3f]", min_range_m, max_range_m);
  if (!(fov_rad > 0.0))
    return format("fov_rad %.3f must be positive", fov_rad);
  if (pan_half_range_rad < 0.0)
    return format("pan_half_range_rad %.3f must not be negative", pan_half_range_rad);
  if (coarsening < 1 || coarsening > kMaxCoarsening)
    return format("coarsening %.0f must lie in [1, %.0f]", coarsening, kMaxCoarsening);
  return "";
}

struct ViewPredictor::Query
{
  enum class Where
  {
    kInside,  // the whole disc lies on the prepared grid
    kEdge,    // partly
    kOff      // not at all
  };
  Where where = Where::kOff;
  int cx = 0;  // prediction cell of the sensor in PredictionGrid::cells (margin included)
  int cy = 0;
  double fx = 0.0;  // position in that cell [cells]
  double fy = 0.0;
  double wedge_start_rad = 0.0;  // first bearing of the wedge, in [0, 2 pi)
};

ViewPredictor::ViewPredictor(const ViewPredictorConfig& config, double resolution_m)
    : config_(config), resolution_m_(resolution_m)
{
  const std::string error = config_.validate();
  if (!error.empty())
    throw std::invalid_argument("ViewPredictorConfig: " + error);
  if (!(resolution_m_ > 0.0) || !std::isfinite(resolution_m_))
    throw std::invalid_argument(format("resolution_m %.4f must be positive", resolution_m_));
  cell_m_ = resolution_m_ * config_.coarsening;
  range_cells_ = config_.max_range_m / cell_m_;
  if (range_cells_ > kMaxRangeCells)
    throw std::invalid_argument(format("max_range_m %.2f is %.0f prediction cells, more than 1000: raise coarsening",
                                       config_.max_range_m, range_cells_));
  margin_ = static_cast<int>(std::ceil(range_cells_)) + 1;
  full_circle_ = config_.fov_rad + 2.0 * config_.pan_half_range_rad >= kTwoPi;
}

PredictionGrid ViewPredictor::prepare(const PlanningGrid& grid) const
{
  PredictionGrid out;
  prepare(grid, &out);
  return out;
}

void ViewPredictor::prepare(const PlanningGrid& grid, PredictionGrid* prepared) const
{
  if (std::abs(grid.resolution_m - resolution_m_) > 1e-9 * resolution_m_)
    throw std::invalid_argument(
        format("grid resolution %.4f m differs from the predictor's %.4f m", grid.resolution_m, resolution_m_));
  if (grid.width < 0 || grid.height < 0 ||
      grid.values.size() != static_cast<std::size_t>(grid.width) * static_cast<std::size_t>(grid.height))
    throw std::invalid_argument("grid values do not match width * height");

  const int f = config_.coarsening;
  const uint8_t outside = static_cast<uint8_t>(f * f);
  PredictionGrid& out = *prepared;
  out.coarsening = f;
  out.cell_m = cell_m_;
  out.origin_x_m = grid.origin_x_m;
  out.origin_y_m = grid.origin_y_m;
  out.margin = margin_;
  const int cw = (grid.width + f - 1) / f, ch = (grid.height + f - 1) / f;
  out.width = cw + 2 * margin_;
  out.height = ch + 2 * margin_;
  out.cells.assign(static_cast<std::size_t>(out.width) * out.height, outside);

  // Map rows with an unseen cell on either end, and unseen rows above and below the grid, so that
  // "unseen, or empty with an unseen 4-neighbour" needs no bounds checks.
  const int w = grid.width;
  std::vector<int8_t> unseen_row(static_cast<std::size_t>(w) + 2, -1);
  std::vector<int8_t> rows[3] = {unseen_row, unseen_row, unseen_row};
  const auto load = [&](int iy, std::vector<int8_t>* row)
  {
    if (iy < 0 || iy >= grid.height)
      *row = unseen_row;
    else
      std::copy_n(grid.values.begin() + static_cast<std::ptrdiff_t>(iy) * w, w, row->begin() + 1);
  };
  load(0, &rows[1]);
  load(1, &rows[2]);
  std::vector<uint8_t> flags(static_cast<std::size_t>(w));
  for (int iy = 0; iy < grid.height; ++iy)
  {
    // A ring of three rows: rows[iy % 3] holds map row iy - 1, the next two rows iy and iy + 1.
    const int8_t* below = rows[iy % 3].data() + 1;
    const int8_t* row = rows[(iy + 1) % 3].data() + 1;
    const int8_t* above = rows[(iy + 2) % 3].data() + 1;
    for (int ix = 0; ix < w; ++ix)
    {
      const int8_t v = row[ix];
      const bool next_to_unseen = (row[ix - 1] < 0) | (row[ix + 1] < 0) | (below[ix] < 0) | (above[ix] < 0);
      const bool in_u = (v < 0) | ((v < 50) & next_to_unseen);
      flags[static_cast<std::size_t>(ix)] = static_cast<uint8_t>((v >= 50 ? kBlocking : 0) | (in_u ? 1 : 0));
    }
    uint8_t* out_row = out.cells.data() + static_cast<std::size_t>(margin_ + iy / f) * out.width + margin_;
    if (f == 1)
      std::copy(flags.begin(), flags.end(), out_row);
    else
    {
      if (iy % f == 0)  // the first map row of this prediction row: start from the map cells outside the grid
        for (int cx = 0; cx < cw; ++cx)
          out_row[cx] = static_cast<uint8_t>(f * f - std::min(f, grid.width - cx * f) * std::min(f, grid.height - iy));
      for (int cx = 0, ix = 0; cx < cw; ++cx)
      {
        unsigned cell = out_row[cx];
        for (const int end = std::min(w, ix + f); ix < end; ++ix)
          cell = (cell | (flags[static_cast<std::size_t>(ix)] & kBlocking)) +
                 (flags[static_cast<std::size_t>(ix)] & kWeightMask);
        out_row[cx] = static_cast<uint8_t>(cell);
      }
    }
    load(iy + 2, &rows[iy % 3]);  // the row below iy is no longer needed
  }

  const uint8_t* from = out.cells.data();

  // Which tiles hold weight, and which a blocking or weighted cell: four cells of a row at a time.
  static_assert(kTileCells == 4, "a tile row is read as one 32-bit word");
  out.tile = kTileCells;
  out.tile_columns = (out.width + kTileCells - 1) / kTileCells;
  out.tile_rows = (out.height + kTileCells - 1) / kTileCells;
  std::vector<uint8_t> weighted(static_cast<std::size_t>(out.tile_columns) * out.tile_rows, 0);
  std::vector<uint8_t> marked(weighted.size(), 0);
  const int whole_tiles = out.width / kTileCells;
  constexpr uint32_t kWeightBits = 0x01010101u * kWeightMask;
  for (int y = 0; y < out.height; ++y)
  {
    const std::size_t tile_row = static_cast<std::size_t>(y / kTileCells) * out.tile_columns;
    uint8_t* tiles = weighted.data() + tile_row;
    uint8_t* marks = marked.data() + tile_row;
    const uint8_t* row = from + static_cast<std::size_t>(y) * out.width;
    for (int tx = 0; tx < whole_tiles; ++tx)
    {
      uint32_t four;
      std::memcpy(&four, row + tx * kTileCells, sizeof four);
      tiles[tx] |= (four & kWeightBits) != 0;
      marks[tx] |= four != 0;
    }
    for (int x = whole_tiles * kTileCells; x < out.width; ++x)
    {
      tiles[whole_tiles] |= (row[x] & kWeightMask) != 0;
      marks[whole_tiles] |= row[x] != 0;
    }
  }
  const std::size_t stride = static_cast<std::size_t>(out.tile_columns) + 1;
  const auto sumTable = [&](const std::vector<uint8_t>& tiles, std::vector<uint32_t>* table)
  {
    table->assign(stride * (out.tile_rows + 1), 0);
    for (int ty = 0; ty < out.tile_rows; ++ty)
    {
      uint32_t run = 0;
      for (int tx = 0; tx < out.tile_columns; ++tx)
      {
        run += tiles[static_cast<std::size_t>(ty) * out.tile_columns + tx];
        (*table)[(ty + 1) * stride + tx + 1] = (*table)[ty * stride + tx + 1] + run;
      }
    }
  };
  sumTable(weighted, &out.weighted_tiles);
  sumTable(marked, &out.marked_tiles);
}

ViewPredictor::Query ViewPredictor::query(const PredictionGrid& grid, const Pose2D& sensor_pose) const
{
  if (!std::isfinite(sensor_pose.x_m) || !std::isfinite(sensor_pose.y_m) || !std::isfinite(sensor_pose.yaw_rad))
    throw std::invalid_argument("sensor pose must be finite");
  if (grid.coarsening != config_.coarsening || grid.margin != margin_ ||
      std::abs(grid.cell_m - cell_m_) > 1e-9 * cell_m_ ||
      grid.cells.size() != static_cast<std::size_t>(grid.width) * static_cast<std::size_t>(grid.height) ||
      grid.tile != kTileCells ||
      grid.tile_columns != (grid.width + kTileCells - 1) / kTileCells ||
      grid.tile_rows != (grid.height + kTileCells - 1) / kTileCells ||
      grid.weighted_tiles.size() != (static_cast<std::size_t>(grid.tile_columns) + 1) * (grid.tile_rows + 1) ||
      grid.marked_tiles.size() != grid.weighted_tiles.size())
    throw std::invalid_argument("prediction grid was not prepared by this predictor's configuration");

  const double u = (sensor_pose.x_m - grid.origin_x_m) / cell_m_ + margin_;
  const double v = (sensor_pose.y_m - grid.origin_y_m) / cell_m_ + margin_;
  if (std::abs(u) > kMaxCellIndex || std::abs(v) > kMaxCellIndex)
    throw std::invalid_argument("sensor pose too far from the grid");
  Query q;
  const auto split = [](double w, int* cell, double* offset)
  {
    const double fw = std::floor(w);
    *offset = std::round((w - fw) * kSubcellParts) / kSubcellParts;
    *cell = static_cast<int>(fw);
    if (*offset >= 1.0)
    {
      *offset = 0.0;
      ++*cell;
    }
  };
  split(u, &q.cx, &q.fx);
  split(v, &q.cy, &q.fy);
  const double start = std::fmod(sensor_pose.yaw_rad - 0.5 * config_.fov_rad - config_.pan_half_range_rad, kTwoPi);
  q.wedge_start_rad = start < 0.0 ? start + kTwoPi : start;
  const int reach = margin_;
  if (q.cx + reach < 0 || q.cy + reach < 0 || q.cx - reach >= grid.width || q.cy - reach >= grid.height)
    q.where = Query::Where::kOff;
  else if (q.cx - reach >= 0 && q.cy - reach >= 0 && q.cx + reach < grid.width && q.cy + reach < grid.height)
    q.where = Query::Where::kInside;
  else
    q.where = Query::Where::kEdge;
  return q;
}

template <bool kList>
uint64_t ViewPredictor::sweep(const PredictionGrid& grid, const Query& q, std::vector<std::pair<int, int>>* list) const
{
  const double min_range_cells = config_.min_range_m / cell_m_;
  const double width_rad = config_.fov_rad + 2.0 * config_.pan_half_range_rad;
  IntervalList lit, next;
  std::vector<Column> columns;
  columns.reserve(static_cast<std::size_t>(range_cells_) + 2);
  const auto run = [&](const auto& access)
  {
    uint64_t weight = 0;
    // The sensor's own cell: counted whatever the heading (the robot stands on it), never blocking.
    const double own_x = 0.5 - q.fx, own_y = 0.5 - q.fy;
    if (own_x * own_x + own_y * own_y >= min_range_cells * min_range_cells)
    {
      weight += access(0, 0) & kWeightMask;
      if (kList)
        list->emplace_back(0, 0);
    }
    // Columns whose cells all lie within the clear square around the sensor neither shadow nor count: the sweeps
    // start beyond them (column a holds cells up to a + 1 away along either axis). Listing needs every cell.
    const int first_column = kList ? 0 : std::max(0, access.clearReach(margin_));
    for (int octant = 0; octant < 8; ++octant)
    {
      initialLight(octant, full_circle_, q.wedge_start_rad, width_rad, &lit);
      weight += sweepOctant<kList>(octant, access, first_column, q.fx, q.fy, range_cells_, min_range_cells, &lit,
                                   &next, &columns, list);
    }
    return weight;
  };
  const uint8_t outside = static_cast<uint8_t>(config_.coarsening * config_.coarsening);
  switch (q.where)
  {
    case Query::Where::kInside:
      return run(DirectAccess{grid.cells.data() + static_cast<std::size_t>(q.cy) * grid.width + q.cx,
                              grid.width, grid.weighted_tiles.data(), grid.marked_tiles.data(), grid.tile_columns + 1,
                              q.cx, q.cy});
    case Query::Where::kEdge:
      return run(CheckedAccess{grid.cells.data(), grid.width, grid.height, q.cx, q.cy, outside});
    case Query::Where::kOff:
      break;
  }
  return run(OutsideAccess{outside});
}

double ViewPredictor::gain(const PredictionGrid& grid, const Pose2D& sensor_pose) const
{
  return static_cast<double>(sweep<false>(grid, query(grid, sensor_pose), nullptr));
}

double ViewPredictor::gain(const PlanningGrid& grid, const Pose2D& sensor_pose) const
{
  return gain(prepare(grid), sensor_pose);
}

void ViewPredictor::visibleCells(const PredictionGrid& grid, const Pose2D& sensor_pose,
                                 std::vector<std::pair<int, int>>* cells) const
{
  const Query q = query(grid, sensor_pose);
  std::vector<std::pair<int, int>> offsets;  // prediction cells from the sensor's
  sweep<true>(grid, q, &offsets);
  const int f = config_.coarsening;
  const int x0 = (q.cx - margin_) * f, y0 = (q.cy - margin_) * f;  // first map cell of the sensor's prediction cell
  cells->clear();
  cells->reserve(offsets.size() * f * f);
  for (const auto& o : offsets)
    for (int j = 0; j < f; ++j)
      for (int l = 0; l < f; ++l)
        cells->emplace_back(x0 + o.first * f + l, y0 + o.second * f + j);
}

}  // namespace trinocular_nbv
