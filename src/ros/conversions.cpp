#include "trinocular_nbv/ros/conversions.h"

#include <cmath>
#include <cstring>
#include <tuple>

#include <opencv2/imgproc.hpp>
#include <sensor_msgs/image_encodings.h>

namespace trinocular_nbv
{
namespace
{
bool allFinite(const double* values, std::size_t count)
{
  for (std::size_t i = 0; i < count; ++i)
    if (!std::isfinite(values[i]))
      return false;
  return true;
}

bool intrinsicsFromMsg(const sensor_msgs::CameraInfo& msg, CameraIntrinsics* intrinsics, Eigen::Matrix3d* R,
                       Eigen::Matrix<double, 3, 4>* P, std::string* error)
{
  const std::string name = msg.header.frame_id.empty() ? std::string("camera_info") : msg.header.frame_id;
  if (msg.width == 0 || msg.height == 0)
  {
    *error = name + ": zero image size";
    return false;
  }
  if (!allFinite(msg.K.data(), 9) || !allFinite(msg.R.data(), 9) || !allFinite(msg.P.data(), 12) ||
      !allFinite(msg.D.data(), msg.D.size()))
  {
    *error = name + ": non-finite calibration values";
    return false;
  }
  intrinsics->width_px = static_cast<int>(msg.width);
  intrinsics->height_px = static_cast<int>(msg.height);
  intrinsics->fx_px = msg.K[0];
  intrinsics->fy_px = msg.K[4];
  intrinsics->cx_px = msg.K[2];
  intrinsics->cy_px = msg.K[5];
  intrinsics->distortion.fill(0.0);
  if (!msg.D.empty())
  {
    if (msg.distortion_model != "plumb_bob" && msg.distortion_model != "rational_polynomial")
    {
      *error = name + ": unsupported distortion model '" + msg.distortion_model + "'";
      return false;
    }
    for (std::size_t i = 0; i < 5 && i < msg.D.size(); ++i)
      intrinsics->distortion[i] = msg.D[i];
    for (std::size_t i = 5; i < msg.D.size(); ++i)
      if (msg.D[i] != 0.0)
      {
        *error = name + ": rational_polynomial coefficients beyond k3 are not supported";
        return false;
      }
  }
  if (!intrinsics->isValid())
  {
    *error = name + ": camera matrix K is missing or zero (uncalibrated camera)";
    return false;
  }
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c)
      (*R)(r, c) = msg.R[3 * r + c];
  // An all-zero R is how uncalibrated drivers leave it: the identity is meant.
  if (R->isZero())
    R->setIdentity();
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 4; ++c)
      (*P)(r, c) = msg.P[4 * r + c];
  if ((*P)(0, 0) <= 0.0 || (*P)(1, 1) <= 0.0 || (*P)(2, 2) != 1.0)
  {
    *error = name + ": projection matrix P is missing or zero";
    return false;
  }
  return true;
}
}  // namespace

void toMsg(const CameraIntrinsics& intrinsics, const Eigen::Matrix3d& R, const Eigen::Matrix<double, 3, 4>& P,
           sensor_msgs::CameraInfo* msg)
{
  msg->width = static_cast<std::uint32_t>(intrinsics.width_px);
  msg->height = static_cast<std::uint32_t>(intrinsics.height_px);
  msg->distortion_model = "plumb_bob";
  msg->D.assign(intrinsics.distortion.begin(), intrinsics.distortion.end());
  const Eigen::Matrix3d K = intrinsics.K();
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c)
    {
      msg->K[3 * r + c] = K(r, c);
      msg->R[3 * r + c] = R(r, c);
    }
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 4; ++c)
      msg->P[4 * r + c] = P(r, c);
}

bool fromMsg(const sensor_msgs::CameraInfo& left, const sensor_msgs::CameraInfo& right, StereoCalibration* stereo,
             std::string* error)
{
  StereoCalibration result;
  if (!intrinsicsFromMsg(left, &result.left, &result.R_left, &result.P_left, error) ||
      !intrinsicsFromMsg(right, &result.right, &result.R_right, &result.P_right, error))
    return false;
  if (!result.isValid())
  {
    *error = "stereo calibration: the right camera's P must hold Tx = -fx * baseline with a positive baseline, "
             "and both rectified focal lengths must agree (got baseline " +
             std::to_string(result.baselineM()) + " m)";
    return false;
  }
  *stereo = result;
  return true;
}

