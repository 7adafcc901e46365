// Test-only nodelets for the load rostest, loaded into the manager beside the triangulation.
//
// frame_injector: keeps the first synchronized stereo set from valid/{left,right}/{image_raw,camera_info} (the
// simulator's, which then stops rendering for want of subscribers, leaving the cores to the load) and
// republishes it on trinocular/... at the rate last received on ~rate_hz (0 stops), each time with a fresh
// stamp; ~injected counts the sets published.
// slow_consumer: a downstream subscriber of trinocular/points that takes ~delay_s per cloud; ~received counts
// them. Neither guards its callbacks: they are fixtures, and a failure in them should fail the test.
#include <deque>
#include <memory>
#include <mutex>

#include <message_filters/subscriber.h>
#include <message_filters/time_synchronizer.h>
#include <nodelet/nodelet.h>
#include <pluginlib/class_list_macros.hpp>
#include <ros/ros.h>
#include <sensor_msgs/CameraInfo.h>
#include <sensor_msgs/Image.h>
#include <sensor_msgs/PointCloud2.h>
#include <std_msgs/Float64.h>
#include <std_msgs/UInt64.h>

namespace trinocular_nbv_test
{

class FrameInjectorNodelet : public nodelet::Nodelet
{
  using Image = sensor_msgs::Image;
  using CameraInfo = sensor_msgs::CameraInfo;

  void onInit() override
  {
    ros::NodeHandle& nh = getNodeHandle();
    ros::NodeHandle& pnh = getPrivateNodeHandle();
    left_pub_ = nh.advertise<Image>("trinocular/left/image_raw", 1);
    left_info_pub_ = nh.advertise<CameraInfo>("trinocular/left/camera_info", 1);
    right_pub_ = nh.advertise<Image>("trinocular/right/image_raw", 1);
    right_info_pub_ = nh.advertise<CameraInfo>("trinocular/right/camera_info", 1);
    injected_pub_ = pnh.advertise<std_msgs::UInt64>("injected", 10);
    left_sub_.subscribe(nh, "valid/left/image_raw", 1);
    left_info_sub_.subscribe(nh, "valid/left/camera_info", 1);
    right_sub_.subscribe(nh, "valid/right/image_raw", 1);
    right_info_sub_.subscribe(nh, "valid/right/camera_info", 1);
    sync_ = std::make_unique<message_filters::TimeSynchronizer<Image, CameraInfo, Image, CameraInfo>>(
        left_sub_, left_info_sub_, right_sub_, right_info_sub_, 5);
    sync_->registerCallback(&FrameInjectorNodelet::onValidSet, this);
    rate_sub_ = pnh.subscribe("rate_hz", 1, &FrameInjectorNodelet::onRate, this);
  }

  void onValidSet(const Image::ConstPtr& left, const CameraInfo::ConstPtr& left_info, const Image::ConstPtr& right,
                  const CameraInfo::ConstPtr& right_info)
  {
    std::lock_guard<std::mutex> lock(mutex_);
    left_ = left;
    left_info_ = left_info;
    right_ = right;
    right_info_ = right_info;
  }

  void onRate(const std_msgs::Float64::ConstPtr& msg)
  {
    timer_.stop();
    if (msg->data > 0.0)
      timer_ = getNodeHandle().createWallTimer(ros::WallDuration(1.0 / msg->data),
                                               [this](const ros::WallTimerEvent&) { inject(); });
  }

  void inject()
  {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      if (!left_)
        return;
    }
    if (left_sub_.getSubscriber())
    {
      left_sub_.unsubscribe();
      right_sub_.unsubscribe();
      left_info_sub_.unsubscribe();
      right_info_sub_.unsubscribe();
    }
    Copy& copy = freeCopy();
    const ros::Time stamp = ros::Time::now();
    copy.left->header.stamp = copy.right->header.stamp = stamp;
    copy.left_info->header.stamp = copy.right_info->header.stamp = stamp;
    left_info_pub_.publish(copy.left_info);
    right_info_pub_.publish(copy.right_info);
    right_pub_.publish(copy.right);
    left_pub_.publish(copy.left);
    auto count = boost::make_shared<std_msgs::UInt64>();
    count->data = ++injected_;
    injected_pub_.publish(count);
  }

  struct Copy
  {
    Image::Ptr left, right;
    CameraInfo::Ptr left_info, right_info;
  };

  // A copy no subscriber holds any more may be restamped and sent again: the load costs the injector no
  // allocation or copy of images once the pool covers the messages in flight.
  Copy& freeCopy()
  {
    for (Copy& c : copies_)
      if (c.left.use_count() == 1 && c.right.use_count() == 1 && c.left_info.use_count() == 1 &&
          c.right_info.use_count() == 1)
        return c;
    std::lock_guard<std::mutex> lock(mutex_);
    copies_.push_back({ boost::make_shared<Image>(*left_), boost::make_shared<Image>(*right_),
                        boost::make_shared<CameraInfo>(*left_info_), boost::make_shared<CameraInfo>(*right_info_) });
    return copies_.back();
  }

  std::mutex mutex_;
  Image::ConstPtr left_, right_;
  CameraInfo::ConstPtr left_info_, right_info_;
  std::deque<Copy> copies_;  // a deque: references to its elements stay valid as it grows
  std::uint64_t injected_ = 0;
  ros::Publisher left_pub_, left_info_pub_, right_pub_, right_info_pub_, injected_pub_;
  message_filters::Subscriber<Image> left_sub_, right_sub_;
  message_filters::Subscriber<CameraInfo> left_info_sub_, right_info_sub_;
  std::unique_ptr<message_filters::TimeSynchronizer<Image, CameraInfo, Image, CameraInfo>> sync_;
  ros::Subscriber rate_sub_;
  ros::WallTimer timer_;
};

class SlowConsumerNodelet : public nodelet::Nodelet
{
  void onInit() override
  {
    getPrivateNodeHandle().param("delay_s", delay_s_, delay_s_);
    received_pub_ = getPrivateNodeHandle().advertise<std_msgs::UInt64>("received", 10);
    points_sub_ = getNodeHandle().subscribe("trinocular/points", 1, &SlowConsumerNodelet::onCloud, this);
  }

  void onCloud(const sensor_msgs::PointCloud2::ConstPtr&)
  {
    ros::WallDuration(delay_s_).sleep();
    auto count = boost::make_shared<std_msgs::UInt64>();
    count->data = ++received_;
    received_pub_.publish(count);
  }

  double delay_s_ = 0.5;
  std::uint64_t received_ = 0;
  ros::Publisher received_pub_;
  ros::Subscriber points_sub_;
};

}  // namespace trinocular_nbv_test

PLUGINLIB_EXPORT_CLASS(trinocular_nbv_test::FrameInjectorNodelet, nodelet::Nodelet)
PLUGINLIB_EXPORT_CLASS(trinocular_nbv_test::SlowConsumerNodelet, nodelet::Nodelet)
