#pragma once
// The geometry of the revetment: the core surface as wall triangles, the flume walls, the area on
// which stones are rained, and the control volume in which the layer porosity is measured.
#include <vector>

#include "armorflow/dem/PlaneWall.hpp"
#include "armorflow/dem/RevetmentSettings.hpp"
#include "armorflow/dem/Types.hpp"

namespace armorflow::dem {

class RevetmentGeometry {
 public:
  // Throws armorflow::Error(Config) naming the revetment.* key of an inconsistent geometry.
  explicit RevetmentGeometry(const RevetmentSettings& s);

  // Scale of the cross-section at x: 0 at the reach ends with ramps, 1 in the full section.
  double sectionScale(double x) const;
  // Height of the core surface (berm, slope or bottom) at (x, y), m.
  double coreHeight(double x, double y) const;
  // y of the toe at x.
  double toeY(double x) const { return sectionScale(x) * s_.toeY; }
  double crestY() const { return crestY_; }  // at full section
  // Core surface triangles (berm and slope faces, between the sections at x = 0, ramp ends, L).
  const std::vector<std::vector<Vec3>>& coreTriangles() const { return triangles_; }
  // y where the layer ends across the flume at x: the toe wall's (toe_wall_position) if there is
  // one, else where the layer's outer surface meets the bottom (toe_y(x) + t / sin α).
  double footY(double x) const;
  // The toe wall (vertical quads along the foot of the layer), empty if toeWallHeight is 0.
  const std::vector<std::vector<Vec3>>& toeWall() const { return toeWall_; }
  // Bottom, left wall, right wall and (if endWalls) the two end walls.
  const std::vector<PlaneWall>& planes() const { return planes_; }
  // Area of the core surface on which the layer lies (berm + slope faces), m².
  double coreArea() const { return coreArea_; }
  // Slope face of the full section: unit normal (0, n_y, n_z) pointing out of the core, and
  // along-slope length crest → toe.
  Vec3 slopeNormal() const { return normal_; }
  double slopeLength() const { return slopeLength_; }
  // Normal distance of p from the full-section slope face, and the along-slope distance from the
  // crest edge (towards the toe), m.
  double normalDistance(const Vec3& p) const;
  double alongSlope(const Vec3& p) const;
  // The full-section reach: x in [fullBegin, fullEnd].
  double fullBegin() const { return s_.rampUpstream; }
  double fullEnd() const { return s_.length - s_.rampDownstream; }
  const RevetmentSettings& settings() const { return s_; }

 private:
  RevetmentSettings s_;
  double crestY_;
  std::vector<std::vector<Vec3>> triangles_;
  std::vector<std::vector<Vec3>> toeWall_;
  std::vector<PlaneWall> planes_;
  double coreArea_ = 0.0;
  Vec3 normal_;
  double slopeLength_;
};

// A box in the slope frame: x range, along-slope range and normal-distance range of the full
// section; layer porosity is measured inside it.
struct RevetmentControlVolume {
  double x0, x1;  // m
  double a0, a1;  // m, along the slope from the crest edge
  double d0, d1;  // m, normal distance from the core slope face
  double volume() const { return (x1 - x0) * (a1 - a0) * (d1 - d0); }
};

}  // namespace armorflow::dem
