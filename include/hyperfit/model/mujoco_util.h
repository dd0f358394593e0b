// RAII handles and error plumbing for MuJoCo's C API.
#pragma once

#include <memory>
#include <stdexcept>
#include <string>

#include <mujoco/mujoco.h>

#include "hyperfit/model/chain.h"

namespace hyperfit {

struct MjModelDeleter {
  void operator()(mjModel* m) const { mj_deleteModel(m); }
};
struct MjDataDeleter {
  void operator()(mjData* d) const { mj_deleteData(d); }
};
using MjModelPtr = std::unique_ptr<mjModel, MjModelDeleter>;
using MjDataPtr = std::unique_ptr<mjData, MjDataDeleter>;

/// An error MuJoCo raised through mju_user_error (instead of exiting the process).
class MujocoError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Installs process-wide mju_user_error / mju_user_warning handlers (idempotent): errors
/// throw MujocoError, warnings are counted and kept (see MujocoWarnings). Thread-safe.
void InstallMujocoHandlers();

/// Number of MuJoCo warnings seen since the last reset, and the last warning's text.
long MujocoWarningCount();
std::string LastMujocoWarning();
void ResetMujocoWarnings();

/// Loads an MJCF file. Throws std::runtime_error "<file>: <MuJoCo's message>" on failure.
MjModelPtr LoadModel(const std::string& path);

/// Loads MJCF text (written to a temporary file; relative <include>s are not available);
/// for small models in tests.
MjModelPtr LoadModelFromString(const std::string& xml);

/// A rate feed-forward motor: a joint actuator of fixed gain, no bias and limited control (its
/// force gear * ctrl), as `hyperfit gen` writes beside each servo.
bool IsRateMotor(const mjModel* m, int actuator);
/// The rate motor of MuJoCo joint `jid` (-1: none).
int RateMotorOf(const mjModel* m, int jid);
/// The joint speed limit the model declares (rad/s): the smallest range of the chain joints'
/// rate feed-forward motors (a joint <motor> of fixed gain, no bias, limited control, as `hyperfit
/// gen` writes beside each servo); 0 when a joint has none.
double DeclaredSpeedLimit(const mjModel* m, const Chain& chain);
/// The joint speed limit of a model that declares none (rad/s): a typical servo's.
constexpr double kDefaultSpeedLimit = 3.0;
/// The joint speed limit targets keep to on `m` (rad/s): DeclaredSpeedLimit, else kDefaultSpeedLimit.
double JointSpeedLimit(const mjModel* m, const Chain& chain);

}  // namespace hyperfit
