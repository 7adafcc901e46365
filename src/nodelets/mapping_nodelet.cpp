// Mapping nodelet: inserts every accepted, registered local map into the occupancy grid (OccupancyMapper)
// and the OctoMap (VoxelMapper); publishes both and serves static_map, ~save_map and ~reset_map.
//
// map_updates carries the bounding box of the cells one insertion changed. When the grid changed its
// geometry (it grew, or a reset returned it to its initial size) no update is sent, only the full `map`: a
// subscriber of the updates takes every new `map` whole, as costmap_2d's static layer does.
#include <array>
#include <chrono>
#include <cmath>
#include <memory>
#include <mutex>

#include <diagnostic_updater/diagnostic_updater.h>
#include <map_msgs/OccupancyGridUpdate.h>
#include <message_filters/subscriber.h>
#include <message_filters/time_synchronizer.h>
#include <nav_msgs/GetMap.h>
#include <nav_msgs/GridCells.h>
#include <nav_msgs/OccupancyGrid.h>
#include <nodelet/nodelet.h>
#include <pluginlib/class_list_macros.hpp>
#include <ros/ros.h>
#include <sensor_msgs/PointCloud2.h>
#include <std_srvs/Trigger.h>
#include <visualization_msgs/MarkerArray.h>

#include "trinocular_nbv/LocalMap.h"
#include "trinocular_nbv/SaveMap.h"
#include "trinocular_nbv/core/local_map.h"
#include "trinocular_nbv/core/map_files.h"
#include "trinocular_nbv/core/occupancy_mapper.h"
#include "trinocular_nbv/core/voxel_mapper.h"
#include "trinocular_nbv/ros/callback_guard.h"
#include "trinocular_nbv/ros/config_loaders.h"
#include "trinocular_nbv/ros/conversions.h"
#include "trinocular_nbv/ros/input_health.h"
#include "trinocular_nbv/ros/map_conversions.h"

