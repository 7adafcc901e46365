#include <limits>

#include <gtest/gtest.h>

#include "trinocular_nbv/ros/conversions.h"

namespace trinocular_nbv
{
namespace
{
StereoCalibration makeStereo(double baseline_m)
{
  StereoCalibration s;
  CameraIntrinsics k;
  k.width_px = 640;
  k.height_px = 480;
  k.fx_px = k.fy_px = 686.2;
  k.cx_px = 319.5;
  k.cy_px = 239.5;
  s.left = s.right = k;
  s.P_left << 686.2, 0, 319.5, 0, 0, 686.2, 239.5, 0, 0, 0, 1, 0;
  s.P_right = s.P_left;
  s.P_right(0, 3) = -686.2 * baseline_m;
  return s;
}

void toInfos(const StereoCalibration& s, sensor_msgs::CameraInfo* left, sensor_msgs::CameraInfo* right)
{
  toMsg(s.left, s.R_left, s.P_left, left);
  toMsg(s.right, s.R_right, s.P_right, right);
}
}  // namespace

TEST(Conversions, StereoCalibrationRoundTrip)
{
  StereoCalibration s = makeStereo(0.12);
  s.left.distortion = {-0.1, 0.01, 0.001, -0.002, 0.0};
  sensor_msgs::CameraInfo left, right;
  toInfos(s, &left, &right);
  StereoCalibration back;
  std::string error;
  ASSERT_TRUE(fromMsg(left, right, &back, &error)) << error;
  EXPECT_NEAR(back.baselineM(), 0.12, 1e-12);
  EXPECT_EQ(back.left.distortion, s.left.distortion);
  EXPECT_TRUE(back.left.isDistorted());
  EXPECT_FALSE(back.right.isDistorted());
  EXPECT_TRUE(back.P_right.isApprox(s.P_right));
  EXPECT_EQ(back.left.width_px, 640);
}

TEST(Conversions, UnusableCameraInfoIsRefusedWithAReason)
{
  sensor_msgs::CameraInfo left, right;
  toInfos(makeStereo(0.12), &left, &right);
  std::string error;
  StereoCalibration out;

  auto zero_k = left;
  zero_k.K.fill(0.0);
  EXPECT_FALSE(fromMsg(zero_k, right, &out, &error));
  EXPECT_NE(error.find("K"), std::string::npos) << error;

  EXPECT_FALSE(fromMsg(sensor_msgs::CameraInfo(), sensor_msgs::CameraInfo(), &out, &error));

  sensor_msgs::CameraInfo zero_baseline_left, zero_baseline_right;
  toInfos(makeStereo(0.0), &zero_baseline_left, &zero_baseline_right);
  EXPECT_FALSE(fromMsg(zero_baseline_left, zero_baseline_right, &out, &error));
  EXPECT_NE(error.find("baseline"), std::string::npos) << error;

  auto nan = left;
  nan.P[2] = std::numeric_limits<double>::quiet_NaN();
  EXPECT_FALSE(fromMsg(nan, right, &out, &error));

  auto fisheye = left;
  fisheye.distortion_model = "equidistant";
  EXPECT_FALSE(fromMsg(fisheye, right, &out, &error));
}

TEST(Conversions, ProjectorRoundTripAndValidation)
{
  ProjectorCalibration p;
  p.width_px = 640;
  p.height_px = 480;
  p.P << 686.2, 0, 319.5, -686.2 * 0.036, 0, 686.2, 239.5, 0, 0, 0, 1, 0;
  p.stripe_columns_px = {10.0, 30.5, 51.0};
  ProjectorInfo msg;
  toMsg(p, &msg);
  ProjectorCalibration back;
  std::string error;
  ASSERT_TRUE(fromMsg(msg, &back, &error)) << error;
  EXPECT_TRUE(back.P.isApprox(p.P));
  EXPECT_EQ(back.stripe_columns_px, p.stripe_columns_px);

  auto unsorted = msg;
  unsorted.stripe_columns = {30.0, 10.0};
  EXPECT_FALSE(fromMsg(unsorted, &back, &error));
  auto no_stripes = msg;
  no_stripes.stripe_columns.clear();
  EXPECT_FALSE(fromMsg(no_stripes, &back, &error));
  EXPECT_FALSE(fromMsg(ProjectorInfo(), &back, &error));
}

TEST(Conversions, CloudRoundTrip)
{
  std::vector<TriangulatedPoint> points(3);
  for (int i = 0; i < 3; ++i)
  {
    points[i].point_m = Eigen::Vector3f(0.1f * i, -0.2f * i, 1.0f + i);
    points[i].stripe = static_cast<std::uint16_t>(5 + i);
    points[i].intensity = 50.0f + i;
  }
  sensor_msgs::PointCloud2 msg;
  toMsg(points, &msg);
  EXPECT_EQ(validateCloud(msg, 100), "");
  pcl::PointCloud<StripePointXYZ> cloud;
  fromMsg(msg, &cloud);
  ASSERT_EQ(cloud.size(), 3u);
  for (int i = 0; i < 3; ++i)
  {
    EXPECT_TRUE(cloud[i].getVector3fMap().isApprox(points[i].point_m));
    EXPECT_EQ(cloud[i].stripe, points[i].stripe);
    EXPECT_FLOAT_EQ(cloud[i].intensity, points[i].intensity);
  }
  sensor_msgs::PointCloud2 again;
  toMsg(cloud, &again);
  EXPECT_EQ(again.data, msg.data);
  EXPECT_EQ(again.point_step, msg.point_step);
}

TEST(Conversions, MalformedCloudsAreRefused)
{
  std::vector<TriangulatedPoint> points(10);
  sensor_msgs::PointCloud2 good;
  toMsg(points, &good);
  ASSERT_EQ(validateCloud(good, 100), "");
  EXPECT_NE(validateCloud(good, 5), "") << "the point cap";

  auto short_data = good;
  short_data.data.pop_back();
  EXPECT_NE(validateCloud(short_data, 100), "");

  auto overflow = good;
  overflow.width = overflow.height = 1u << 31;
  EXPECT_NE(validateCloud(overflow, std::numeric_limits<std::size_t>::max()), "");

  auto no_z = good;
  no_z.fields.erase(no_z.fields.begin() + 2);
  EXPECT_NE(validateCloud(no_z, 100).find("'z'"), std::string::npos);

  auto double_x = good;
  double_x.fields[0].datatype = sensor_msgs::PointField::FLOAT64;
  EXPECT_NE(validateCloud(double_x, 100), "");

  auto outside = good;
  outside.fields[3].offset = outside.point_step;
  EXPECT_NE(validateCloud(outside, 100), "");
}

TEST(Conversions, ImageValidation)
{
  sensor_msgs::Image image;
  image.width = 4;
  image.height = 3;
  image.encoding = "mono8";
  image.step = 4;
  image.data.resize(12);
  EXPECT_EQ(validateImage(image), "");
  for (const char* encoding : {"mono16", "bgr8", "rgb8"})
  {
    auto other = image;
    other.encoding = encoding;
    other.step = encoding == std::string("mono16") ? 8 : 12;
    other.data.resize(other.step * other.height);
    EXPECT_EQ(validateImage(other), "") << encoding;
  }
  auto unsupported = image;
  unsupported.encoding = "32FC1";
  EXPECT_NE(validateImage(unsupported).find("encoding"), std::string::npos);
  auto short_step = image;
  short_step.step = 3;
  EXPECT_NE(validateImage(short_step), "");
  auto short_data = image;
  short_data.data.resize(11);
  EXPECT_NE(validateImage(short_data), "");
  auto empty = image;
  empty.width = 0;
  EXPECT_NE(validateImage(empty), "");
  auto huge = image;
  huge.height = 1u << 31;
  huge.step = 1u << 31;
  EXPECT_NE(validateImage(huge), "");
}

namespace
{
sensor_msgs::Image monoImage(const std::string& frame, std::uint32_t width = 4, std::uint32_t height = 3)
{
  sensor_msgs::Image image;
  image.header.frame_id = frame;
  image.header.stamp = ros::Time(10.0);
  image.width = width;
  image.height = height;
  image.encoding = "mono8";
  image.step = width;
  image.data.assign(static_cast<std::size_t>(width) * height, 7);
  return image;
}

sensor_msgs::CameraInfo infoOf(const sensor_msgs::Image& image)
{
  sensor_msgs::CameraInfo info;
  info.header = image.header;
  info.width = image.width;
  info.height = image.height;
  return info;
}

std::string category(const std::string& reason)
{
  return reason.substr(0, reason.find(':'));
}
}  // namespace

TEST(Conversions, StereoPairValidation)
{
  const auto left = monoImage("left"), right = monoImage("right");
  EXPECT_EQ(validateStereoPair(left, infoOf(left), right, infoOf(right), 0.0), "");

  auto small = monoImage("right", 2, 3);
  EXPECT_EQ(category(validateStereoPair(left, infoOf(left), small, infoOf(small), 0.0)), "size mismatch");
  EXPECT_EQ(category(validateStereoPair(left, infoOf(small), right, infoOf(right), 0.0)), "size mismatch");
  EXPECT_EQ(category(validateStereoPair(left, infoOf(right), right, infoOf(right), 0.0)), "frame mismatch");
  const auto also_left = monoImage("left");
  EXPECT_EQ(category(validateStereoPair(left, infoOf(left), also_left, infoOf(also_left), 0.0)), "frame mismatch");
  auto late = right;
  late.header.stamp += ros::Duration(0.01);
  EXPECT_EQ(category(validateStereoPair(left, infoOf(left), late, infoOf(late), 0.005)), "unsynchronized pair");
  EXPECT_EQ(validateStereoPair(left, infoOf(left), late, infoOf(late), 0.02), "");
  auto broken = right;
  broken.data.pop_back();
  EXPECT_EQ(category(validateStereoPair(left, infoOf(left), broken, infoOf(broken), 0.0)), "bad image");
}

TEST(Conversions, GreyViewsShareMonoBuffersAndConvertColour)
{
  auto mono = monoImage("left");
  cv::Mat grey;
  toGrey(mono, &grey);
  EXPECT_EQ(grey.data, mono.data.data()) << "mono8 must not be copied";
  EXPECT_EQ(grey.type(), CV_8UC1);

  auto mono16 = mono;
  mono16.encoding = "mono16";
  mono16.step = 8;
  mono16.data.assign(24, 1);
  toGrey(mono16, &grey);
  EXPECT_EQ(grey.data, mono16.data.data());
  EXPECT_EQ(grey.type(), CV_16UC1);

  auto bgr = mono;
  bgr.encoding = "bgr8";
  bgr.step = 12;
  bgr.data.assign(36, 0);
  bgr.data[0] = 255;  // blue of the first pixel
  toGrey(bgr, &grey);
  EXPECT_EQ(grey.type(), CV_8UC1);
  EXPECT_EQ(grey.at<std::uint8_t>(0, 0), 29);  // 0.114 * 255, OpenCV's BGR weights
  auto rgb = bgr;
  rgb.encoding = "rgb8";
  toGrey(rgb, &grey);
  EXPECT_EQ(grey.at<std::uint8_t>(0, 0), 76);  // the same byte read as red: 0.299 * 255
}

namespace
{
std::vector<MapFrame> twoViews()
{
  std::vector<MapFrame> frames(2);
  frames[0].sensor_origin_map = Eigen::Vector3d(0.1, 0.0, 0.9);
  frames[0].points_map = {Eigen::Vector3f(1, 0, 0.5), Eigen::Vector3f(1, 0.1, 0.6)};
  frames[1].sensor_origin_map = Eigen::Vector3d(0.0, 0.1, 0.9);
  frames[1].points_map = {Eigen::Vector3f(0, 2, 1.0)};
  return frames;
}

LocalMap localMapOf(const std::vector<MapFrame>& frames)
{
  LocalMap msg;
  toMsg(frames, &msg);
  msg.pose.orientation.w = 1.0;
  return msg;
}
}  // namespace

TEST(Conversions, LocalMapRoundTripKeepsViewsAndOrigins)
{
  const std::vector<MapFrame> frames = twoViews();
  const LocalMap msg = localMapOf(frames);
  ASSERT_EQ(validateLocalMap(msg, 100), "");
  EXPECT_EQ(msg.view_offsets, (std::vector<std::uint32_t>{0, 2}));
  std::vector<MapFrame> back;
  std::size_t non_finite = 99;
  fromMsg(msg, &back, &non_finite);
  EXPECT_EQ(non_finite, 0u);
  ASSERT_EQ(back.size(), 2u);
  for (std::size_t v = 0; v < 2; ++v)
  {
    EXPECT_TRUE(back[v].sensor_origin_map.isApprox(frames[v].sensor_origin_map));
    ASSERT_EQ(back[v].points_map.size(), frames[v].points_map.size());
    for (std::size_t i = 0; i < frames[v].points_map.size(); ++i)
      EXPECT_EQ(back[v].points_map[i], frames[v].points_map[i]);
  }
}

TEST(Conversions, LocalMapNonFinitePointsAreDroppedAndCounted)
{
  std::vector<MapFrame> frames = twoViews();
  frames[0].points_map[1].y() = std::numeric_limits<float>::quiet_NaN();
  const LocalMap msg = localMapOf(frames);
  EXPECT_FALSE(msg.cloud.is_dense);
  ASSERT_EQ(validateLocalMap(msg, 100), "");
  std::vector<MapFrame> back;
  std::size_t non_finite = 0;
  fromMsg(msg, &back, &non_finite);
  EXPECT_EQ(non_finite, 1u);
  EXPECT_EQ(back[0].points_map.size(), 1u);
  EXPECT_EQ(back[1].points_map.size(), 1u);
}

TEST(Conversions, MalformedLocalMapsAreRefused)
{
  const LocalMap good = localMapOf(twoViews());
  LocalMap msg = good;
  msg.view_origins.pop_back();
  EXPECT_NE(validateLocalMap(msg, 100).find("view origins"), std::string::npos);
  msg = good;
  msg.view_offsets[1] = 7;
  EXPECT_NE(validateLocalMap(msg, 100).find("view offset 1"), std::string::npos);
  msg = good;
  msg.view_offsets[0] = 1;
  EXPECT_NE(validateLocalMap(msg, 100).find("point 0"), std::string::npos);
  msg = good;
  msg.view_origins[0].z = std::numeric_limits<double>::infinity();
  EXPECT_NE(validateLocalMap(msg, 100).find("not finite"), std::string::npos);
  msg = good;
  msg.pose.orientation.w = 0.5;
  EXPECT_NE(validateLocalMap(msg, 100).find("quaternion"), std::string::npos);
  msg = good;
  msg.cloud.data.pop_back();
  EXPECT_NE(validateLocalMap(msg, 100).find("cloud:"), std::string::npos);
  EXPECT_NE(validateLocalMap(good, 2).find("exceeds"), std::string::npos);
}

TEST(Conversions, PlanarPoseRoundTrip)
{
  for (double yaw : {0.0, 0.5, -2.0, 3.1})
  {
    geometry_msgs::Pose msg;
    toMsg(Pose2D{1.5, -2.0, yaw}, &msg);
    const Pose2D back = toPose2D(msg);
    EXPECT_DOUBLE_EQ(back.x_m, 1.5);
    EXPECT_DOUBLE_EQ(back.y_m, -2.0);
    EXPECT_NEAR(back.yaw_rad, yaw, 1e-12);
  }
}

}  // namespace trinocular_nbv