void toMsg(const ProjectorCalibration& projector, ProjectorInfo* msg)
{
  msg->width = static_cast<std::uint32_t>(projector.width_px);
  msg->height = static_cast<std::uint32_t>(projector.height_px);
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 4; ++c)
      msg->P[4 * r + c] = projector.P(r, c);
  msg->stripe_columns = projector.stripe_columns_px;
}

bool fromMsg(const ProjectorInfo& msg, ProjectorCalibration* projector, std::string* error)
{
  ProjectorCalibration result;
  result.width_px = static_cast<int>(msg.width);
  result.height_px = static_cast<int>(msg.height);
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 4; ++c)
      result.P(r, c) = msg.P[4 * r + c];
  result.stripe_columns_px = msg.stripe_columns;
  if (!result.isValid())
  {
    *error = "projector_info: needs a positive size, a finite projection P and strictly ascending stripe columns "
             "(got " + std::to_string(msg.stripe_columns.size()) + " stripes)";
    return false;
  }
  *projector = std::move(result);
  return true;
}

namespace
{
// x, y, z, intensity as float32 and stripe as uint16, padded to 20 bytes so that every field of
// every point stays aligned.
void setStripeFields(std::size_t count, sensor_msgs::PointCloud2* msg)
{
  const auto field = [](const char* name, std::uint32_t offset, std::uint8_t datatype) {
    sensor_msgs::PointField f;
    f.name = name;
    f.offset = offset;
    f.datatype = datatype;
    f.count = 1;
    return f;
  };
  msg->fields = {field("x", 0, sensor_msgs::PointField::FLOAT32), field("y", 4, sensor_msgs::PointField::FLOAT32),
                 field("z", 8, sensor_msgs::PointField::FLOAT32),
                 field("intensity", 12, sensor_msgs::PointField::FLOAT32),
                 field("stripe", 16, sensor_msgs::PointField::UINT16)};
  msg->point_step = 20;
  msg->height = 1;
  msg->width = static_cast<std::uint32_t>(count);
  msg->row_step = msg->point_step * msg->width;
  msg->is_dense = true;
  msg->is_bigendian = false;
  msg->data.assign(static_cast<std::size_t>(msg->row_step), 0);
}

// get(point) returns the position, intensity and stripe of one point.
template <typename Points, typename Get>
void fillStripeCloud(const Points& points, Get get, sensor_msgs::PointCloud2* msg)
{
  setStripeFields(points.size(), msg);
  std::uint8_t* out = msg->data.data();
  for (const auto& p : points)
  {
    const auto [xyz, intensity, stripe] = get(p);
    std::memcpy(out, xyz.data(), 12);
    std::memcpy(out + 12, &intensity, 4);
    std::memcpy(out + 16, &stripe, 2);
    out += msg->point_step;
  }
}
}  // namespace

void toMsg(const std::vector<TriangulatedPoint>& points, sensor_msgs::PointCloud2* msg)
{
  fillStripeCloud(
      points,
      [](const TriangulatedPoint& p) { return std::make_tuple(Eigen::Vector3f(p.point_m), p.intensity, p.stripe); },
      msg);
}

void toMsg(const pcl::PointCloud<StripePointXYZ>& cloud, sensor_msgs::PointCloud2* msg)
{
  fillStripeCloud(
      cloud,
      [](const StripePointXYZ& p) {
        return std::make_tuple(Eigen::Vector3f(p.getVector3fMap()), p.intensity, p.stripe);
      },
      msg);
}

namespace
{
const sensor_msgs::PointField* findField(const sensor_msgs::PointCloud2& msg, const std::string& name)
{
  for (const auto& field : msg.fields)
    if (field.name == name)
      return &field;
  return nullptr;
}

std::size_t fieldSize(std::uint8_t datatype)
{
  switch (datatype)
  {
    case sensor_msgs::PointField::INT8:
    case sensor_msgs::PointField::UINT8:
      return 1;
    case sensor_msgs::PointField::INT16:
    case sensor_msgs::PointField::UINT16:
      return 2;
    case sensor_msgs::PointField::INT32:
    case sensor_msgs::PointField::UINT32:
    case sensor_msgs::PointField::FLOAT32:
      return 4;
    case sensor_msgs::PointField::FLOAT64:
      return 8;
    default:
      return 0;
  }
}
}  // namespace

