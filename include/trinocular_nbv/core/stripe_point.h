#pragma once

#include <cstdint>

#include <pcl/point_types.h>
#include <pcl/register_point_struct.h>

namespace trinocular_nbv
{

/// @brief PCL point of the sensing chain's clouds: position, peak intensity and stripe index.
struct EIGEN_ALIGN16 StripePointXYZ
{
  PCL_ADD_POINT4D;              // x, y, z [m]
  float intensity;              ///< mean stripe peak amplitude [grey levels]
  std::uint16_t stripe;         ///< projector stripe index
  PCL_MAKE_ALIGNED_OPERATOR_NEW
};

}  // namespace trinocular_nbv

POINT_CLOUD_REGISTER_POINT_STRUCT(trinocular_nbv::StripePointXYZ,
                                  (float, x, x)(float, y, y)(float, z, z)(float, intensity, intensity)(
                                      std::uint16_t, stripe, stripe))
