// URDF (urdfdom) -> engine::Model in the exponential form of MATH.md §1.
#pragma once

#include <stdexcept>
#include <string>

#include "engine/model.hpp"

namespace appell::model {

// A URDF that cannot be turned into a model. The message names the joint or link at fault.
class ModelError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Reads URDF text. Joint order = the order in which movable joints appear in the text.
// Fixed joints merge their child link into its parent body (inertias combined); links
// fixed to the root are part of the base and do not move.
engine::Model loadUrdf(const std::string& urdfText,
                       const engine::Vector3& gravity = engine::Vector3(0, 0, -9.81));

// Reads a .urdf file; errors name the file as well.
engine::Model loadUrdfFile(const std::string& path,
                           const engine::Vector3& gravity = engine::Vector3(0, 0, -9.81));

}  // namespace appell::model
