#include "geometry/sdf_grid.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "core/error.h"

namespace ngdf {

void SdfOptions::Check() const {
  if (min_cells < 2 || max_cells < min_cells) throw InputError("sdf: need 2 <= min_cells <= max_cells");
  if (!(cells_per_metre_scale > 0) || !(padding_per_metre >= 0) || max_padding_cells < 0)
    throw InputError("sdf: cells_per_metre_scale must be positive and the padding non-negative");
  if (band_cells < 1) throw InputError("sdf: band_cells must be at least 1");
}

double PointTriangleDistance(const Eigen::Vector3d& p, const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                             const Eigen::Vector3d& c, Eigen::Vector3d* closest) {
  const Eigen::Vector3d ab = b - a, ac = c - a, ap = p - a;
  const double d1 = ab.dot(ap), d2 = ac.dot(ap);
  Eigen::Vector3d q;
  if (d1 <= 0 && d2 <= 0) {
    q = a;
  } else {
    const Eigen::Vector3d bp = p - b;
    const double d3 = ab.dot(bp), d4 = ac.dot(bp);
    const Eigen::Vector3d cp = p - c;
    const double d5 = ab.dot(cp), d6 = ac.dot(cp);
    const double vc = d1 * d4 - d3 * d2, vb = d5 * d2 - d1 * d6, va = d3 * d6 - d5 * d4;
    if (d3 >= 0 && d4 <= d3) {
      q = b;
    } else if (d6 >= 0 && d5 <= d6) {
      q = c;
    } else if (vc <= 0 && d1 >= 0 && d3 <= 0) {
      q = a + ab * (d1 / (d1 - d3));
    } else if (vb <= 0 && d2 >= 0 && d6 <= 0) {
      q = a + ac * (d2 / (d2 - d6));
    } else if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0) {
      q = b + (c - b) * ((d4 - d3) / ((d4 - d3) + (d5 - d6)));
    } else {
      const double denom = va + vb + vc;
      q = denom > 0 ? Eigen::Vector3d(a + ab * (vb / denom) + ac * (vc / denom)) : a;
    }
  }
  if (closest) *closest = q;
  return (p - q).norm();
}

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

struct Builder {
  Builder(const TriangleMesh& m, SdfGrid& g) : mesh(m), grid(g) {}
  const TriangleMesh& mesh;
  SdfGrid& grid;
  int64_t count = 0;
  std::vector<double> distance;          // unsigned
  std::vector<Eigen::Vector3f> closest;  // closest surface point of band cells
  std::vector<int32_t> feature;          // nearest exact cell, after the transform
  std::vector<uint8_t> exact;            // band cells whose distance no other triangle can beat
  double exact_radius = 0;               // (band - 1) cells: every nearer triangle covered them

  int64_t Index(int i, int j, int k) const { return i + grid.cells.x() * (j + int64_t(grid.cells.y()) * k); }

  void Band(int band) {
    exact_radius = (band - 1) * grid.delta;
    distance.assign(size_t(count), kInf);
    closest.assign(size_t(count), Eigen::Vector3f::Zero());
    for (int64_t f = 0; f < mesh.num_faces(); ++f) {
      const Eigen::Vector3d a = mesh.vertices.row(mesh.faces(f, 0)), b = mesh.vertices.row(mesh.faces(f, 1)),
                            c = mesh.vertices.row(mesh.faces(f, 2));
      const Eigen::Vector3d lo =
          (a.cwiseMin(b).cwiseMin(c) - grid.min_corner) / grid.delta - Eigen::Vector3d::Constant(0.5);
      const Eigen::Vector3d hi =
          (a.cwiseMax(b).cwiseMax(c) - grid.min_corner) / grid.delta - Eigen::Vector3d::Constant(0.5);
      Eigen::Vector3i from, to;
      for (int d = 0; d < 3; ++d) {
        from[d] = std::max(0, int(std::floor(lo[d])) - band + 1);
        to[d] = std::min(grid.cells[d] - 1, int(std::ceil(hi[d])) + band - 1);
      }
      for (int k = from.z(); k <= to.z(); ++k)
        for (int j = from.y(); j <= to.y(); ++j)
          for (int i = from.x(); i <= to.x(); ++i) {
            Eigen::Vector3d q;
            const double d = PointTriangleDistance(grid.CellCenter(i, j, k), a, b, c, &q);
            const int64_t n = Index(i, j, k);
            if (d < distance[size_t(n)]) {
              distance[size_t(n)] = d;
              closest[size_t(n)] = q.cast<float>();
            }
          }
    }
    exact.assign(size_t(count), 0);
    for (int64_t n = 0; n < count; ++n) exact[size_t(n)] = distance[size_t(n)] <= exact_radius;
  }

