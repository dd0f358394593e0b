// What the whole-body main controller asks of a module controller, and what comes back: plain
// values, to and from bytes for a module controller in another process. One function answers a
// call (ShootingWorker::Answer) on a thread of this process and in a module rank alike, so the
// two give the same bits.
#pragma once

#include <cstdint>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "hyperfit/curve/backbone.h"
#include "hyperfit/scheme/module/fit.h"
#include "hyperfit/scheme/params.h"
#include "hyperfit/scheme/task.h"
#include "hyperfit/scheme/wholebody/shooting.h"

namespace hyperfit::wholebody {

/// Setups a module rank keeps at once: solves that share the ranks (a study's jobs) each have
/// their own, and a call names its setup.
constexpr int kKeptSetups = 64;

/// What a solve gives every module controller once: the moving modules' tasks and the curve.
struct ShootingSetup {
  std::uint64_t id = 0;             // which setup a call belongs to (a new one per solve or tick)
  std::uint64_t tasks_id = 0;       // which tasks (the same over the ticks of one segmentation)
  std::vector<ShootingTask> tasks;  // per moving module, base to tip
  Backbone curve;                   // the whole desired curve (world)
};

/// The module controller's steps.
enum class ShootingKind {
  kFit,        // grid-fit its joints along curve points [first, last] from state.start, then
               // find its link ends' nearest points from `first` (ShootingModule::InitNear)
  kNear,       // its link ends' nearest points, searched from curve point `first`
  kLinearise,  // step the state by alpha (dq, dx_start, dx_end), then its condensed model
  kEvaluate,   // its cost and gap only
  kCondense,   // its backward step from `model` and its end node's value
  kPlaceTip,   // the tip onto the curve (the last module)
};

/// One call to module `module`, with everything the step needs besides the setup.
struct ShootingCall {
  ShootingKind kind = ShootingKind::kLinearise;
  std::uint64_t setup = 0;  // the setup it belongs to (ShootingSetup::id)
  int module = 0;
  ShootingState state;  // its variables
  int first = 0, last = 0;  // kFit, kNear: curve points
  FitParams fit;            // kFit: the grid fit's settings
  int fit_joints = -1;      // kFit: joints fitted (-1: its active ones)
  double alpha = 0;         // kLinearise: the step's length (0: none), its joints' and nodes' parts
  ModuleVector dq;
  NodeVector dx_start = NodeVector::Zero(), dx_end = NodeVector::Zero();
  ModuleModel model;        // kCondense: its model at `state`
  bool has_end = false;     // ... its end node's value (none for the last module)
  NodeValue end;
  double mu = 0;            // ... the damping on its joints
  double tolerance = 0;     // kPlaceTip: the tip's distance to the curve
  bool inject_fault = false;  // testing: the controller throws (fault handling)
};

/// A module controller's answer: the step's results, or why there are none.
struct ShootingReply {
  bool ok = false;
  std::string error;
  ShootingState state;  // its variables after the step
  ModuleModel model;    // kLinearise, kEvaluate
  ModuleStep step;      // kCondense
  Pose fit_end;         // kFit: the frame after its last fitted joint, as the fit composed it
  int fit_next = 0;     // ... and the curve point the next joint's bracket starts from
  Load load;            // the call's CPU and link-end evaluations
};

/// A module controller gave no answer (it threw, missed its deadline, or its rank is late): a
/// whole-body solve cannot go on without every module.
struct ShootingCallFailed : std::runtime_error {
  ShootingCallFailed(int module_index, const std::string& reason)
      : std::runtime_error("module " + std::to_string(module_index + 1) + ": " + reason),
        module(module_index), why(reason) {}
  int module;       // 0-based
  std::string why;  // the controller's or the executor's words
};

/// One module controller's workspace for the calls of one setup.
class ShootingWorker {
 public:
  /// Module `module` of `setup`, which must outlive the calls.
  ShootingWorker(const ShootingSetup& setup, int module);
  /// Answers a call to this module; its exceptions become a failed reply.
  ShootingReply Answer(const ShootingCall& call);

 private:
  void Step(const ShootingCall& call, ShootingReply* r);
  const ShootingSetup* setup_;
  ShootingModule module_;
  GridFitter fitter_;
};

/// Bytes of a value and back, exactly (hyperfit/scheme/task.h's encoding). Decode throws
/// std::invalid_argument on truncated or malformed bytes.
std::vector<std::uint8_t> Encode(const ShootingSetup& setup);
std::vector<std::uint8_t> Encode(const ShootingCall& call);
std::vector<std::uint8_t> Encode(const ShootingReply& reply);
ShootingSetup DecodeSetup(const std::vector<std::uint8_t>& bytes);
ShootingCall DecodeCall(const std::vector<std::uint8_t>& bytes);
ShootingReply DecodeReply(const std::vector<std::uint8_t>& bytes);

}  // namespace hyperfit::wholebody
