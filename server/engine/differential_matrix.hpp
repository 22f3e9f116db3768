// Differential matrices of any order (MATH.md §2; paper eq. 10, 16–17, 29–31, 35–36).
#pragma once

#include <span>

#include "engine/data.hpp"

namespace appell::engine {

// ∂^m T_i / ∂q_{j_1} … ∂q_{j_m} = Ŷ_{j_1} … Ŷ_{j_m} T_i(q) with the indices sorted along the
// chain, and zero unless every j is an ancestor of body i. Needs forwardKinematics first.
// The matrix is symmetric in its indices; an empty list gives T_i itself.
Matrix4 differentialMatrix(const Model& model, const Data& data, int body, std::span<const int> joints);

}  // namespace appell::engine
