// The world-file parser on arbitrary text: it returns a world whose solids are finite or throws
// WorldFileError; any other exception, a crash or a sanitizer report is a bug.
#include <cmath>
#include <string>

#include "fuzz_input.h"
#include "trinocular_nbv/core/world.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, std::size_t size)
{
  using namespace trinocular_nbv;
  try
  {
    const World world = parseWorld(std::string(reinterpret_cast<const char*>(data), size));
    for (const Prism& solid : world.solids())
    {
      fuzz::require(solid.footprint.size() >= 3 && std::isfinite(solid.height_m));
      for (const Eigen::Vector2d& p : solid.footprint)
        fuzz::require(p.allFinite());
    }
    Eigen::Vector2d lo, hi;
    world.bounds(&lo, &hi);
  }
  catch (const WorldFileError&)
  {
  }
  return 0;
}
