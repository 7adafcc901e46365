#include "trinocular_nbv/core/sensor_model.h"

#include <cmath>

namespace trinocular_nbv
{

bool CameraIntrinsics::isDistorted() const
{
  for (double d : distortion)
  {
    if (d != 0.0)
    {
      return true;
    }
  }
  return false;
}

bool CameraIntrinsics::isValid() const
{
  if (width_px <= 0 || height_px <= 0 || !(fx_px > 0.0) || !(fy_px > 0.0) || !std::isfinite(fx_px) ||
      !std::isfinite(fy_px) || !std::isfinite(cx_px) || !std::isfinite(cy_px))
  {
    return false;
  }
  for (double d : distortion)
  {
    if (!std::isfinite(d))
    {
      return false;
    }
  }
  return true;
}

Eigen::Matrix3d CameraIntrinsics::K() const
{
  Eigen::Matrix3d k;
  k << fx_px, 0.0, cx_px, 0.0, fy_px, cy_px, 0.0, 0.0, 1.0;
  return k;
}

double StereoCalibration::baselineM() const
{
  return -P_right(0, 3) / P_right(0, 0);
}

bool StereoCalibration::isValid() const
{
  if (!left.isValid() || !right.isValid() || !P_left.allFinite() || !P_right.allFinite() ||
      !R_left.allFinite() || !R_right.allFinite())
  {
    return false;
  }
  const double f = P_left(0, 0);
  if (!(f > 0.0) || std::abs(P_right(0, 0) - f) > 1e-9 * f || std::abs(P_right(1, 1) - P_left(1, 1)) > 1e-9 * f)
  {
    return false;
  }
  return baselineM() > 0.0;
}

bool ProjectorCalibration::isValid() const
{
  if (width_px <= 0 || height_px <= 0 || !P.allFinite() || stripe_columns_px.empty())
  {
    return false;
  }
  // A projection whose left block is singular maps some ray to a line: no pinhole.
  const double det = P.leftCols<3>().determinant();
  if (!std::isfinite(det) || std::abs(det) < 1e-12 * std::pow(P.leftCols<3>().norm(), 3))
  {
    return false;
  }
  for (std::size_t k = 0; k < stripe_columns_px.size(); ++k)
  {
    if (!std::isfinite(stripe_columns_px[k]) || (k > 0 && !(stripe_columns_px[k] > stripe_columns_px[k - 1])))
    {
      return false;
    }
  }
  return true;
}

}  // namespace trinocular_nbv