std::string validateCloud(const sensor_msgs::PointCloud2& msg, std::size_t max_points)
{
  const std::uint64_t points = static_cast<std::uint64_t>(msg.width) * msg.height;
  if (points > max_points)
    return "cloud of " + std::to_string(points) + " points exceeds the limit of " + std::to_string(max_points);
  if (msg.is_bigendian)
    return "big-endian clouds are not supported";
  if (static_cast<std::uint64_t>(msg.row_step) < static_cast<std::uint64_t>(msg.width) * msg.point_step)
    return "row_step " + std::to_string(msg.row_step) + " is shorter than width * point_step";
  if (static_cast<std::uint64_t>(msg.row_step) * msg.height != msg.data.size())
    return "data holds " + std::to_string(msg.data.size()) + " bytes, row_step * height needs " +
           std::to_string(static_cast<std::uint64_t>(msg.row_step) * msg.height);
  for (const char* name : {"x", "y", "z"})
  {
    const sensor_msgs::PointField* field = findField(msg, name);
    if (!field)
      return std::string("missing field '") + name + "'";
    if (field->datatype != sensor_msgs::PointField::FLOAT32)
      return std::string("field '") + name + "' is not float32";
    if (static_cast<std::uint64_t>(field->offset) + 4 > msg.point_step)
      return std::string("field '") + name + "' lies outside the point step";
  }
  for (const auto& field : msg.fields)
  {
    const std::size_t size = fieldSize(field.datatype);
    if (size == 0)
      return "field '" + field.name + "' has an unknown datatype";
    if (static_cast<std::uint64_t>(field.offset) + size * std::max<std::uint32_t>(field.count, 1) > msg.point_step)
      return "field '" + field.name + "' lies outside the point step";
  }
  return "";
}

void fromMsg(const sensor_msgs::PointCloud2& msg, pcl::PointCloud<StripePointXYZ>* cloud)
{
  const sensor_msgs::PointField* x = findField(msg, "x");
  const sensor_msgs::PointField* y = findField(msg, "y");
  const sensor_msgs::PointField* z = findField(msg, "z");
  const sensor_msgs::PointField* intensity = findField(msg, "intensity");
  const sensor_msgs::PointField* stripe = findField(msg, "stripe");
  if (intensity && intensity->datatype != sensor_msgs::PointField::FLOAT32)
    intensity = nullptr;
  if (stripe && stripe->datatype != sensor_msgs::PointField::UINT16)
    stripe = nullptr;
  cloud->clear();
  cloud->reserve(static_cast<std::size_t>(msg.width) * msg.height);
  for (std::uint32_t row = 0; row < msg.height; ++row)
  {
    const std::uint8_t* base = msg.data.data() + static_cast<std::size_t>(row) * msg.row_step;
    for (std::uint32_t col = 0; col < msg.width; ++col, base += msg.point_step)
    {
      StripePointXYZ p;
      std::memcpy(&p.x, base + x->offset, 4);
      std::memcpy(&p.y, base + y->offset, 4);
      std::memcpy(&p.z, base + z->offset, 4);
      p.intensity = 0.0f;
      p.stripe = 0;
      if (intensity)
        std::memcpy(&p.intensity, base + intensity->offset, 4);
      if (stripe)
        std::memcpy(&p.stripe, base + stripe->offset, 2);
      cloud->push_back(p);
    }
  }
}

std::string validateImage(const sensor_msgs::Image& msg)
{
  namespace enc = sensor_msgs::image_encodings;
  if (msg.encoding != enc::MONO8 && msg.encoding != enc::MONO16 && msg.encoding != enc::BGR8 &&
      msg.encoding != enc::RGB8)
    return "unsupported encoding '" + msg.encoding + "' (mono8, mono16, bgr8 or rgb8 expected)";
  if (msg.width == 0 || msg.height == 0)
    return "empty image";
  const std::uint64_t row_bytes =
      static_cast<std::uint64_t>(msg.width) * static_cast<std::uint64_t>(enc::numChannels(msg.encoding)) *
      static_cast<std::uint64_t>(enc::bitDepth(msg.encoding) / 8);
  if (msg.step < row_bytes)
    return "step " + std::to_string(msg.step) + " is shorter than a row of " + std::to_string(row_bytes) + " bytes";
  if (static_cast<std::uint64_t>(msg.step) * msg.height != msg.data.size())
    return "data holds " + std::to_string(msg.data.size()) + " bytes, step * height needs " +
           std::to_string(static_cast<std::uint64_t>(msg.step) * msg.height);
  if (msg.is_bigendian && enc::bitDepth(msg.encoding) > 8)
    return "big-endian 16-bit images are not supported";
  return "";
}

