// Test-only nodelet: reports the address of every message it receives on the configured topics, so a
// test can check that two probes in one manager got the very same object (no serialization on the hop).
#include <sstream>

#include <nodelet/nodelet.h>
#include <pluginlib/class_list_macros.hpp>
#include <ros/ros.h>
#include <sensor_msgs/CameraInfo.h>
#include <sensor_msgs/Image.h>
#include <sensor_msgs/PointCloud2.h>
#include <std_msgs/String.h>

namespace trinocular_nbv_test
{

class ZeroCopyProbeNodelet : public nodelet::Nodelet
{
  void onInit() override
  {
    ros::NodeHandle& nh = getNodeHandle();
    ros::NodeHandle& pnh = getPrivateNodeHandle();
    report_pub_ = pnh.advertise<std_msgs::String>("report", 100);
    subscribeAll<sensor_msgs::Image>(pnh, nh, "image_topics");
    subscribeAll<sensor_msgs::CameraInfo>(pnh, nh, "camera_info_topics");
    subscribeAll<sensor_msgs::PointCloud2>(pnh, nh, "cloud_topics");
  }

  template <typename M>
  void subscribeAll(ros::NodeHandle& pnh, ros::NodeHandle& nh, const std::string& param)
  {
    std::vector<std::string> topics;
    pnh.getParam(param, topics);
    for (const std::string& topic : topics)
      subscribers_.push_back(nh.subscribe<M>(topic, 10, [this, topic](const boost::shared_ptr<const M>& msg) {
        auto report = boost::make_shared<std_msgs::String>();
        std::ostringstream line;
        line << topic << ' ' << msg->header.stamp.toNSec() << ' ' << static_cast<const void*>(msg.get());
        report->data = line.str();
        report_pub_.publish(report);
      }));
  }

  ros::Publisher report_pub_;
  std::vector<ros::Subscriber> subscribers_;
};

}  // namespace trinocular_nbv_test

PLUGINLIB_EXPORT_CLASS(trinocular_nbv_test::ZeroCopyProbeNodelet, nodelet::Nodelet)
