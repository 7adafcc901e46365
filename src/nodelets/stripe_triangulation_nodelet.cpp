// Stripe triangulation nodelet: synchronized stereo images + camera_info and the projector's calibration
// in, the triangulated cloud (left optical frame) out.
#include <algorithm>
#include <chrono>
#include <future>
#include <memory>
#include <mutex>

#include <diagnostic_updater/diagnostic_updater.h>
#include <diagnostic_updater/publisher.h>
#include <message_filters/subscriber.h>
#include <message_filters/sync_policies/approximate_time.h>
#include <message_filters/sync_policies/exact_time.h>
#include <message_filters/synchronizer.h>
#include <nodelet/nodelet.h>
#include <pluginlib/class_list_macros.hpp>
#include <ros/ros.h>

#include "trinocular_nbv/core/stripe_triangulator.h"
#include "trinocular_nbv/ros/callback_guard.h"
#include "trinocular_nbv/ros/config_loaders.h"
#include "trinocular_nbv/ros/conversions.h"
#include "trinocular_nbv/ros/input_health.h"
#include "trinocular_nbv/ros/latest_only_worker.h"

namespace trinocular_nbv
{

class StripeTriangulationNodelet : public nodelet::Nodelet
{
  using Image = sensor_msgs::Image;
  using CameraInfo = sensor_msgs::CameraInfo;
  using ExactPolicy = message_filters::sync_policies::ExactTime<Image, CameraInfo, Image, CameraInfo>;
  using ApproximatePolicy = message_filters::sync_policies::ApproximateTime<Image, CameraInfo, Image, CameraInfo>;
  using SteadyClock = std::chrono::steady_clock;

  struct StereoSet
  {
    Image::ConstPtr left, right;
    CameraInfo::ConstPtr left_info, right_info;
    SteadyClock::time_point received;
  };

public:
  ~StripeTriangulationNodelet() override
  {
    // The handling under way still needs the members.
    if (worker_)
      worker_->stop();
  }

private:

  void onInit() override
  {
    guard_ = std::make_unique<CallbackGuard>(getName());
    ros::NodeHandle& nh = getNodeHandle();
    ros::NodeHandle& pnh = getPrivateNodeHandle();
    try
    {
      detector_ = std::make_unique<StripeDetector>(loadStripeDetectorConfig(pnh));
      triangulator_config_ = loadStripeTriangulatorConfig(pnh);
      pnh.param("queue_size", queue_size_, queue_size_);
      pnh.param("approximate_sync", approximate_sync_, approximate_sync_);
      pnh.param("max_pair_offset_s", max_pair_offset_s_, max_pair_offset_s_);
      pnh.param("max_saturated_fraction", max_saturated_fraction_, max_saturated_fraction_);
      pnh.param("lazy", lazy_, lazy_);
      if (queue_size_ < 1)
        throw std::invalid_argument("~queue_size must be at least 1");
      if (!(max_pair_offset_s_ >= 0.0))
        throw std::invalid_argument("~max_pair_offset_s must be >= 0");
      if (!(max_saturated_fraction_ > 0.0 && max_saturated_fraction_ <= 1.0))
        throw std::invalid_argument("~max_saturated_fraction must be within (0, 1]");
    }
    catch (const std::exception& e)
    {
      NODELET_FATAL("stripe triangulation not started: %s", e.what());
      return;
    }

    worker_ = std::make_unique<LatestOnlyWorker<StereoSet>>(
        [this](StereoSet& set) { guard_->run("stereo pair", [&] { processSet(set); }); });
    if (approximate_sync_)
    {
      approximate_sync_ptr_ = std::make_unique<message_filters::Synchronizer<ApproximatePolicy>>(
          ApproximatePolicy(queue_size_), left_image_sub_, left_info_sub_, right_image_sub_, right_info_sub_);
      approximate_sync_ptr_->registerCallback(&StripeTriangulationNodelet::guardedPairCallback, this);
    }
    else
    {
      exact_sync_ = std::make_unique<message_filters::Synchronizer<ExactPolicy>>(
          ExactPolicy(queue_size_), left_image_sub_, left_info_sub_, right_image_sub_, right_info_sub_);
      exact_sync_->registerCallback(&StripeTriangulationNodelet::guardedPairCallback, this);
    }
    // Counts left images so that pairs the synchronizer never completes show in the diagnostics.
    left_image_sub_.registerCallback(boost::function<void(const Image::ConstPtr&)>(
        guard_->member("left image count", &StripeTriangulationNodelet::countLeftImage, this)));
    projector_sub_ = nh.subscribe<ProjectorInfo>("trinocular/projector_info", 1,
                                                 guard_->member("trinocular/projector_info",
                                                                &StripeTriangulationNodelet::projectorCallback, this));

    updater_ = std::make_unique<diagnostic_updater::Updater>(nh, pnh, getName());
    updater_->setHardwareID("trinocular_sensor");
    updater_->add("stripe triangulation", this, &StripeTriangulationNodelet::diagnose);
    updater_->add("callbacks", guard_.get(), &CallbackGuard::report);
    rate_ = std::make_unique<diagnostic_updater::FrequencyStatus>(
        diagnostic_updater::FrequencyStatusParam(&min_rate_hz_, &max_rate_hz_, 0.5, 10));
    updater_->add(*rate_);
    diagnostics_timer_ =
        nh.createWallTimer(ros::WallDuration(1.0), [this](const ros::WallTimerEvent&) { updater_->update(); });

    // Advertise last, under the lock the connect callback takes.
    const ros::SubscriberStatusCallback connect = [this](const ros::SingleSubscriberPublisher&) { connectCallback(); };
    std::lock_guard<std::mutex> lock(connect_mutex_);
    points_pub_ = nh.advertise<sensor_msgs::PointCloud2>("trinocular/points", 2, connect, connect);
    if (!lazy_)
      subscribeInputs();
  }