std::string validateStereoPair(const sensor_msgs::Image& left, const sensor_msgs::CameraInfo& left_info,
                               const sensor_msgs::Image& right, const sensor_msgs::CameraInfo& right_info,
                               double max_offset_s)
{
  for (const sensor_msgs::Image* image : {&left, &right})
  {
    const std::string error = validateImage(*image);
    if (!error.empty())
      return "bad image: " + std::string(image == &left ? "left " : "right ") + error;
  }
  if (left.width != right.width || left.height != right.height)
    return "size mismatch: left " + std::to_string(left.width) + "x" + std::to_string(left.height) + ", right " +
           std::to_string(right.width) + "x" + std::to_string(right.height);
  if (left.width != left_info.width || left.height != left_info.height || right.width != right_info.width ||
      right.height != right_info.height)
    return "size mismatch: images and camera_info differ in size";
  if (left.header.frame_id != left_info.header.frame_id || right.header.frame_id != right_info.header.frame_id)
    return "frame mismatch: image frames '" + left.header.frame_id + "', '" + right.header.frame_id +
           "' differ from their camera_info frames '" + left_info.header.frame_id + "', '" +
           right_info.header.frame_id + "'";
  if (left.header.frame_id == right.header.frame_id)
    return "frame mismatch: left and right images share the frame '" + left.header.frame_id + "'";
  const double offset_s = (left.header.stamp - right.header.stamp).toSec();
  if (std::abs(offset_s) > max_offset_s)
    return "unsynchronized pair: left and right stamps differ by " + std::to_string(offset_s) + " s";
  return "";
}

void toGrey(const sensor_msgs::Image& image, cv::Mat* grey)
{
  namespace enc = sensor_msgs::image_encodings;
  // cv::Mat has no const view; the view is only read.
  const cv::Mat view(static_cast<int>(image.height), static_cast<int>(image.width),
                     enc::bitDepth(image.encoding) == 16 ? CV_16UC1 : CV_8UC(enc::numChannels(image.encoding)),
                     const_cast<std::uint8_t*>(image.data.data()), image.step);
  if (image.encoding == enc::BGR8)
    cv::cvtColor(view, *grey, cv::COLOR_BGR2GRAY);
  else if (image.encoding == enc::RGB8)
    cv::cvtColor(view, *grey, cv::COLOR_RGB2GRAY);
  else
    *grey = view;
}

void toMsg(const std::vector<MapFrame>& frames_local, LocalMap* msg)
{
  std::size_t total = 0;
  for (const MapFrame& frame : frames_local)
    total += frame.points_map.size();
  sensor_msgs::PointCloud2& cloud = msg->cloud;
  cloud.height = 1;
  cloud.width = static_cast<std::uint32_t>(total);
  cloud.fields.resize(3);
  const char* names[] = {"x", "y", "z"};
  for (std::size_t i = 0; i < 3; ++i)
  {
    cloud.fields[i].name = names[i];
    cloud.fields[i].offset = static_cast<std::uint32_t>(4 * i);
    cloud.fields[i].datatype = sensor_msgs::PointField::FLOAT32;
    cloud.fields[i].count = 1;
  }
  cloud.is_bigendian = false;
  cloud.point_step = 12;
  cloud.row_step = cloud.point_step * cloud.width;
  cloud.is_dense = true;
  cloud.data.resize(static_cast<std::size_t>(cloud.row_step));
  msg->view_offsets.clear();
  msg->view_origins.clear();
  std::uint8_t* out = cloud.data.data();
  std::uint32_t offset = 0;
  for (const MapFrame& frame : frames_local)
  {
    msg->view_offsets.push_back(offset);
    geometry_msgs::Point origin;
    origin.x = frame.sensor_origin_map.x();
    origin.y = frame.sensor_origin_map.y();
    origin.z = frame.sensor_origin_map.z();
    msg->view_origins.push_back(origin);
    for (const Eigen::Vector3f& p : frame.points_map)
    {
      std::memcpy(out, p.data(), 12);
      out += 12;
      if (!p.allFinite())
        cloud.is_dense = false;
    }
    offset += static_cast<std::uint32_t>(frame.points_map.size());
  }
}

