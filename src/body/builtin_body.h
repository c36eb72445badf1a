// The built-in body: a procedural SMPL-layout body (24 joints, SMPL tree, closed mesh, skinning
// weights, J_regressor, 10 shape directions) generated deterministically from published
// anthropometric segment proportions for a 1.75 m adult, not from any SMPL file. It defines its
// own sensor-site vertices.
#pragma once

#include "body/body_model.h"

namespace mp::body {

BodyModelArrays make_builtin_body_arrays();

}  // namespace mp::body