namespace trinocular_nbv
{

class MappingNodelet : public nodelet::Nodelet
{
  using Grid = nav_msgs::OccupancyGrid;

public:
  // Stops every source of callbacks before any member goes: each shutdown waits for its running callback,
  // and a running pair callback, service or connect callback uses the mappers and the other publishers.
  ~MappingNodelet() override
  {
    local_map_sub_.unsubscribe();
    report_sub_.unsubscribe();
    diagnostics_timer_.stop();
    clock_wait_timer_.stop();
    for (ros::ServiceServer* server : {&static_map_srv_, &save_srv_, &reset_srv_})
      server->shutdown();
    for (ros::Publisher* pub : {&boundary_pub_, &boundary_markers_pub_, &voxels_pub_, &cloud_pub_})
      pub->shutdown();
  }

private:
  void onInit() override
  {
    guard_ = std::make_unique<CallbackGuard>(getName());
    ros::NodeHandle& nh = getNodeHandle();
    ros::NodeHandle& pnh = getPrivateNodeHandle();
    int queue_size = 10;
    int max_points = static_cast<int>(max_points_);
    try
    {
      occupancy_ = std::make_unique<OccupancyMapper>(loadOccupancyMapperConfig(pnh));
      voxels_ = std::make_unique<VoxelMapper>(loadVoxelMapperConfig(ros::NodeHandle(pnh, "voxel")));
      pnh.param("map_frame", map_frame_, map_frame_);
      pnh.param("map_basename", map_basename_, map_basename_);
      pnh.param("publish_voxels", publish_voxels_, publish_voxels_);
      pnh.param("queue_size", queue_size, queue_size);
      pnh.param("max_points", max_points, max_points);
      if (map_frame_.empty() || map_frame_[0] == '/')
        throw std::invalid_argument("~map_frame must be a frame id without a leading '/'");
      if (!isSafeMapBasename(map_basename_))
        throw std::invalid_argument("~map_basename '" + map_basename_ + "' must hold only [A-Za-z0-9_./-], no '..'");
      if (queue_size < 1)
        throw std::invalid_argument("~queue_size must be at least 1");
      if (max_points < 1)
        throw std::invalid_argument("~max_points must be at least 1");
      max_points_ = static_cast<std::size_t>(max_points);
    }
    catch (const std::exception& e)
    {
      NODELET_FATAL("mapping not started: %s", e.what());
      return;
    }
    const OccupancyMapperConfig& c = occupancy_->config();
    NODELET_INFO(
        "mapping in '%s': grid %.3f m cells, +-%.1f m growing to at most +-%.1f m, obstacles %.2f..%.2f m, "
        "range %.1f m; voxels %.3f m%s",
        map_frame_.c_str(), c.resolution_m, c.initial_half_extent_m, c.max_half_extent_m, c.min_obstacle_height_m,
        c.max_obstacle_height_m, c.max_range_m, voxels_->resolution(), publish_voxels_ ? "" : " (not published)");

    updater_ = std::make_unique<diagnostic_updater::Updater>(nh, pnh, getName());
    updater_->setHardwareID("mapping");
    updater_->add("mapping", this, &MappingNodelet::diagnose);
    updater_->add("callbacks", guard_.get(), &CallbackGuard::report);
    // force_update, not update: update() waits for the clock to pass its last deadline, which stalls the
    // diagnostics for as long as simulated time went back (a rosbag --loop).
    diagnostics_timer_ =
        nh.createWallTimer(ros::WallDuration(1.0), [this](const ros::WallTimerEvent&) { updater_->force_update(); });

    // Connect callbacks wait for this lock, so they never see a publisher that is not yet assigned.
    std::lock_guard<std::mutex> lock(map_mutex_);
    map_pub_ = nh.advertise<Grid>("map", 1, true);
    metadata_pub_ = nh.advertise<nav_msgs::MapMetaData>("map_metadata", 1, true);
    updates_pub_ = nh.advertise<map_msgs::OccupancyGridUpdate>("map_updates", 10);
    // The optional outputs are built only for subscribers; a new subscriber gets the current state at once.
    const ros::SubscriberStatusCallback boundary_connect = [this](const ros::SingleSubscriberPublisher&)
    {
      std::lock_guard<std::mutex> lock(map_mutex_);
      publishBoundaryLocked();
    };
    boundary_pub_ = nh.advertise<nav_msgs::GridCells>("occlusion_boundary", 1, boundary_connect);
    boundary_markers_pub_ = nh.advertise<visualization_msgs::Marker>("occlusion_boundary_markers", 1, boundary_connect);
    if (publish_voxels_)
    {
      const ros::SubscriberStatusCallback voxels_connect = [this](const ros::SingleSubscriberPublisher&)
      {
        std::lock_guard<std::mutex> lock(map_mutex_);
        publishVoxelsLocked();
      };
      voxels_pub_ = nh.advertise<visualization_msgs::MarkerArray>("octomap_voxels", 1, voxels_connect);
      cloud_pub_ = nh.advertise<sensor_msgs::PointCloud2>("octomap_cloud", 1, voxels_connect);
    }
    static_map_srv_ = nh.advertiseService("static_map", &MappingNodelet::staticMap, this);
    save_srv_ = pnh.advertiseService("save_map", &MappingNodelet::saveMap, this);
    reset_srv_ = pnh.advertiseService("reset_map", &MappingNodelet::resetMap, this);
    resetLocked();
    // Simulated time before any /clock: the empty map waits for the clock, as a map stamped 0 would predate
    // every local map and make every reader think the mapper was reset.
    if (map_load_time_.isZero())
      clock_wait_timer_ = nh.createWallTimer(ros::WallDuration(0.1), [this](const ros::WallTimerEvent&) {
        if (ros::Time::now().isZero())
          return;
        std::lock_guard<std::mutex> lock(map_mutex_);
        if (map_load_time_.isZero())
        {
          map_load_time_ = ros::Time::now();
          publishLocked(map_load_time_);
        }
        clock_wait_timer_.stop();
      });

    // Not lazy: the map must grow whether or not anyone listens.
    local_map_sub_.subscribe(nh, "local_map", queue_size);
    report_sub_.subscribe(nh, "registration_report", queue_size);
    sync_ = std::make_unique<message_filters::TimeSynchronizer<LocalMap, RegistrationReport>>(
        local_map_sub_, report_sub_, static_cast<std::uint32_t>(queue_size));
    sync_->registerCallback(&MappingNodelet::guardedPairCallback, this);
  }

