#include "trinocular_nbv/ros/planner_conversions.h"

#include <algorithm>
#include <cmath>
#include <numeric>

#include "trinocular_nbv/ros/conversions.h"

namespace trinocular_nbv
{

namespace
{
geometry_msgs::Point point(double x, double y, double z = 0.0)
{
  geometry_msgs::Point p;
  p.x = x;
  p.y = y;
  p.z = z;
  return p;
}

std_msgs::ColorRGBA colour(float r, float g, float b, float a = 1.0f)
{
  std_msgs::ColorRGBA c;
  c.r = r;
  c.g = g;
  c.b = b;
  c.a = a;
  return c;
}

visualization_msgs::Marker marker(const std_msgs::Header& header, const std::string& ns, int id, int type)
{
  visualization_msgs::Marker m;
  m.header = header;
  m.ns = ns;
  m.id = id;
  m.type = type;
  m.action = visualization_msgs::Marker::ADD;
  m.pose.orientation.w = 1.0;
  return m;
}

}  // namespace

std::string fromMsg(const nav_msgs::OccupancyGrid& msg, std::size_t max_cells, PlanningGrid* grid)
{
  const nav_msgs::MapMetaData& info = msg.info;
  const std::uint64_t cells = static_cast<std::uint64_t>(info.width) * info.height;
  if (!(std::isfinite(info.resolution) && info.resolution > 0.0f))
    return "resolution " + std::to_string(info.resolution) + " is not positive";
  if (cells == 0 || cells > max_cells)
    return "size " + std::to_string(info.width) + " x " + std::to_string(info.height) + " is empty or exceeds " +
           std::to_string(max_cells) + " cells";
  if (msg.data.size() != cells)
    return "data holds " + std::to_string(msg.data.size()) + " cells, width * height is " + std::to_string(cells);
  const geometry_msgs::Pose& o = info.origin;
  if (!(std::isfinite(o.position.x) && std::isfinite(o.position.y)))
    return "origin is not finite";
  if (std::abs(o.orientation.x) > 1e-6 || std::abs(o.orientation.y) > 1e-6 || std::abs(o.orientation.z) > 1e-6)
    return "origin is rotated; only axis-aligned grids are supported";
  grid->width = static_cast<int>(info.width);
  grid->height = static_cast<int>(info.height);
  grid->resolution_m = info.resolution;
  grid->origin_x_m = o.position.x;
  grid->origin_y_m = o.position.y;
  grid->values = msg.data;
  return "";
}

std::shared_ptr<PlanningGrid> planningGridFromMsg(const nav_msgs::OccupancyGrid& msg, const std::string& map_frame,
                                                  std::size_t max_cells, std::string* error)
{
  if (msg.header.frame_id != map_frame)
  {
    *error = "frame '" + msg.header.frame_id + "' is not '" + map_frame + "'";
    return nullptr;
  }
  auto grid = std::make_shared<PlanningGrid>();
  *error = fromMsg(msg, max_cells, grid.get());
  return error->empty() ? grid : nullptr;
}

std::string applyUpdate(const map_msgs::OccupancyGridUpdate& update, PlanningGrid* grid)
{
  const std::uint64_t cells = static_cast<std::uint64_t>(update.width) * update.height;
  if (update.data.size() != cells)
    return "data holds " + std::to_string(update.data.size()) + " cells, width * height is " + std::to_string(cells);
  if (update.x < 0 || update.y < 0 || static_cast<std::int64_t>(update.x) + update.width > grid->width ||
      static_cast<std::int64_t>(update.y) + update.height > grid->height)
    return "patch at (" + std::to_string(update.x) + ", " + std::to_string(update.y) + ") of " +
           std::to_string(update.width) + " x " + std::to_string(update.height) + " leaves the " +
           std::to_string(grid->width) + " x " + std::to_string(grid->height) + " grid";
  for (std::uint32_t row = 0; row < update.height; ++row)
    std::copy_n(update.data.begin() + static_cast<std::ptrdiff_t>(row) * update.width, update.width,
                grid->values.begin() + static_cast<std::ptrdiff_t>(grid->index(update.x, update.y + row)));
  return "";
}

std::shared_ptr<PlanningGrid> planningGridFromUpdate(const std::shared_ptr<const PlanningGrid>& current,
                                                     const map_msgs::OccupancyGridUpdate& update,
                                                     const std::string& map_frame, std::string* error)
{
  error->clear();
  if (!current || update.header.frame_id != map_frame)
    return nullptr;
  auto grid = std::make_shared<PlanningGrid>(*current);
  *error = applyUpdate(update, grid.get());
  return error->empty() ? grid : nullptr;
}

void toMsg(const CandidateView& candidate, trinocular_nbv::ViewCandidate* msg)
{
  msg->pose.x = candidate.pose.x_m;
  msg->pose.y = candidate.pose.y_m;
  msg->pose.theta = candidate.pose.yaw_rad;
  msg->kind = candidate.kind == CandidateKind::kLocalization ? trinocular_nbv::ViewCandidate::LOCALIZATION :
                                                               trinocular_nbv::ViewCandidate::MAP_EXPANSION;
  msg->gain_cells = candidate.gain_cells;
  msg->target_distance_m = candidate.target_distance_m;
  msg->path_length_m = candidate.path_length_m;
  msg->mu_expansion = candidate.mu_expansion;
  msg->mu_target = candidate.mu_target;
  msg->score = candidate.score;
  msg->rejected = candidate.rejected;
  msg->rejection = candidate.rejection;
}

void toMsg(const ViewPlan& plan, ViewCandidateArray* msg)
{
  msg->status = toString(plan.status);
  msg->chosen = plan.chosen ? static_cast<std::int32_t>(*plan.chosen) : -1;
  msg->candidates.resize(plan.candidates.size());
  for (std::size_t i = 0; i < plan.candidates.size(); ++i)
    toMsg(plan.candidates[i], &msg->candidates[i]);
  msg->planning_time_ms = plan.planning_time_ms;
  msg->positioning_time_ms = plan.positioning_time_ms;
  msg->prediction_time_ms = plan.prediction_time_ms;
}

void toMarkers(const ViewPlan& plan, const ViewPredictorConfig& sensor, const std_msgs::Header& header,
               std::size_t max_candidates, visualization_msgs::MarkerArray* markers)
{
  markers->markers.clear();
  visualization_msgs::Marker clear;
  clear.header = header;
  clear.action = visualization_msgs::Marker::DELETEALL;
  markers->markers.push_back(clear);

  // Best scores first, so the bound drops the least interesting; rejected ones last.
  std::vector<std::size_t> order(plan.candidates.size());
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
    const CandidateView& ca = plan.candidates[a];
    const CandidateView& cb = plan.candidates[b];
    return ca.rejected != cb.rejected ? !ca.rejected : ca.score > cb.score;
  });
  double best = 0.0;
  for (const CandidateView& c : plan.candidates)
    if (!c.rejected)
      best = std::max(best, c.score);
  int id = 0;
  for (std::size_t k = 0; k < order.size() && k < max_candidates; ++k)
  {
    const CandidateView& c = plan.candidates[order[k]];
    const bool chosen = plan.chosen && *plan.chosen == order[k];
    visualization_msgs::Marker arrow = marker(header, "candidates", id++, visualization_msgs::Marker::ARROW);
    toMsg(c.pose, &arrow.pose);
    arrow.pose.position.z = 0.05;
    arrow.scale.x = chosen ? 0.6 : 0.3;
    arrow.scale.y = chosen ? 0.08 : 0.04;
    arrow.scale.z = chosen ? 0.08 : 0.04;
    const float s = best > 0.0 ? static_cast<float>(c.score / best) : 0.0f;
    arrow.color = c.rejected ? colour(0.5f, 0.5f, 0.5f, 0.6f) : chosen ? colour(0.1f, 0.4f, 1.0f) : colour(1.0f - s, s, 0.0f);
    markers->markers.push_back(arrow);
  }

  if (plan.chosen)
  {
    const CandidateView& c = plan.candidates[*plan.chosen];
    const double half = std::min(M_PI, 0.5 * sensor.fov_rad + sensor.pan_half_range_rad);
    visualization_msgs::Marker wedge = marker(header, "chosen_view", 0, visualization_msgs::Marker::LINE_STRIP);
    wedge.scale.x = 0.03;
    wedge.color = colour(0.1f, 0.4f, 1.0f);
    const int steps = 48;
    if (half < M_PI)
      wedge.points.push_back(point(c.pose.x_m, c.pose.y_m, 0.05));
    for (int i = 0; i <= steps; ++i)
    {
      const double a = c.pose.yaw_rad - half + 2.0 * half * i / steps;
      wedge.points.push_back(point(c.pose.x_m + sensor.max_range_m * std::cos(a),
                                   c.pose.y_m + sensor.max_range_m * std::sin(a), 0.05));
    }
    if (half < M_PI)
      wedge.points.push_back(point(c.pose.x_m, c.pose.y_m, 0.05));
    markers->markers.push_back(wedge);
  }

  visualization_msgs::Marker segments = marker(header, "boundary_segments", 0, visualization_msgs::Marker::LINE_LIST);
  segments.scale.x = 0.04;
  segments.color = colour(1.0f, 0.0f, 1.0f);
  for (const BoundarySegment& s : plan.segments)
  {
    const Eigen::Vector2d half = 0.5 * s.extent_m * s.direction;
    segments.points.push_back(point(s.centroid_m.x() - half.x(), s.centroid_m.y() - half.y(), 0.02));
    segments.points.push_back(point(s.centroid_m.x() + half.x(), s.centroid_m.y() + half.y(), 0.02));
  }
  if (!segments.points.empty())
    markers->markers.push_back(segments);

  visualization_msgs::Marker path = marker(header, "path", 0, visualization_msgs::Marker::LINE_STRIP);
  path.scale.x = 0.03;
  path.color = colour(0.0f, 0.8f, 0.8f);
  for (const Eigen::Vector2d& p : plan.path_m)
    path.points.push_back(point(p.x(), p.y(), 0.03));
  if (path.points.size() >= 2)
    markers->markers.push_back(path);
}

}  // namespace trinocular_nbv
