#include "armorflow/dem/RevetmentGeometry.hpp"

#include <algorithm>
#include <cmath>

#include "armorflow/common/Error.hpp"
#include "armorflow/common/Log.hpp"

namespace armorflow::dem {
namespace {

void require(bool ok, const char* key, double value, const char* expected) {
  if (!ok)
    throw configError(fmt() << "revetment." << key << " = " << value << ": expected " << expected);
}

double triangleArea(const Vec3& a, const Vec3& b, const Vec3& c) {
  return 0.5 * (b - a).cross(c - a).norm();
}

}  // namespace

RevetmentGeometry::RevetmentGeometry(const RevetmentSettings& s) : s_(s) {
  require(s.length > 0.0, "length", s.length, "a positive length (m)");
  require(s.width > 0.0, "width", s.width, "a positive width (m)");
  require(s.slope > 0.0, "slope", s.slope, "a positive H/V ratio (1 for 1:1, 3 for 1:3)");
  require(s.crestHeight > 0.0, "crest_height", s.crestHeight, "a positive height (m)");
  crestY_ = s.toeY - s.slope * s.crestHeight;
  require(crestY_ >= 0.0, "toe_y", s.toeY,
          "toe_y >= slope * crest_height (the crest must not lie behind the wall)");
  require(s.toeY < s.width, "toe_y", s.toeY, "less than revetment.width");
  require(s.rampUpstream >= 0.0 && s.rampDownstream >= 0.0 &&
              s.rampUpstream + s.rampDownstream < s.length,
          "ramp_upstream", s.rampUpstream,
          "ramp lengths >= 0 whose sum is less than revetment.length");
  require(s.layerThickness > 0.0, "layer_thickness", s.layerThickness, "a positive thickness (m)");

  // Sections along x where the scale changes.
  std::vector<double> xs{0.0};
  if (s.rampUpstream > 0.0) xs.push_back(s.rampUpstream);
  if (s.rampDownstream > 0.0) xs.push_back(s.length - s.rampDownstream);
  xs.push_back(s.length);
  const auto section = [&](double x) {
    const double k = sectionScale(x);
    // Wall top A, crest C, toe T.
    return std::array<Vec3, 3>{Vec3(x, 0.0, k * s.crestHeight),
                               Vec3(x, k * crestY_, k * s.crestHeight), Vec3(x, k * s.toeY, 0.0)};
  };
  for (std::size_t i = 0; i + 1 < xs.size(); ++i) {
    const auto p = section(xs[i]), q = section(xs[i + 1]);
    for (int seg = 0; seg < 2; ++seg) {  // berm A–C, slope C–T
      const Vec3 &a0 = p[seg], &b0 = p[seg + 1], &a1 = q[seg], &b1 = q[seg + 1];
      const auto add = [&](const Vec3& u, const Vec3& v, const Vec3& w) {
        const double area = triangleArea(u, v, w);
        if (area <= 1e-12) return;  // degenerate (zero section or no berm)
        triangles_.push_back({u, v, w});
        coreArea_ += area;
      };
      add(a0, b0, b1);
      add(a0, b1, a1);
    }
  }
  slopeLength_ = std::hypot(s.toeY - crestY_, s.crestHeight);
  normal_ = Vec3(0.0, s.crestHeight, s.toeY - crestY_) / slopeLength_;
  require(s.toeWallHeight >= 0.0, "toe_wall_height", s.toeWallHeight, "a height >= 0 (m)");
  if (s.toeWallHeight > 0.0) {
    require(footY(fullBegin()) < s.width, "toe_wall_height", s.toeWallHeight,
            s.toeWallPosition == ToeWallPosition::Foot
                ? "a foot of the layer (toe_y + layer_thickness / sin(slope angle)) inside the "
                  "flume width, or 0 for no toe wall"
                : "an end face of the layer (toe_y + layer_thickness * sin(slope angle)) inside "
                  "the flume width, or 0 for no toe wall");
    for (std::size_t i = 0; i + 1 < xs.size(); ++i) {
      const double ya = footY(xs[i]), yb = footY(xs[i + 1]);
      toeWall_.push_back({Vec3(xs[i], ya, 0.0), Vec3(xs[i + 1], yb, 0.0),
                          Vec3(xs[i + 1], yb, s.toeWallHeight), Vec3(xs[i], ya, s.toeWallHeight)});
    }
  }
  planes_.push_back({Vec3(0, 0, 0), Vec3(0, 0, 1)});         // bottom
  planes_.push_back({Vec3(0, 0, 0), Vec3(0, 1, 0)});         // left wall
  planes_.push_back({Vec3(0, s.width, 0), Vec3(0, -1, 0)});  // right wall
  if (s.endWalls) {
    planes_.push_back({Vec3(0, 0, 0), Vec3(1, 0, 0)});
    planes_.push_back({Vec3(s.length, 0, 0), Vec3(-1, 0, 0)});
  }
}

double RevetmentGeometry::sectionScale(double x) const {
  if (s_.rampUpstream > 0.0 && x < s_.rampUpstream) return std::max(0.0, x / s_.rampUpstream);
  const double e = s_.length - s_.rampDownstream;
  if (s_.rampDownstream > 0.0 && x > e) return std::max(0.0, (s_.length - x) / s_.rampDownstream);
  return 1.0;
}

double RevetmentGeometry::footY(double x) const {
  const bool endFace = s_.toeWallHeight > 0.0 && s_.toeWallPosition == ToeWallPosition::EndFace;
  return toeY(x) + (endFace ? s_.layerThickness * normal_.y() : s_.layerThickness / normal_.y());
}

double RevetmentGeometry::coreHeight(double x, double y) const {
  const double k = sectionScale(x);
  if (k <= 0.0) return 0.0;
  if (y <= k * crestY_) return k * s_.crestHeight;
  if (y >= k * s_.toeY) return 0.0;
  return s_.crestHeight * (k * s_.toeY - y) / (s_.toeY - crestY_);
}

double RevetmentGeometry::normalDistance(const Vec3& p) const {
  return normal_.y() * (p.y() - s_.toeY) + normal_.z() * p.z();
}

double RevetmentGeometry::alongSlope(const Vec3& p) const {
  const double uy = (s_.toeY - crestY_) / slopeLength_, uz = -s_.crestHeight / slopeLength_;
  return uy * (p.y() - crestY_) + uz * (p.z() - s_.crestHeight);
}

}  // namespace armorflow::dem