  // Subscribes to the images only while someone listens to the cloud (when ~lazy).
  void connectCallback()
  {
    std::lock_guard<std::mutex> lock(connect_mutex_);
    if (!lazy_)
      return;
    if (points_pub_.getNumSubscribers() == 0)
    {
      left_image_sub_.unsubscribe();
      left_info_sub_.unsubscribe();
      right_image_sub_.unsubscribe();
      right_info_sub_.unsubscribe();
    }
    else if (!left_image_sub_.getSubscriber())
    {
      subscribeInputs();
    }
  }

  // The callbacks only hand pairs to the worker, so these queues drain at once; a pair is dropped (and counted)
  // by the worker, not silently here.
  void subscribeInputs()
  {
    ros::NodeHandle& nh = getNodeHandle();
    left_image_sub_.subscribe(nh, "trinocular/left/image_raw", queue_size_);
    left_info_sub_.subscribe(nh, "trinocular/left/camera_info", queue_size_);
    right_image_sub_.subscribe(nh, "trinocular/right/image_raw", queue_size_);
    right_info_sub_.subscribe(nh, "trinocular/right/camera_info", queue_size_);
  }

  void countLeftImage(const Image::ConstPtr&)
  {
    std::lock_guard<std::mutex> lock(stats_mutex_);
    ++left_images_;
  }

  void projectorCallback(const ProjectorInfo::ConstPtr& msg)
  {
    ProjectorCalibration projector;
    std::string error;
    if (!fromMsg(*msg, &projector, &error))
    {
      NODELET_ERROR_THROTTLE(5.0, "ignoring %s", error.c_str());
      health_.drop("projector_info: " + error);
      return;
    }
    std::lock_guard<std::mutex> lock(calibration_mutex_);
    projector_ = std::make_unique<ProjectorCalibration>(std::move(projector));
    triangulator_.reset();
  }

  // message_filters' synchronizers take member functions, not callables of four arguments.
  void guardedPairCallback(const Image::ConstPtr& left, const CameraInfo::ConstPtr& left_info,
                           const Image::ConstPtr& right, const CameraInfo::ConstPtr& right_info)
  {
    guard_->run("stereo pair", [&] { pairCallback(left, left_info, right, right_info); });
  }

  // Hands the pair to the worker: the manager's thread returns at once, and a pair the worker has not
  // started when a newer one arrives is dropped, never queued.
  void pairCallback(const Image::ConstPtr& left, const CameraInfo::ConstPtr& left_info, const Image::ConstPtr& right,
                    const CameraInfo::ConstPtr& right_info)
  {
    if (worker_->offer({ left, right, left_info, right_info, SteadyClock::now() }))
      health_.drop("superseded: a newer pair arrived before this one was processed (input faster than triangulation)");
  }