  // message_filters' synchronizers take member functions, not callables of two arguments.
  void guardedPairCallback(const LocalMap::ConstPtr& local_map, const RegistrationReport::ConstPtr& report)
  {
    guard_->run("local_map + registration_report", [&] { pairCallback(local_map, report); });
  }

  void pairCallback(const LocalMap::ConstPtr& local_map, const RegistrationReport::ConstPtr& report)
  {
    std::string error;
    try
    {
      error = process(*local_map, *report);
    }
    catch (const std::exception& e)
    {
      error = std::string("exception: ") + e.what();
    }
    if (!error.empty())
    {
      NODELET_ERROR_THROTTLE(2.0, "dropped local map at %.3f: %s", local_map->header.stamp.toSec(), error.c_str());
      health_.drop(error);
    }
  }

  // Returns an empty string when the pair was handled (inserted, rejected by the localization, or empty),
  // else why it was dropped as bad input.
  std::string process(const LocalMap& local_map, const RegistrationReport& report)
  {
    const auto start = std::chrono::steady_clock::now();
    const std::string invalid = validateLocalMap(local_map, max_points_);
    if (!invalid.empty())
      return "bad local map: " + invalid;
    const std::string bad_report = validateRegistrationReport(report, map_frame_);
    if (!bad_report.empty())
      return "bad registration report: " + bad_report;
    const ros::Time stamp = local_map.header.stamp;

    std::lock_guard<std::mutex> lock(map_mutex_);
    resetIfTimeWentBackLocked(stamp);
    if (stamp == last_inserted_stamp_)
      return "duplicate local map: its stamp equals the last inserted one";
    if (!report.accepted)
    {
      NODELET_INFO("local map at %.3f not inserted: %s", stamp.toSec(), report.reason.c_str());
      ++rejected_maps_;
      return "";
    }
    std::vector<MapFrame> frames;
    std::size_t non_finite = 0;
    fromMsg(local_map, &frames, &non_finite);
    std::size_t points = 0;
    for (const MapFrame& frame : frames)
      points += frame.points_map.size();
    if (points == 0)
    {
      // An empty sweep carries no evidence; inserting its origins alone could still grow the grid.
      NODELET_WARN_THROTTLE(2.0, "local map at %.3f has no finite point (%zu NaN or infinite): nothing inserted",
                            stamp.toSec(), non_finite);
      health_.drop("empty local map: no finite point");
      return "";
    }
    if (non_finite > 0)
      NODELET_WARN_THROTTLE(2.0, "local map at %.3f: dropped %zu NaN or infinite points, inserting the other %zu",
                            stamp.toSec(), non_finite, points);

    std::vector<MapFrame> frames_map = transformFrames(frames, toPose2D(report.pose.pose));
    const std::size_t blind_points = occupancy_->dropBlindPoints(&frames_map);
    if (blind_points > 0)
      NODELET_DEBUG("local map at %.3f: dropped %zu points behind surfaces within blind_range_m", stamp.toSec(),
                    blind_points);
    const std::size_t grid_frames = occupancy_->insert(frames_map);
    const InsertStats voxel_stats = voxels_->insert(frames_map);
    if (grid_frames < frames_map.size() || voxel_stats.frames_skipped > 0 || voxel_stats.skipped_far > 0)
      NODELET_WARN_THROTTLE(2.0,
                            "local map at %.3f: skipped %zu of %zu frames in the grid (origin beyond "
                            "max_half_extent_m - max_range_m), %zu frames and %zu far points in the voxels",
                            stamp.toSec(), frames_map.size() - grid_frames, frames_map.size(),
                            voxel_stats.frames_skipped, voxel_stats.skipped_far);
    if (grid_frames == 0 && voxel_stats.frames_inserted == 0)
      return "local map beyond the maps' extent: every sensor origin lies farther out than max_half_extent_m - "
             "max_range_m and voxel/max_coordinate_m";
    last_inserted_stamp_ = stamp;
    ++inserted_maps_;
    health_.accept();
    publishLocked(stamp);
    last_insert_ms_ = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
    return "";
  }

