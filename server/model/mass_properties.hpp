// Volume, centre of mass and inertia of the solid a closed triangle mesh bounds.
#pragma once

#include <Eigen/Core>

#include "engine/model.hpp"
#include "model/mesh.hpp"

namespace appell::model {

// Integrals over the solid bounded by a mesh, for density 1 kg/m³. They are signed: an
// inside-out mesh (triangles wound clockwise seen from outside) gives the negated volume
// and inertia and the same centroid. For an open mesh the numbers mean nothing.
struct MeshMassProperties {
  double volume = 0;                                 // signed, m³
  Eigen::Vector3d centroid = Eigen::Vector3d::Zero();  // centre of volume, mesh frame, m
  Eigen::Matrix3d inertia = Eigen::Matrix3d::Zero();   // about the centroid, mesh axes, kg·m² at 1 kg/m³
  bool closed = false;   // every edge shared by exactly two triangles of opposite orientation
  bool outward = false;  // volume > 0
};

// By the divergence theorem over signed tetrahedra (see mass_properties.cpp). Reports,
// never rejects; an empty mesh is not closed. Throws std::invalid_argument for a
// triangle index out of range.
MeshMassProperties meshMassProperties(const TriangleMesh& mesh);

// The rigid body of a uniform solid of `density` (kg/m³, finite, > 0). Throws
// std::invalid_argument for an open or inside-out mesh or a bad density.
engine::MassProperties massPropertiesAtDensity(const MeshMassProperties& solid, double density);

// The rigid body of a uniform solid of total `mass` (kg, finite, > 0): density mass/volume.
// Throws std::invalid_argument for an open or inside-out mesh or a bad mass.
engine::MassProperties massPropertiesWithMass(const MeshMassProperties& solid, double mass);

}  // namespace appell::model
