#include "model/mesh_builder.hpp"

#include <cstring>
#include <fstream>

namespace appell::model {

TriangleMesh transformed(const TriangleMesh& mesh, const Eigen::Isometry3d& pose) {
  TriangleMesh out = mesh;
  for (Eigen::Vector3d& v : out.vertices) v = pose * v;
  return out;
}

void append(TriangleMesh& mesh, const TriangleMesh& part) {
  const auto offset = static_cast<std::uint32_t>(mesh.vertices.size());
  mesh.vertices.insert(mesh.vertices.end(), part.vertices.begin(), part.vertices.end());
  for (const auto& t : part.triangles) mesh.triangles.push_back({t[0] + offset, t[1] + offset, t[2] + offset});
}

TriangleMesh taperedBox(const Eigen::Vector2d& bottomCentre, const Eigen::Vector2d& bottomSize, double z0,
                        const Eigen::Vector2d& topCentre, const Eigen::Vector2d& topSize, double z1) {
  TriangleMesh m;
  const double signs[4][2] = {{-1, -1}, {1, -1}, {1, 1}, {-1, 1}};  // counter-clockwise seen from +z
  for (int level = 0; level < 2; ++level) {
    const Eigen::Vector2d& c = level == 0 ? bottomCentre : topCentre;
    const Eigen::Vector2d& s = level == 0 ? bottomSize : topSize;
    for (const auto& sign : signs)
      m.vertices.emplace_back(c.x() + 0.5 * sign[0] * s.x(), c.y() + 0.5 * sign[1] * s.y(), level == 0 ? z0 : z1);
  }
  m.triangles = {{0, 2, 1}, {0, 3, 2},   // bottom, facing −z
                 {4, 5, 6}, {4, 6, 7}};  // top, facing +z
  for (std::uint32_t i = 0; i < 4; ++i) {  // sides, facing outward
    const std::uint32_t j = (i + 1) % 4;
    m.triangles.push_back({i, j, j + 4});
    m.triangles.push_back({i, j + 4, i + 4});
  }
  return m;
}

TriangleMesh roundedToFloat(const TriangleMesh& mesh) {
  TriangleMesh out = mesh;
  for (Eigen::Vector3d& v : out.vertices) v = v.cast<float>().cast<double>();
  return out;
}

void writeBinaryStl(const TriangleMesh& mesh, const std::string& path) {
  std::ofstream out(path, std::ios::binary);
  if (!out) throw MeshError(path + ": cannot write the file");
  char header[80] = {};
  std::strncpy(header, "appell generated mesh, binary STL, metres", sizeof header - 1);
  out.write(header, sizeof header);
  const auto count = static_cast<std::uint32_t>(mesh.triangles.size());
  out.write(reinterpret_cast<const char*>(&count), 4);
  for (const auto& t : mesh.triangles) {
    const Eigen::Vector3d &a = mesh.vertices[t[0]], &b = mesh.vertices[t[1]], &c = mesh.vertices[t[2]];
    const Eigen::Vector3f normal = (b - a).cross(c - a).normalized().cast<float>();
    out.write(reinterpret_cast<const char*>(normal.data()), 12);
    for (const Eigen::Vector3d* v : {&a, &b, &c}) {
      const Eigen::Vector3f f = v->cast<float>();
      out.write(reinterpret_cast<const char*>(f.data()), 12);
    }
    const std::uint16_t attributes = 0;
    out.write(reinterpret_cast<const char*>(&attributes), 2);
  }
  if (!out) throw MeshError(path + ": cannot write the file");
}

}  // namespace appell::model