std::string validateLocalMap(const LocalMap& msg, std::size_t max_points)
{
  const std::string cloud_error = validateCloud(msg.cloud, max_points);
  if (!cloud_error.empty())
    return "cloud: " + cloud_error;
  if (msg.view_offsets.size() != msg.view_origins.size())
    return std::to_string(msg.view_offsets.size()) + " view offsets but " + std::to_string(msg.view_origins.size()) +
           " view origins";
  const std::uint64_t points = static_cast<std::uint64_t>(msg.cloud.width) * msg.cloud.height;
  if (msg.view_offsets.empty() && points > 0)
    return "points without views";
  for (std::size_t i = 0; i < msg.view_offsets.size(); ++i)
  {
    if (msg.view_offsets[i] > points || (i > 0 && msg.view_offsets[i] < msg.view_offsets[i - 1]))
      return "view offset " + std::to_string(i) + " is decreasing or beyond the cloud";
    const geometry_msgs::Point& o = msg.view_origins[i];
    if (!std::isfinite(o.x) || !std::isfinite(o.y) || !std::isfinite(o.z))
      return "view origin " + std::to_string(i) + " is not finite";
  }
  if (!msg.view_offsets.empty() && msg.view_offsets.front() != 0)
    return "the first view does not start at point 0";
  return validatePose(msg.pose);
}

std::string validatePose(const geometry_msgs::Pose& pose)
{
  const geometry_msgs::Point& p = pose.position;
  const geometry_msgs::Quaternion& q = pose.orientation;
  const double values[] = {p.x, p.y, p.z, q.x, q.y, q.z, q.w};
  if (!allFinite(values, 7))
    return "pose is not finite";
  const double norm = std::sqrt(q.x * q.x + q.y * q.y + q.z * q.z + q.w * q.w);
  if (std::abs(norm - 1.0) > 1e-3)
    return "pose orientation is not a unit quaternion (norm " + std::to_string(norm) + ")";
  return "";
}

void fromMsg(const LocalMap& msg, std::vector<MapFrame>* frames_local, std::size_t* non_finite)
{
  const sensor_msgs::PointCloud2& cloud = msg.cloud;
  const std::uint32_t x_offset = findField(cloud, "x")->offset;
  const std::uint32_t y_offset = findField(cloud, "y")->offset;
  const std::uint32_t z_offset = findField(cloud, "z")->offset;
  const std::size_t points = static_cast<std::size_t>(cloud.width) * cloud.height;
  const auto read = [&](std::size_t index, std::uint32_t field_offset) {
    const std::size_t row = index / cloud.width, column = index % cloud.width;
    float value;
    std::memcpy(&value, &cloud.data[row * cloud.row_step + column * cloud.point_step + field_offset], 4);
    return value;
  };
  std::size_t dropped = 0;
  frames_local->assign(msg.view_offsets.size(), MapFrame());
  for (std::size_t v = 0; v < msg.view_offsets.size(); ++v)
  {
    MapFrame& frame = (*frames_local)[v];
    const geometry_msgs::Point& o = msg.view_origins[v];
    frame.sensor_origin_map = Eigen::Vector3d(o.x, o.y, o.z);
    const std::size_t end = v + 1 < msg.view_offsets.size() ? msg.view_offsets[v + 1] : points;
    frame.points_map.reserve(end - msg.view_offsets[v]);
    for (std::size_t i = msg.view_offsets[v]; i < end; ++i)
    {
      const Eigen::Vector3f p(read(i, x_offset), read(i, y_offset), read(i, z_offset));
      if (p.allFinite())
        frame.points_map.push_back(p);
      else
        ++dropped;
    }
  }
  if (non_finite)
    *non_finite = dropped;
}

Pose2D toPose2D(const geometry_msgs::Pose& pose)
{
  const geometry_msgs::Quaternion& q = pose.orientation;
  return Pose2D{pose.position.x, pose.position.y,
                std::atan2(2.0 * (q.w * q.z + q.x * q.y), 1.0 - 2.0 * (q.y * q.y + q.z * q.z))};
}

void toMsg(const Pose2D& pose, geometry_msgs::Pose* msg)
{
  msg->position.x = pose.x_m;
  msg->position.y = pose.y_m;
  msg->position.z = 0.0;
  msg->orientation.x = 0.0;
  msg->orientation.y = 0.0;
  msg->orientation.z = std::sin(0.5 * pose.yaw_rad);
  msg->orientation.w = std::cos(0.5 * pose.yaw_rad);
}

}  // namespace trinocular_nbv