  void processSet(const StereoSet& set)
  {
    std::string error;
    try
    {
      error = process(*set.left, *set.left_info, *set.right, *set.right_info);
    }
    catch (const std::exception& e)
    {
      error = std::string("exception: ") + e.what();
    }
    if (!error.empty())
    {
      NODELET_ERROR_THROTTLE(2.0, "dropped stereo pair at %.3f: %s", set.left->header.stamp.toSec(), error.c_str());
      health_.drop(error);
      return;
    }
    const double latency_ms = std::chrono::duration<double, std::milli>(SteadyClock::now() - set.received).count();
    std::lock_guard<std::mutex> lock(stats_mutex_);
    max_latency_ms_ = std::max(max_latency_ms_, latency_ms);
  }

  // Returns an empty string after publishing a cloud, else why the pair was dropped.
  std::string process(const Image& left, const CameraInfo& left_info, const Image& right, const CameraInfo& right_info)
  {
    const std::string invalid = validateStereoPair(left, left_info, right, right_info, max_pair_offset_s_);
    if (!invalid.empty())
      return invalid;

    std::shared_ptr<const StripeTriangulator> triangulator;
    const std::string calibration_error = triangulatorFor(left_info, right_info, &triangulator);
    if (!calibration_error.empty())
      return calibration_error;

    cv::Mat left_grey, right_grey;
    toGrey(left, &left_grey);
    toGrey(right, &right_grey);
    for (const cv::Mat* grey : {&left_grey, &right_grey})
    {
      const double threshold = grey->depth() == CV_16U ? 257.0 * detector_->config().saturation_grey
                                                       : detector_->config().saturation_grey;
      const double saturated = cv::countNonZero(*grey >= threshold) / static_cast<double>(grey->total());
      if (saturated > max_saturated_fraction_)
        return "saturated: " + std::to_string(static_cast<int>(100.0 * saturated)) + " % of the " +
               (grey == &left_grey ? std::string("left") : std::string("right")) + " image is saturated";
    }

    // Detection is most of the work and the images are independent: the right one runs on a second core.
    auto right_detection = std::async(std::launch::async, [&] { return detector_->detect(right_grey); });
    const std::vector<StripePeak> left_peaks = detector_->detect(left_grey);
    const std::vector<StripePeak> right_peaks = right_detection.get();
    std::vector<TriangulatedPoint> points;
    TriangulationStats stats;
    triangulator->triangulate(left_peaks, right_peaks, &points, &stats);
    {
      std::lock_guard<std::mutex> lock(stats_mutex_);
      last_stats_ = stats;
    }
    if (left_peaks.empty() || right_peaks.empty())
      return "no stripes: no stripe peak found in the " +
             (left_peaks.empty() ? std::string("left") : std::string("right")) + " image";
    if (points.empty())
      return "no stripes: " + std::to_string(left_peaks.size()) + " left and " + std::to_string(right_peaks.size()) +
             " right peaks gave no point (" + std::to_string(stats.candidate_pairs) + " candidate pairs, " +
             std::to_string(stats.rejected_pairs) + " rejected by the trinocular test)";

    auto cloud = boost::make_shared<sensor_msgs::PointCloud2>();
    toMsg(points, cloud.get());
    cloud->header = left.header;
    points_pub_.publish(cloud);
    rate_->tick();
    health_.accept();
    return "";
  }

  // The triangulator for this calibration, rebuilt only when camera_info or projector_info change.
  std::string triangulatorFor(const CameraInfo& left_info, const CameraInfo& right_info,
                              std::shared_ptr<const StripeTriangulator>* triangulator)
  {
    std::lock_guard<std::mutex> lock(calibration_mutex_);
    if (!projector_)
      return "calibration: no valid projector_info received on trinocular/projector_info yet";
    const bool same = triangulator_ && left_info.K == last_left_info_.K && left_info.D == last_left_info_.D &&
                      left_info.R == last_left_info_.R && left_info.P == last_left_info_.P &&
                      right_info.K == last_right_info_.K && right_info.D == last_right_info_.D &&
                      right_info.R == last_right_info_.R && right_info.P == last_right_info_.P &&
                      left_info.width == last_left_info_.width && left_info.height == last_left_info_.height;
    if (!same)
    {
      StereoCalibration stereo;
      std::string error;
      if (!fromMsg(left_info, right_info, &stereo, &error))
        return "calibration: " + error;
      triangulator_ = std::make_shared<const StripeTriangulator>(stereo, *projector_, triangulator_config_);
      last_left_info_ = left_info;
      last_right_info_ = right_info;
      NODELET_INFO("calibration: baseline %.4f m, f %.1f px, %zu stripes", stereo.baselineM(), stereo.P_left(0, 0),
                   projector_->stripe_columns_px.size());
    }
    *triangulator = triangulator_;
    return "";
  }

