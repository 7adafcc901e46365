#pragma once

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <utility>
#include <vector>

namespace trinocular_nbv
{

/**
 * @brief The planner's read-only view of the 2D map, with nav_msgs/OccupancyGrid's layout and values, so a
 * received map converts without interpretation: -1 unseen, 0 empty, 100 occupied (any other value >= 50 is
 * occupied, 1..49 empty), index iy * width + ix, cell (0, 0) at the lower-left corner origin.
 */
struct PlanningGrid
{
  int width = 0;              ///< cells along x
  int height = 0;             ///< cells along y
  double resolution_m = 0.05; ///< cell edge [m]
  double origin_x_m = 0.0;    ///< x of the lower-left corner of cell (0, 0) [m, map frame]
  double origin_y_m = 0.0;    ///< y of the lower-left corner of cell (0, 0) [m, map frame]
  std::vector<int8_t> values; ///< width * height cells, row-major

  bool inside(int ix, int iy) const { return ix >= 0 && iy >= 0 && ix < width && iy < height; }
  std::size_t index(int ix, int iy) const { return static_cast<std::size_t>(iy) * width + ix; }
  /// @brief Cell containing (x, y) [m]; may lie outside the grid.
  void cellOf(double x_m, double y_m, int* ix, int* iy) const
  {
    *ix = static_cast<int>(std::floor((x_m - origin_x_m) / resolution_m));
    *iy = static_cast<int>(std::floor((y_m - origin_y_m) / resolution_m));
  }
  double centreX(int ix) const { return origin_x_m + (ix + 0.5) * resolution_m; }  ///< [m]
  double centreY(int iy) const { return origin_y_m + (iy + 0.5) * resolution_m; }  ///< [m]

  /// @brief Cells outside the grid are unseen.
  bool unseen(int ix, int iy) const { return !inside(ix, iy) || values[index(ix, iy)] < 0; }
  bool empty(int ix, int iy) const
  {
    return inside(ix, iy) && values[index(ix, iy)] >= 0 && values[index(ix, iy)] < 50;
  }
  bool occupied(int ix, int iy) const { return inside(ix, iy) && values[index(ix, iy)] >= 50; }

  /// @brief An occlusion-boundary cell (ALGORITHM.md section 2): empty with an unseen 4-neighbour.
  bool occlusionBoundary(int ix, int iy) const
  {
    return empty(ix, iy) &&
           (unseen(ix - 1, iy) || unseen(ix + 1, iy) || unseen(ix, iy - 1) || unseen(ix, iy + 1));
  }
};

/**
 * @brief Walks the segment from the centre of cell (x0, y0) to the centre of cell (x1, y1) through every cell it
 * crosses (a supercover: where it passes exactly through a cell corner, both side cells are visited, so no
 * diagonal chink of an 8-connected wall lets it through).
 * @param[in] grid the map; cells outside it are walked like unseen cells
 * @param[in] x0 start column
 * @param[in] y0 start row
 * @param[in] x1 end column
 * @param[in] y1 end row
 * @param[out] cells the cells in order, the start included, ending at (x1, y1) or at the first occupied cell
 * (included), whichever comes first; cleared first
 */
inline void lineOfSight(const PlanningGrid& grid, int x0, int y0, int x1, int y1,
                        std::vector<std::pair<int, int>>* cells)
{
  cells->clear();
  const long nx = std::labs(static_cast<long>(x1) - x0);
  const long ny = std::labs(static_cast<long>(y1) - y0);
  const int sx = x1 > x0 ? 1 : -1;
  const int sy = y1 > y0 ? 1 : -1;
  int x = x0;
  int y = y0;
  const auto visit = [&](int cx, int cy) {
    cells->emplace_back(cx, cy);
    return grid.occupied(cx, cy);
  };
  if (visit(x, y))
    return;
  long ix = 0;
  long iy = 0;
  while (ix < nx || iy < ny)
  {
    // Compare where the segment leaves the cell: crossing a vertical edge at (0.5 + ix) / nx of its length,
    // a horizontal one at (0.5 + iy) / ny; integers keep the tie (an exact corner) exact.
    const long leave_x = (1 + 2 * ix) * ny;
    const long leave_y = (1 + 2 * iy) * nx;
    if (leave_x == leave_y)
    {
      if (visit(x + sx, y) || visit(x, y + sy))
        return;
      x += sx;
      y += sy;
      ++ix;
      ++iy;
    }
    else if (leave_x < leave_y)
    {
      x += sx;
      ++ix;
    }
    else
    {
      y += sy;
      ++iy;
    }
    if (visit(x, y))
      return;
  }
}

/// @brief lineOfSight() returning the cells by value.
inline std::vector<std::pair<int, int>> lineOfSight(const PlanningGrid& grid, int x0, int y0, int x1, int y1)
{
  std::vector<std::pair<int, int>> cells;
  lineOfSight(grid, x0, y0, x1, y1, &cells);
  return cells;
}

}  // namespace trinocular_nbv