  // A rosbag --loop or a restarted simulation sends time back; the maps then hold observations "from the
  // future", which the new run would be registered against. Start over. Only a simulated clock is watched:
  // the wall clock may be stepped back by NTP, which must not wipe a map.
  void resetIfTimeWentBackLocked(const ros::Time& stamp)
  {
    const ros::Time now = ros::Time::now();
    const bool stamp_back = !last_inserted_stamp_.isZero() && stamp < last_inserted_stamp_;
    const bool clock_back = ros::Time::isSimTime() && now < last_clock_;
    last_clock_ = now;
    if (!stamp_back && !clock_back)
      return;
    if (stamp_back)
      NODELET_WARN(
          "time went backwards: a local map stamped %.3f s, before the last inserted one (%.3f s); "
          "maps reset",
          stamp.toSec(), last_inserted_stamp_.toSec());
    else
      NODELET_WARN("time went backwards: the clock jumped back to %.3f s; maps reset", now.toSec());
    ++time_resets_;
    resetLocked();
  }

  void resetLocked()
  {
    occupancy_->reset();
    voxels_->reset();
    last_inserted_stamp_ = ros::Time();
    map_load_time_ = ros::Time::now();
    if (!map_load_time_.isZero())
      publishLocked(map_load_time_);
  }

  // Publishes the grid, its metadata and, when the geometry is unchanged, the changed cells; then the
  // optional outputs. map_mutex_ held.
  void publishLocked(const ros::Time& stamp)
  {
    auto grid = boost::make_shared<Grid>();
    grid->header.frame_id = map_frame_;
    grid->header.stamp = stamp;
    toMsg(*occupancy_, grid.get());
    grid->info.map_load_time = map_load_time_;
    if (last_grid_)
    {
      auto update = boost::make_shared<map_msgs::OccupancyGridUpdate>();
      // After the grid grew (or a reset shrank it) no update can express the change: only `map` is sent.
      if (changedCells(*last_grid_, *grid, update.get()) && update->width > 0)
      {
        update->header = grid->header;
        updates_pub_.publish(update);
      }
    }
    cell_counts_ = {0, 0, 0};
    for (const int8_t v : grid->data)
      ++cell_counts_[v < 0 ? 0 : (v == 0 ? 1 : 2)];
    boundary_cells_ = occupancy_->occlusionBoundary();
    voxel_count_ = voxels_->occupiedCount();
    metadata_pub_.publish(boost::make_shared<nav_msgs::MapMetaData>(grid->info));
    map_pub_.publish(grid);
    last_grid_ = grid;  // read only from here on (zero copy: subscribers may hold the same object)
    publishBoundaryLocked();
    publishVoxelsLocked();
  }

  void publishBoundaryLocked()
  {
    if (!last_grid_ || (boundary_pub_.getNumSubscribers() == 0 && boundary_markers_pub_.getNumSubscribers() == 0))
      return;
    auto cells = boost::make_shared<nav_msgs::GridCells>();
    cells->header = last_grid_->header;
    toGridCells(*occupancy_, boundary_cells_, cells.get());
    if (boundary_markers_pub_.getNumSubscribers() > 0)
    {
      auto marker = boost::make_shared<visualization_msgs::Marker>();
      marker->header = cells->header;
      marker->ns = "occlusion_boundary";
      toCellMarker(*cells, marker.get());
      boundary_markers_pub_.publish(marker);
    }
    if (boundary_pub_.getNumSubscribers() > 0)
      boundary_pub_.publish(cells);
  }

  void publishVoxelsLocked()
  {
    if (!publish_voxels_ || !last_grid_ ||
        (voxels_pub_.getNumSubscribers() == 0 && cloud_pub_.getNumSubscribers() == 0))
      return;
    const std::vector<Eigen::Vector3f> centres = voxels_->occupiedVoxelCentres();
    if (voxels_pub_.getNumSubscribers() > 0)
    {
      auto markers = boost::make_shared<visualization_msgs::MarkerArray>();
      markers->markers.resize(1);
      visualization_msgs::Marker& marker = markers->markers[0];
      marker.header = last_grid_->header;
      marker.ns = "occupied_voxels";
      toVoxelMarker(centres, voxels_->resolution(), &marker);
      voxels_pub_.publish(markers);
    }
    if (cloud_pub_.getNumSubscribers() > 0)
    {
      auto cloud = boost::make_shared<sensor_msgs::PointCloud2>();
      cloud->header = last_grid_->header;
      toPointCloud2(centres, cloud.get());
      cloud_pub_.publish(cloud);
    }
  }

