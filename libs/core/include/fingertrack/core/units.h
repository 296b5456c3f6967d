#pragma once
// Code and files use metres and radians; centimetres and degrees appear only in reports
// and in BVH. These constants make every conversion visible at the call site.
namespace fingertrack::core {
constexpr double kPi = 3.14159265358979323846;
constexpr double kDegPerRad = 180.0 / kPi;
constexpr double kRadPerDeg = kPi / 180.0;
constexpr double kCmPerM = 100.0;
constexpr double kMmPerM = 1000.0;
}  // namespace fingertrack::core
