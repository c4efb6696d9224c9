#pragma once
// The tilt test: how far a settled assembly stands when its slope is made steeper. Gravity is
// turned about a fixed horizontal axis in equal increments and held at each angle; the watched
// bodies' displacements from where they lay at the start are counted against thresholds. It is the
// laboratory tilting-table test of a granular layer's stability (the angle at which a layer on a
// tilted base starts to move; for a rock armour layer the slope angle at which it fails under its
// own weight, the φ of the side-slope factor K = √(1 − sin²α / sin²φ)). A single body gives the
// analytic thresholds: it slides when tan θ > μ and tips when tan θ > b / h (half base over
// centre-of-mass height), whichever comes first (tests/dem/test_tilt.cpp).
//
//   TiltSchedule t;  t.axis = Vec3::UnitX();  t.start = 0.0;  t.increment = 1.0;  t.maxTilt = 30.0;
//   t.thresholds = {0.25 * dn50, 0.5 * dn50, dn50};
//   auto rows = runTiltTest(scene, stones, t, [](const TiltRow& r) { print(r); });
//
// Held angles: start, start + increment, … ≤ maxTilt. Gravity at tilt θ is the scene's gravity at
// the call turned by θ about `axis` (right-hand rule);
// the scene keeps the last tilt's gravity afterwards. SI units, angles in degrees.
#include <cstddef>
#include <functional>
#include <span>
#include <vector>

#include "armorflow/dem/Types.hpp"

namespace armorflow::dem {

class Scene;

struct TiltSchedule {
  Vec3 axis{1.0, 0.0, 0.0};        // unit vector ⟂ gravity; gravity is turned about it
  double start = 0.0;              // deg, first angle held (≥ 0; the scene turned to it at once)
  double increment = 1.0;          // deg, between held angles (> 0)
  double maxTilt = 30.0;           // deg, last angle held (≥ start)
  double hold = 0.5;               // s, simulated at each angle (> 0)
  std::vector<double> thresholds;  // m, displacement thresholds counted (increasing, > 0)
  // Stop after the first angle at which at least this fraction of the watched bodies moved
  // beyond the largest threshold (the assembly has failed); 0: run to maxTilt.
  double stopFraction = 0.0;
};

struct TiltRow {
  double tilt = 0.0;                // deg
  std::vector<std::size_t> beyond;  // watched bodies displaced beyond each threshold
  double maxDisplacement = 0.0;     // m, largest of the watched bodies
  double medianDisplacement = 0.0;  // m
  double maxSpeed = 0.0;            // m/s, largest centre-of-mass speed at the end of the hold
  double kineticEnergy = 0.0;       // J, translational + rotational of the watched bodies
};

// Runs the schedule on `scene` (whose time step is set) for the watched body indices. Rows are
// passed to `onRow` as they are made (for progress output) and returned. Throws
// armorflow::Error(Config) on an inconsistent schedule (naming the field and value) or an unknown
// body index, and what Scene::advance throws on numerical trouble.
std::vector<TiltRow> runTiltTest(Scene& scene, std::span<const std::size_t> watched,
                                 const TiltSchedule& schedule,
                                 const std::function<void(const TiltRow&)>& onRow = {});

// The first row whose count beyond threshold `k` reaches `count` bodies; nullptr if none.
const TiltRow* firstTiltBeyond(const std::vector<TiltRow>& rows, std::size_t k, std::size_t count);

}  // namespace armorflow::dem