  bool staticMap(nav_msgs::GetMap::Request&, nav_msgs::GetMap::Response& res)
  {
    std::lock_guard<std::mutex> lock(map_mutex_);
    res.map = *last_grid_;
    return true;
  }

  bool saveMap(SaveMap::Request& req, SaveMap::Response& res)
  {
    const std::string basename = req.basename.empty() ? map_basename_ : req.basename;
    std::string error;
    std::lock_guard<std::mutex> lock(map_mutex_);
    res.success = occupancy_->save(basename, &error) && voxels_->save(basename + ".bt", &error);
    if (res.success)
    {
      res.message = "saved " + basename + ".yaml, " + basename + ".pgm and " + basename + ".bt";
      NODELET_INFO("%s", res.message.c_str());
    }
    else
    {
      res.message = "map not saved: " + error;
      NODELET_ERROR("%s", res.message.c_str());
    }
    return true;
  }

  bool resetMap(std_srvs::Trigger::Request&, std_srvs::Trigger::Response& res)
  {
    std::lock_guard<std::mutex> lock(map_mutex_);
    resetLocked();
    NODELET_INFO("maps reset on request");
    res.success = true;
    res.message = "maps reset";
    return true;
  }

  void diagnose(diagnostic_updater::DiagnosticStatusWrapper& status)
  {
    status.summary(diagnostic_msgs::DiagnosticStatus::OK, "mapping");
    health_.report(&status);
    std::lock_guard<std::mutex> lock(map_mutex_);
    status.add("inserted local maps", inserted_maps_);
    status.add("rejected by the localization", rejected_maps_);
    status.add("resets for time going backwards", time_resets_);
    status.add("grid width [cells]", occupancy_->width());
    status.add("grid height [cells]", occupancy_->height());
    status.add("unseen cells", cell_counts_[0]);
    status.add("empty cells", cell_counts_[1]);
    status.add("occupied cells", cell_counts_[2]);
    status.add("occlusion boundary cells", boundary_cells_.size());
    status.add("occupied voxels", voxel_count_);
    status.add("last insertion [ms]", last_insert_ms_);
  }

  // Configuration, fixed after onInit.
  std::string map_frame_ = "map";
  std::string map_basename_ = "map";
  bool publish_voxels_ = true;
  std::size_t max_points_ = 2000000;

  // Threading: the synchronizer calls pairCallback for one pair at a time; services, connect callbacks and
  // the diagnostics timer run on other threads. map_mutex_ guards the mappers and everything below it.
  std::mutex map_mutex_;
  std::unique_ptr<OccupancyMapper> occupancy_;
  std::unique_ptr<VoxelMapper> voxels_;
  boost::shared_ptr<const Grid> last_grid_;
  ros::Time last_inserted_stamp_, last_clock_, map_load_time_;
  std::array<std::size_t, 3> cell_counts_{};  ///< unseen, empty, occupied
  std::vector<std::pair<int, int>> boundary_cells_;
  std::size_t voxel_count_ = 0;
  std::uint64_t inserted_maps_ = 0, rejected_maps_ = 0, time_resets_ = 0;
  double last_insert_ms_ = 0.0;
  InputHealth health_;

  ros::Publisher map_pub_, metadata_pub_, updates_pub_, boundary_pub_, boundary_markers_pub_, voxels_pub_, cloud_pub_;
  ros::ServiceServer static_map_srv_, save_srv_, reset_srv_;
  std::unique_ptr<CallbackGuard> guard_;  // exceptions stop at the nodelet boundary
  std::unique_ptr<diagnostic_updater::Updater> updater_;
  ros::WallTimer diagnostics_timer_, clock_wait_timer_;
  message_filters::Subscriber<LocalMap> local_map_sub_;
  message_filters::Subscriber<RegistrationReport> report_sub_;
  std::unique_ptr<message_filters::TimeSynchronizer<LocalMap, RegistrationReport>> sync_;
};

}  // namespace trinocular_nbv

PLUGINLIB_EXPORT_CLASS(trinocular_nbv::MappingNodelet, nodelet::Nodelet)
