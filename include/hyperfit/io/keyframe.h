// A solved configuration as an MJCF keyframe file, to <include> after the model.
#pragma once

#include <string>
#include <vector>

#include <mujoco/mujoco.h>

#include "hyperfit/model/chain.h"
#include "hyperfit/model/pose.h"

namespace hyperfit {

/// The MJCF text `<mujoco><keyframe><key name="NAME" qpos="..."/></keyframe></mujoco>` holding
/// configuration `q` (the chain's hinges, in chain order) on `model`: each hinge's value at its
/// qpos address, every other qpos value (an insertion slide, ...) at the model's qpos0; all nq
/// values printed with %.17g, so that MuJoCo reads them back bit for bit. Included after the
/// model (`<mujoco><include file="scene.xml"/><include file="key.xml"/></mujoco>`) it adds one
/// key to the model's own.
///
/// A keyframe holds joint positions only, and the chain's base is fixed: if `base` (the solve's
/// root body pose) is not the model's own root body pose (chain.model_base()), an XML comment in
/// the file says so and by how much (the key then shows q at the model's base, not at `base`).
/// Throws std::invalid_argument if q does not match the chain or a value is not finite.
std::string KeyframeXml(const mjModel* model, const Chain& chain, const std::vector<double>& q,
                        const std::string& name, const Pose& base);

/// True if `base` is the model's root body pose (chain.model_base()) to 1e-9.
bool BaseIsModelBase(const Chain& chain, const Pose& base);

}  // namespace hyperfit
