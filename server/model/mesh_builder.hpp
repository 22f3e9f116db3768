// Building meshes out of placed primitives, and writing them as binary STL: what the
// bundled models' mesh generator uses.
#pragma once

#include <Eigen/Geometry>
#include <string>

#include "model/mesh.hpp"

namespace appell::model {

// The mesh moved rigidly by `pose`.
TriangleMesh transformed(const TriangleMesh& mesh, const Eigen::Isometry3d& pose);

// Adds the triangles of `part` to `mesh` (a solid made of several closed shells).
void append(TriangleMesh& mesh, const TriangleMesh& part);

// A hexahedron between two rectangles perpendicular to z: the bottom one centred at
// (bottomCentre, z0) with sides bottomSize, the top one at (topCentre, z1). Closed, outward.
TriangleMesh taperedBox(const Eigen::Vector2d& bottomCentre, const Eigen::Vector2d& bottomSize, double z0,
                        const Eigen::Vector2d& topCentre, const Eigen::Vector2d& topSize, double z1);

// Binary STL: an 80-byte header, the triangle count, then per triangle a normal and three
// float32 vertices. Throws MeshError when the file cannot be written.
void writeBinaryStl(const TriangleMesh& mesh, const std::string& path);

// The mesh as binary STL stores it: every coordinate rounded to float32.
TriangleMesh roundedToFloat(const TriangleMesh& mesh);

}  // namespace appell::model