  // One line of the separable transform: f[q] squared distances (kInf where none), writes the
  // lower envelope's value and which q gave it (Felzenszwalb & Huttenlocher 2012).
  static void Envelope(const std::vector<double>& f, std::vector<double>& out, std::vector<int>& arg,
                       std::vector<int>& v, std::vector<double>& z) {
    const int n = int(f.size());
    int k = -1;
    for (int q = 0; q < n; ++q) {
      if (!std::isfinite(f[size_t(q)])) continue;
      double s = -kInf;
      while (k >= 0) {
        const int p = v[size_t(k)];
        s = ((f[size_t(q)] + double(q) * q) - (f[size_t(p)] + double(p) * p)) / (2.0 * (q - p));
        if (s > z[size_t(k)]) break;
        --k;
      }
      ++k;
      v[size_t(k)] = q;
      z[size_t(k)] = k == 0 ? -kInf : s;
      z[size_t(k) + 1] = kInf;
    }
    if (k < 0) {
      std::fill(out.begin(), out.end(), kInf);
      std::fill(arg.begin(), arg.end(), -1);
      return;
    }
    int j = 0;
    for (int q = 0; q < n; ++q) {
      while (z[size_t(j) + 1] < q) ++j;
      const int p = v[size_t(j)];
      out[size_t(q)] = double(q - p) * (q - p) + f[size_t(p)];
      arg[size_t(q)] = p;
    }
  }

  // Nearest band cell of every cell (Euclidean over cell centres), one axis at a time.
  void FeatureTransform() {
    std::vector<double> squared(static_cast<size_t>(count));
    feature.assign(size_t(count), -1);
    for (int64_t n = 0; n < count; ++n) {
      const bool seed = exact[size_t(n)] != 0;
      squared[size_t(n)] = seed ? 0.0 : kInf;
      if (seed) feature[size_t(n)] = int32_t(n);
    }
    const int longest = grid.cells.maxCoeff();
    const size_t n_max = static_cast<size_t>(longest);
    std::vector<double> f(n_max), out(n_max), z(n_max + 1);
    std::vector<int> arg(n_max), v(n_max);
    std::vector<int32_t> line_feature(n_max);
    const int64_t stride[3] = {1, grid.cells.x(), int64_t(grid.cells.x()) * grid.cells.y()};
    for (int axis = 0; axis < 3; ++axis) {
      const int n = grid.cells[axis];
      f.resize(size_t(n));
      out.resize(size_t(n));
      arg.resize(size_t(n));
      for (int64_t start = 0; start < count; ++start) {
        if ((start / stride[axis]) % n != 0) continue;  // one start per line along `axis`
        for (int q = 0; q < n; ++q) {
          f[size_t(q)] = squared[size_t(start + q * stride[axis])];
          line_feature[size_t(q)] = feature[size_t(start + q * stride[axis])];
        }
        Envelope(f, out, arg, v, z);
        for (int q = 0; q < n; ++q) {
          squared[size_t(start + q * stride[axis])] = out[size_t(q)];
          feature[size_t(start + q * stride[axis])] = arg[size_t(q)] < 0 ? -1 : line_feature[size_t(arg[size_t(q)])];
        }
      }
    }
  }

  // The nearest band cell is not always the one with the nearest surface point: two sweeps
  // (forward, then backward) let every cell adopt a face neighbour's band cell when that one's
  // closest point is nearer, as SDFGen's sweeps pass closest triangles along.
  void Refine() {
    const int64_t stride[3] = {1, grid.cells.x(), int64_t(grid.cells.x()) * grid.cells.y()};
    auto relax = [&](int i, int j, int k) {
      const int64_t n = Index(i, j, k);
      if (exact[size_t(n)]) return;
      const Eigen::Vector3f c = grid.CellCenter(i, j, k).cast<float>();
      int32_t& best = feature[size_t(n)];
      float best_d = (c - closest[size_t(best)]).squaredNorm();
      const int ijk[3] = {i, j, k};
      for (int axis = 0; axis < 3; ++axis)
        for (int side : {-1, 1}) {
          const int q = ijk[axis] + side;
          if (q < 0 || q >= grid.cells[axis]) continue;
          const int32_t other = feature[size_t(n + side * stride[axis])];
          const float d = (c - closest[size_t(other)]).squaredNorm();
          if (d < best_d) {
            best_d = d;
            best = other;
          }
        }
    };
    for (int k = 0; k < grid.cells.z(); ++k)
      for (int j = 0; j < grid.cells.y(); ++j)
        for (int i = 0; i < grid.cells.x(); ++i) relax(i, j, k);
    for (int k = grid.cells.z() - 1; k >= 0; --k)
      for (int j = grid.cells.y() - 1; j >= 0; --j)
        for (int i = grid.cells.x() - 1; i >= 0; --i) relax(i, j, k);
  }

