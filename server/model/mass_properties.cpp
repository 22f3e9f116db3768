#include "model/mass_properties.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

namespace appell::model {
namespace {

using Vector3 = Eigen::Vector3d;
using Matrix3 = Eigen::Matrix3d;

// Every directed edge a→b occurs once and its reverse b→a occurs too. Then each edge is
// shared by exactly two triangles, wound opposite ways. A repeated vertex fails it.
bool isClosed(const TriangleMesh& mesh) {
  if (mesh.triangles.empty()) return false;
  std::vector<std::uint64_t> edges;
  edges.reserve(3 * mesh.triangles.size());
  for (const auto& t : mesh.triangles) {
    for (int k = 0; k < 3; ++k) {
      const std::uint64_t a = t[k], b = t[(k + 1) % 3];
      if (a == b) return false;
      edges.push_back(a << 32 | b);
    }
  }
  std::sort(edges.begin(), edges.end());
  if (std::adjacent_find(edges.begin(), edges.end()) != edges.end()) return false;
  for (std::uint64_t e : edges) {
    const std::uint64_t reverse = (e & 0xffffffffu) << 32 | e >> 32;
    if (!std::binary_search(edges.begin(), edges.end(), reverse)) return false;
  }
  return true;
}

void requireSolid(const MeshMassProperties& solid) {
  if (!solid.closed)
    throw std::invalid_argument(
        "mesh is not closed (an edge is not shared by exactly two triangles of opposite orientation): "
        "it bounds no solid, so it has no volume or inertia");
  if (!solid.outward) {
    std::ostringstream s;
    s << "mesh is inside out (signed volume " << solid.volume
      << " m³ <= 0): its triangles must wind counter-clockwise seen from outside";
    throw std::invalid_argument(s.str());
  }
}

engine::MassProperties scaled(const MeshMassProperties& solid, double density) {
  engine::MassProperties body;
  body.mass = density * solid.volume;
  body.com = solid.centroid;
  body.inertia = density * solid.inertia;
  return body;
}

}  // namespace

// The solid is the signed sum of the tetrahedra (o, a, b, c), one per triangle, from a
// reference point o: by the divergence theorem the parts outside the solid cancel
// (Blow & Binstock, "How to find the inertia tensor of a 3D solid body represented by
// a triangle mesh", 2004; Eberly, "Polyhedral Mass Properties (Revisited)", reach the
// same sums through surface integrals). With A = [a b c] (relative to o) a tetrahedron
// is x = A u over the unit simplex, dV = det A du, and ∫du = 1/6, ∫u_i du = 1/24,
// ∫u_i u_j du = (1 + δ_ij)/120 give
//   V = det A / 6,   ∫x dV = det A (a + b + c) / 24,
//   ∫x xᵀ dV = det A (a aᵀ + b bᵀ + c cᵀ + s sᵀ) / 120,  s = a + b + c.
// o is the mean vertex, which keeps the sums small for a mesh far from its origin.
// About the centroid c: Σ = ∫x xᵀ dV − V c cᵀ and I = tr(Σ) 𝟙 − Σ.
MeshMassProperties meshMassProperties(const TriangleMesh& mesh) {
  const std::size_t nv = mesh.vertices.size();
  for (const auto& t : mesh.triangles)
    for (auto i : t)
      if (i >= nv)
        throw std::invalid_argument("meshMassProperties: triangle index " + std::to_string(i) +
                                    " out of range (" + std::to_string(nv) + " vertices)");

  Vector3 origin = Vector3::Zero();
  for (const auto& v : mesh.vertices) origin += v;
  if (nv > 0) origin /= static_cast<double>(nv);

  double sixVolume = 0;               // Σ det A
  Vector3 firstMoment24 = Vector3::Zero();   // Σ det A · s
  Matrix3 secondMoment120 = Matrix3::Zero();  // Σ det A · (a aᵀ + b bᵀ + c cᵀ + s sᵀ)
  for (const auto& t : mesh.triangles) {
    const Vector3 a = mesh.vertices[t[0]] - origin;
    const Vector3 b = mesh.vertices[t[1]] - origin;
    const Vector3 c = mesh.vertices[t[2]] - origin;
    const double det = a.dot(b.cross(c));
    const Vector3 s = a + b + c;
    sixVolume += det;
    firstMoment24 += det * s;
    secondMoment120 += det * (a * a.transpose() + b * b.transpose() + c * c.transpose() + s * s.transpose());
  }

  MeshMassProperties out;
  out.volume = sixVolume / 6;
  out.closed = isClosed(mesh);
  out.outward = out.volume > 0;
  if (out.volume == 0) {
    out.centroid = origin;
    return out;
  }
  const Vector3 centroid = firstMoment24 / 24 / out.volume;  // relative to origin
  const Matrix3 sigma = secondMoment120 / 120 - out.volume * centroid * centroid.transpose();
  out.centroid = origin + centroid;
  out.inertia = sigma.trace() * Matrix3::Identity() - sigma;
  return out;
}

engine::MassProperties massPropertiesAtDensity(const MeshMassProperties& solid, double density) {
  if (!(density > 0) || !std::isfinite(density))
    throw std::invalid_argument("density: expected a finite number > 0 (kg/m³), got " + std::to_string(density));
  requireSolid(solid);
  return scaled(solid, density);
}

engine::MassProperties massPropertiesWithMass(const MeshMassProperties& solid, double mass) {
  if (!(mass > 0) || !std::isfinite(mass))
    throw std::invalid_argument("mass: expected a finite number > 0 (kg), got " + std::to_string(mass));
  requireSolid(solid);
  engine::MassProperties body = scaled(solid, mass / solid.volume);
  body.mass = mass;  // exactly, not density · volume
  return body;
}

}  // namespace appell::model
