// A random bed of 1200 monodisperse spheres (d = 0.01 m, μ = 0.5, β = 0.4, the bed32k contact
// parameters) poured into a 10 d × 10 d box settles to the porosity of a random poured packing:
// 0.36–0.42 measured in the bed's interior (3 d away from the walls, the floor and the surface,
// where the wall-induced layering has decayed), by sampling on a grid of spacing d/25 (sampling
// error < 0.002).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <vector>

#include "armorflow/dem/ContactModelRegistry.hpp"
#include "armorflow/dem/Scene.hpp"

using namespace armorflow::dem;

namespace {
constexpr double kR = 0.005, kD = 0.01, kL = 0.1;

class Rng {
 public:
  double uniform() {
    s_ += 0x9E3779B97F4A7C15ull;
    std::uint64_t z = s_;
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return static_cast<double>((z ^ (z >> 31)) >> 11) * 0x1.0p-53;
  }

 private:
  std::uint64_t s_ = 12345;
};

// Solid fraction of the box [lo, hi] sampled on a grid (spheres bucketed in cells of size d).
double solidFraction(const std::vector<Vec3>& c, const Vec3& lo, const Vec3& hi, double h) {
  const int nc = static_cast<int>(std::ceil(kL / kD)) + 2;
  const int nz = static_cast<int>(std::ceil(0.5 / kD)) + 2;
  std::vector<std::vector<int>> cells(static_cast<std::size_t>(nc * nc * nz));
  auto cellOf = [&](const Vec3& p, int& i, int& j, int& k) {
    i = std::clamp(static_cast<int>(p.x() / kD), 0, nc - 1);
    j = std::clamp(static_cast<int>(p.y() / kD), 0, nc - 1);
    k = std::clamp(static_cast<int>(p.z() / kD), 0, nz - 1);
  };
  for (std::size_t s = 0; s < c.size(); ++s) {
    int i, j, k;
    cellOf(c[s], i, j, k);
    cells[static_cast<std::size_t>(i + nc * (j + nc * k))].push_back(static_cast<int>(s));
  }
  long inside = 0, total = 0;
  for (double z = lo.z() + 0.5 * h; z < hi.z(); z += h)
    for (double y = lo.y() + 0.5 * h; y < hi.y(); y += h)
      for (double x = lo.x() + 0.5 * h; x < hi.x(); x += h) {
        const Vec3 p(x, y, z);
        int i, j, k;
        cellOf(p, i, j, k);
        bool solid = false;
        for (int dk = -1; dk <= 1 && !solid; ++dk)
          for (int dj = -1; dj <= 1 && !solid; ++dj)
            for (int di = -1; di <= 1 && !solid; ++di) {
              const int a = i + di, b = j + dj, e = k + dk;
              if (a < 0 || b < 0 || e < 0 || a >= nc || b >= nc || e >= nz) continue;
              for (int s : cells[static_cast<std::size_t>(a + nc * (b + nc * e))])
                if ((c[static_cast<std::size_t>(s)] - p).squaredNorm() < kR * kR) {
                  solid = true;
                  break;
                }
            }
        inside += solid;
        ++total;
      }
  return static_cast<double>(inside) / static_cast<double>(total);
}
}  // namespace

TEST(Packing, SettledRandomBedHasRandomPackingPorosity) {
  Scene s;
  const ContactParams stone{1e4, 1e4, 0.5, 0.4, 0.4, 0.0};
  const ContactParams wall{1e4, 1e4, 0.5, 0.4 * std::sqrt(2.0), 0.4 * std::sqrt(2.0), 0.0};
  s.setContactModel(makeContactModel("linear", stone, wall, false));
  s.setTimeStep(5e-5);
  s.addPlane(Vec3(0, 0, 0), Vec3(0, 0, 1));
  s.addPlane(Vec3(0, 0, 0), Vec3(1, 0, 0));
  s.addPlane(Vec3(kL, 0, 0), Vec3(-1, 0, 0));
  s.addPlane(Vec3(0, 0, 0), Vec3(0, 1, 0));
  s.addPlane(Vec3(0, kL, 0), Vec3(0, -1, 0));
  // Random sequential insertion at a solid fraction of ~0.15.
  Rng rng;
  std::vector<Vec3> placed;
  const int n = 1200;
  while (static_cast<int>(placed.size()) < n) {
    const Vec3 p(kR + (kL - 2 * kR) * rng.uniform(), kR + (kL - 2 * kR) * rng.uniform(),
                 kR + 0.4 * rng.uniform());
    bool free = true;
    for (const auto& q : placed) free = free && (p - q).squaredNorm() >= kD * kD;
    if (free) placed.push_back(p);
  }
  for (const auto& p : placed) s.addSphere(p, kR, 2500.0);
  s.advance(30000);  // 1.5 s: fall (0.3 s) and settle
  double ke = 0.0, zTop = 0.0;
  std::vector<Vec3> centres;
  for (std::size_t b = 0; b < s.bodies().size(); ++b) {
    ke += 0.5 * s.bodies().mass[b] * s.bodies().velocity[b].squaredNorm();
    centres.push_back(s.bodies().position[b]);
  }
  std::vector<double> z;
  for (const auto& c : centres) z.push_back(c.z());
  std::sort(z.begin(), z.end());
  zTop = z[static_cast<std::size_t>(0.95 * static_cast<double>(z.size()))];
  EXPECT_LT(ke, 1e-6) << "bed not at rest";
  const Vec3 lo(3 * kD, 3 * kD, 3 * kD), hi(kL - 3 * kD, kL - 3 * kD, zTop - 3 * kD);
  ASSERT_GT(hi.z() - lo.z(), 2 * kD);
  const double porosity = 1.0 - solidFraction(centres, lo, hi, kD / 25.0);
  RecordProperty("porosity", std::to_string(porosity));
  std::printf("interior porosity %.4f (bed top %.4f m)\n", porosity, zTop);
  EXPECT_GT(porosity, 0.36);
  EXPECT_LT(porosity, 0.42);
}
