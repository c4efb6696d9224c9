#pragma once
// Lid-driven cavity set-up and comparison with Ghia, Ghia & Shin (1982) shared by bench_cavity
// and tests/cfd. The comparison follows the peer's compare_ghia.py: the cell-centred velocity on
// the centre column/row (129 cells: the centre of cell 64 is at 0.5; for even counts the two
// middle columns are averaged), augmented with the wall values, linearly interpolated to Ghia's
// coordinates; wall points and the two uncertain Re 1000 v points (x = 0.5, 0.9063, transcriptions
// disagree) are excluded from the statistics.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "armorflow/cfd/FlowSolver.hpp"

namespace armorflow::cfd::cavity {

inline CfdSettings settings(double Re, double lid = 1.0, double L = 1.0) {
  CfdSettings s;
  s.density = 1.0;
  s.viscosity = lid * L / Re;  // nu = U L / Re with rho = 1
  for (auto& b : s.boundary) b.type = BoundaryType::Wall;
  s.boundary[YMax].wallVelocity = Vec3(lid, 0, 0);
  s.gravity = Vec3::Zero();
  return s;
}

inline GridSpec grid2d(int n, double L = 1.0) {
  GridSpec g;
  g.spacing = Vec3(L / n, L / n, L / n);
  g.counts = {n, n, 1};
  return g;
}

inline GridSpec grid3d(int n, double L = 1.0) {
  GridSpec g;
  g.spacing = Vec3(L / n, L / n, L / n);
  g.counts = {n, n, n};
  return g;
}

struct GhiaPoint {
  char profile;  // 'u' (u on x = 0.5 vs y) or 'v' (v on y = 0.5 vs x)
  double coord, value;
  bool excluded;  // wall point or uncertain transcription
};

inline std::vector<GhiaPoint> readGhia(const std::string& sharedDir, int Re) {
  std::vector<GhiaPoint> out;
  for (char prof : {'u', 'v'}) {
    const std::string path =
        sharedDir + "/reference/ghia1982_cavity_" + std::string(1, prof) + "_centreline.csv";
    std::ifstream in(path);
    if (!in) throw std::runtime_error("cannot read " + path);
    std::string line;
    bool header = false;
    while (std::getline(in, line)) {
      if (line.empty() || line[0] == '#') continue;
      if (!header) {
        header = true;
        continue;
      }
      std::stringstream ss(line);
      std::string a, b, c;
      std::getline(ss, a, ',');
      std::getline(ss, b, ',');
      std::getline(ss, c, ',');
      const double x = std::stod(a), v = std::stod(Re == 100 ? b : c);
      bool ex = x == 0.0 || x == 1.0;
      if (Re == 1000 && prof == 'v' && (std::abs(x - 0.5) < 1e-9 || std::abs(x - 0.9063) < 1e-9))
        ex = true;
      out.push_back({prof, x, v, ex});
    }
  }
  return out;
}

struct GhiaError {
  double maxU = 0, maxV = 0, max = 0, rms = 0;
  int n = 0;
  std::string worst;
};

// Centreline profile of component c (0: u along y at x = L/2; 1: v along x at y = L/2) from the
// cell-centred field (z mid-plane in 3D), with the wall values added.
inline void centreline(const FlowSolver& s, int c, double lid, std::vector<double>& pos,
                       std::vector<double>& val) {
  const auto& g = s.grid();
  const auto vel = s.velocity();
  const int n = g.counts[0];
  const int nz = g.counts[2];
  const int k0 = (nz - 1) / 2, k1 = nz / 2;
  const int m0 = (n - 1) / 2, m1 = n / 2;
  pos.assign(1, 0.0);
  val.assign(1, 0.0);
  for (int q = 0; q < n; ++q) {
    double v = 0.0;
    for (int m : {m0, m1})
      for (int k : {k0, k1}) {
        const std::size_t id = c == 0 ? g.index(m, q, k) : g.index(q, m, k);
        v += 0.25 * vel[id][c];
      }
    pos.push_back((q + 0.5) / n);
    val.push_back(v / lid);
  }
  pos.push_back(1.0);
  val.push_back(c == 0 ? 1.0 : 0.0);
}

inline double interp(const std::vector<double>& x, const std::vector<double>& y, double xi) {
  const auto it = std::upper_bound(x.begin(), x.end(), xi);
  if (it == x.begin()) return y.front();
  if (it == x.end()) return y.back();
  const std::size_t i = static_cast<std::size_t>(it - x.begin());
  const double w = (xi - x[i - 1]) / (x[i] - x[i - 1]);
  return (1 - w) * y[i - 1] + w * y[i];
}

inline GhiaError compare(const FlowSolver& s, const std::vector<GhiaPoint>& ref, double lid = 1.0,
                         bool print = false) {
  std::vector<double> pu, vu, pv, vv;
  centreline(s, 0, lid, pu, vu);
  centreline(s, 1, lid, pv, vv);
  GhiaError e;
  double s2 = 0;
  for (const auto& r : ref) {
    if (r.excluded) continue;
    const double m = r.profile == 'u' ? interp(pu, vu, r.coord) : interp(pv, vv, r.coord);
    const double err = std::abs(m - r.value);
    if (print)
      std::printf("%c %.4f ghia %+.5f ours %+.5f err %+.5f\n", r.profile, r.coord, r.value, m,
                  m - r.value);
    if (r.profile == 'u')
      e.maxU = std::max(e.maxU, err);
    else
      e.maxV = std::max(e.maxV, err);
    if (err > e.max) {
      e.max = err;
      e.worst = std::string(1, r.profile) + "(" + std::to_string(r.coord) + ")";
    }
    s2 += err * err;
    ++e.n;
  }
  e.rms = e.n ? std::sqrt(s2 / e.n) : 0.0;
  return e;
}

}  // namespace armorflow::cfd::cavity