  // Crossings of the cell-centre lines along `axis` with the surface; returns per cell whether
  // an odd number of crossings lies before it.
  std::vector<uint8_t> Parity(int axis) const {
    const int u = (axis + 1) % 3, w = (axis + 2) % 3;
    const int nu = grid.cells[u], nw = grid.cells[w];
    std::vector<std::vector<double>> crossings(size_t(nu) * nw);
    for (int64_t f = 0; f < mesh.num_faces(); ++f) {
      Eigen::Vector3d p[3];
      for (int c = 0; c < 3; ++c)
        p[c] = (Eigen::Vector3d(mesh.vertices.row(mesh.faces(f, c))) - grid.min_corner) / grid.delta -
               Eigen::Vector3d::Constant(0.5);
      const double umin = std::min({p[0][u], p[1][u], p[2][u]}), umax = std::max({p[0][u], p[1][u], p[2][u]});
      const double wmin = std::min({p[0][w], p[1][w], p[2][w]}), wmax = std::max({p[0][w], p[1][w], p[2][w]});
      const double area = (p[1][u] - p[0][u]) * (p[2][w] - p[0][w]) - (p[2][u] - p[0][u]) * (p[1][w] - p[0][w]);
      if (std::abs(area) < 1e-14) continue;
      for (int b = std::max(0, int(std::ceil(wmin))); b <= std::min(nw - 1, int(std::floor(wmax))); ++b)
        for (int a = std::max(0, int(std::ceil(umin))); a <= std::min(nu - 1, int(std::floor(umax))); ++a) {
          // Barycentric coordinates of (a, b) in the projected triangle; half-open edges.
          double l[3];
          for (int c = 0; c < 3; ++c) {
            const Eigen::Vector3d& s = p[(c + 1) % 3];
            const Eigen::Vector3d& t = p[(c + 2) % 3];
            l[c] = ((t[u] - s[u]) * (b - s[w]) - (a - s[u]) * (t[w] - s[w])) / area;
          }
          if (l[0] < 0 || l[1] < 0 || l[2] < 0) continue;
          crossings[size_t(a) + size_t(nu) * b].push_back(l[0] * p[0][axis] + l[1] * p[1][axis] + l[2] * p[2][axis]);
        }
    }
    std::vector<uint8_t> odd(size_t(count), 0);
    Eigen::Vector3i cell;
    for (int b = 0; b < nw; ++b)
      for (int a = 0; a < nu; ++a) {
        std::vector<double>& line = crossings[size_t(a) + size_t(nu) * b];
        std::sort(line.begin(), line.end());
        size_t next = 0;
        cell[u] = a;
        cell[w] = b;
        for (int q = 0; q < grid.cells[axis]; ++q) {
          while (next < line.size() && line[next] < q) ++next;
          cell[axis] = q;
          odd[size_t(Index(cell.x(), cell.y(), cell.z()))] = uint8_t(next % 2);
        }
      }
    return odd;
  }
};

}  // namespace