  void diagnose(diagnostic_updater::DiagnosticStatusWrapper& status)
  {
    status.summary(diagnostic_msgs::DiagnosticStatus::OK, "triangulating");
    // Every synchronized pair is offered to the worker.
    const LatestOnlyWorker<StereoSet>::Counts counts = worker_->counts();
    const std::uint64_t synchronized_pairs = counts.offered;
    std::lock_guard<std::mutex> lock(stats_mutex_);
    if (left_images_ > synchronized_pairs + static_cast<std::uint64_t>(queue_size_))
      status.mergeSummary(diagnostic_msgs::DiagnosticStatus::WARN,
                          "unsynchronized pairs: left images arrive without matching right image and camera_info");
    health_.report(&status);
    status.add("left peaks", last_stats_.left_peaks);
    status.add("right peaks", last_stats_.right_peaks);
    status.add("stripes found", last_stats_.stripes_found);
    status.add("points per frame", last_stats_.points);
    status.add("candidate pairs", last_stats_.candidate_pairs);
    status.add("rejected pairs", last_stats_.rejected_pairs);
    status.add("ambiguous peaks", last_stats_.ambiguous_peaks);
    status.add("isolated peaks", last_stats_.isolated_peaks);
    status.add("off-surface matches", last_stats_.off_surface);
    status.add("matches out of range", last_stats_.out_of_range);
    status.add("left images received", left_images_);
    status.add("synchronized pairs", synchronized_pairs);
    status.add("left images without a complete set", left_images_ - std::min(left_images_, synchronized_pairs));
    status.add("pairs triangulated or refused", counts.processed);
    status.add("pairs superseded (dropped under load)", counts.superseded);
    // From the pair's arrival to its cloud's publication: the wait for the worker included.
    status.addf("max latency since last report [ms]", "%.1f", max_latency_ms_);
    max_latency_ms_ = 0.0;
  }

  // Configuration, fixed after onInit.
  std::unique_ptr<StripeDetector> detector_;
  StripeTriangulatorConfig triangulator_config_;
  int queue_size_ = 5;
  bool approximate_sync_ = false;
  double max_pair_offset_s_ = 0.005;
  double max_saturated_fraction_ = 0.5;
  bool lazy_ = true;
  double min_rate_hz_ = 0.5, max_rate_hz_ = 100.0;

  // Threading: the manager may run the synchronizer and the projector callback in parallel threads.
  // calibration_mutex_ guards projector_, triangulator_ and the last camera_info; stats_mutex_ the
  // counters and the latency.
  std::mutex calibration_mutex_, stats_mutex_, connect_mutex_;
  std::unique_ptr<ProjectorCalibration> projector_;
  std::shared_ptr<const StripeTriangulator> triangulator_;
  CameraInfo last_left_info_, last_right_info_;
  TriangulationStats last_stats_;
  std::uint64_t left_images_ = 0;
  double max_latency_ms_ = 0.0;
  InputHealth health_;

  std::unique_ptr<CallbackGuard> guard_;  // exceptions stop at the nodelet boundary
  message_filters::Subscriber<Image> left_image_sub_, right_image_sub_;
  message_filters::Subscriber<CameraInfo> left_info_sub_, right_info_sub_;
  std::unique_ptr<message_filters::Synchronizer<ExactPolicy>> exact_sync_;
  std::unique_ptr<message_filters::Synchronizer<ApproximatePolicy>> approximate_sync_ptr_;
  ros::Subscriber projector_sub_;
  ros::Publisher points_pub_;
  std::unique_ptr<diagnostic_updater::Updater> updater_;
  std::unique_ptr<diagnostic_updater::FrequencyStatus> rate_;
  ros::WallTimer diagnostics_timer_;
  std::unique_ptr<LatestOnlyWorker<StereoSet>> worker_;  // triangulates off the manager's threads
};

}  // namespace trinocular_nbv

PLUGINLIB_EXPORT_CLASS(trinocular_nbv::StripeTriangulationNodelet, nodelet::Nodelet)
