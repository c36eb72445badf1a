// Mathematical constants shared by every library, so no file spells π (or M_PI, which the C++
// standard does not define) on its own.
#pragma once

namespace mp::core {

inline constexpr double kPi = 3.14159265358979323846;

}  // namespace mp::core