SdfGrid BuildSdf(const TriangleMesh& mesh, const SdfOptions& options) {
  options.Check();
  if (mesh.num_faces() == 0) throw InputError("sdf: the mesh has no faces");
  const Eigen::Vector3d lo = mesh.vertices.colwise().minCoeff().transpose();
  const Eigen::Vector3d hi = mesh.vertices.colwise().maxCoeff().transpose();
  const double extent = (hi - lo).maxCoeff();
  if (!(extent > 0) || !std::isfinite(extent)) throw InputError("sdf: the mesh has no finite extent");
  const int dim = std::clamp(int(options.cells_per_metre_scale * extent), options.min_cells, options.max_cells);
  const int padding = std::min(int(options.padding_per_metre * extent), options.max_padding_cells);
  SdfGrid grid;
  grid.delta = extent / dim;
  grid.min_corner = lo - Eigen::Vector3d::Constant(padding * grid.delta);
  for (int d = 0; d < 3; ++d) grid.cells[d] = int(std::ceil((hi[d] - lo[d]) / grid.delta - 1e-9)) + 2 * padding;
  grid.cells = grid.cells.cwiseMax(2);
  Builder builder(mesh, grid);
  builder.count = int64_t(grid.cells.x()) * grid.cells.y() * grid.cells.z();
  builder.Band(options.band_cells);
  builder.FeatureTransform();
  builder.Refine();
  const std::vector<uint8_t> px = builder.Parity(0), py = builder.Parity(1), pz = builder.Parity(2);
  grid.values.resize(size_t(builder.count));
  for (int k = 0; k < grid.cells.z(); ++k)
    for (int j = 0; j < grid.cells.y(); ++j)
      for (int i = 0; i < grid.cells.x(); ++i) {
        const int64_t n = builder.Index(i, j, k);
        double d = builder.distance[size_t(n)];
        if (!builder.exact[size_t(n)]) {
          const int32_t seed = builder.feature[size_t(n)];
          d = std::min(d, (grid.CellCenter(i, j, k) - builder.closest[size_t(seed)].cast<double>()).norm());
        }
        const bool inside = px[size_t(n)] + py[size_t(n)] + pz[size_t(n)] >= 2;
        grid.values[size_t(n)] = float(inside ? -d : d);
      }
  return grid;
}

namespace {

// Cell-centred trilinear weights: false outside the grid.
bool Locate(const SdfGrid& g, const Eigen::Vector3d& p, Eigen::Vector3i* i0, Eigen::Vector3d* f) {
  const Eigen::Vector3d x = (p - g.min_corner) / g.delta - Eigen::Vector3d::Constant(0.5);
  for (int d = 0; d < 3; ++d) {
    const double fl = std::floor(x[d]);
    if (!(fl >= 0) || fl > g.cells[d] - 2) return false;
    (*i0)[d] = int(fl);
    (*f)[d] = x[d] - fl;
  }
  return true;
}

}  // namespace

double SdfGrid::Value(const Eigen::Vector3d& point) const {
  Eigen::Vector3i i0;
  Eigen::Vector3d f;
  if (!Locate(*this, point, &i0, &f)) return 1.0;
  double v = 0;
  for (int c = 0; c < 8; ++c) {
    const int dx = c & 1, dy = (c >> 1) & 1, dz = c >> 2;
    const double w = (dx ? f.x() : 1 - f.x()) * (dy ? f.y() : 1 - f.y()) * (dz ? f.z() : 1 - f.z());
    v += w * at(i0.x() + dx, i0.y() + dy, i0.z() + dz);
  }
  return v;
}

double SdfGrid::ValueAndGradient(const Eigen::Vector3d& point, Eigen::Vector3d* gradient) const {
  Eigen::Vector3i i0;
  Eigen::Vector3d f;
  gradient->setZero();
  if (!Locate(*this, point, &i0, &f)) return 1.0;
  double v = 0;
  for (int c = 0; c < 8; ++c) {
    const int dx = c & 1, dy = (c >> 1) & 1, dz = c >> 2;
    const double wx = dx ? f.x() : 1 - f.x(), wy = dy ? f.y() : 1 - f.y(), wz = dz ? f.z() : 1 - f.z();
    const double value = at(i0.x() + dx, i0.y() + dy, i0.z() + dz);
    v += wx * wy * wz * value;
    gradient->x() += (dx ? 1 : -1) * wy * wz * value;
    gradient->y() += (dy ? 1 : -1) * wx * wz * value;
    gradient->z() += (dz ? 1 : -1) * wx * wy * value;
  }
  *gradient /= delta;
  return v;
}

double SdfGrid::ValueAndCentralGradient(const Eigen::Vector3d& point, Eigen::Vector3d* gradient) const {
  for (int d = 0; d < 3; ++d) {
    Eigen::Vector3d e = Eigen::Vector3d::Zero();
    e[d] = delta;
    (*gradient)[d] = (Value(point + e) - Value(point - e)) / (2 * delta);
  }
  return Value(point);
}

}  // namespace ngdf
