// The main controller's choice of the junctions from the module controllers' answers.
#pragma once

#include <vector>

#include "hyperfit/scheme/segment.h"
#include "hyperfit/scheme/task.h"

namespace hyperfit {

/// The junctions chosen: a path through the layered candidate graph.
struct Choice {
  bool complete = false;  // every controlled module has a reached pair on the path
  std::vector<int> node;  // per layer 0..full: the chosen candidate
  std::vector<int> edge;  // per controlled module: the chosen edge of its survey
  double cost = 0;        // sum of the chosen edges' shape costs
  int deepest = 0;        // deepest layer a path from the base reaches
};

/// The main controller's first candidates: junction j at Eq. 1's point and widen[j] steps of
/// `step` points on each side (the tip: back from Eq. 1's end, a quarter step at a time), each
/// with `rolls` rolls over 180 degrees (360 with `full_turn`: the rolls a free end roll may
/// reach); the base with rolls only, rolls x (2 widen[0] + 1) of them over 180 degrees (when it
/// may roll, else Eq. 1's alone).
std::vector<LayerSpec> FirstCandidates(const Segmentation& seg, int rolls, const std::vector<int>& widen, int step,
                                       bool base_roll, bool full_turn);

/// Finer candidates around a chosen path, `shifts` on each side of each chosen candidate: at
/// `step` points along the curve with the roll the module before reached there on the path
/// (its `surveys` edge; the tip: back from its chosen point; the base, which stays at the
/// curve's start, at `roll_step` instead), or with `step` 0, at the chosen point with rolls
/// `roll_step` apart around that roll (the base only when it may roll).
std::vector<LayerSpec> CandidatesAround(const Backbone& curve, const Segmentation& seg, const Layers& layers,
                                        const std::vector<Survey>& surveys, const Choice& choice, int shifts, int step,
                                        double roll_step, bool base_roll);

/// The cheapest path through the layers (one per junction; an edge of module j joins a
/// candidate of layer j to one of layer j + 1 and costs its tested shape cost), found by dynamic
/// programming over the layers: exact for the candidates given. The tip is the farthest tip
/// candidate any path reaches (the curve covered as far as it can be), then the cheapest; a
/// partial last module adds its fit's cost from each start. Ties go to the earlier candidate,
/// so Eq. 1's own junctions win among equals.
Choice ChooseJunctions(const Layers& layers, const std::vector<Survey>& surveys, bool partial);

/// The `k` cheapest such paths (fewer if there are fewer), cheapest first, all to the same tip:
/// a path's tested cost is a proxy of its solved shape, so the solve stage tries several.
/// Without a path, one incomplete Choice.
std::vector<Choice> ChooseJunctions(const Layers& layers, const std::vector<Survey>& surveys, bool partial, int k);

/// One path through one set of candidates (a survey round's): the layers, the module tasks
/// that carry them, the surveys' answers and the choice.
struct SurveyedPath {
  bool fixed = false;  // Eq. 1's junctions: six constraints at each, never a free end roll
  Layers layers;
  std::vector<ModuleTask> tasks;
  std::vector<Survey> surveys;  // none: no survey (Eq. 1's junctions)
  Choice choice;
};

/// The step a junction candidate moves along `curve`, in curve points: a tenth of the chain's
/// mean link (at least one point).
int ShiftStep(const Chain& chain, const Backbone& curve);

/// The first survey rounds' candidates (FirstCandidates), escalated while no path reaches every
/// module: the layers on either side of the module the paths stop at widen along the curve,
/// then every layer takes twice the rolls; the last resort is every junction over the widest
/// span in half steps.
class FirstRounds {
 public:
  FirstRounds(const Segmentation& seg, int rolls, int step, bool base_roll, bool full_turn);
  /// This round's candidates.
  std::vector<LayerSpec> Candidates() const;
  /// The next round after one whose paths stop at module `deepest` (Choice::deepest); false
  /// when nothing is left to offer. `*reuse`: whether the modules whose layers stayed keep the
  /// round's answers.
  bool Escalate(int deepest, bool* reuse);
  int rolls() const { return rolls_; }  // the rolls per junction now

 private:
  const Segmentation& seg_;
  int first_rolls_, rolls_, step_;  // the rolls per junction at first and now, the shift step
  bool base_roll_, full_turn_;
  std::vector<int> widen_;  // steps each side of Eq. 1's point, per layer
  bool halved_ = false;     // the last resort
};

/// Whether `q`'s chosen path beats `p`'s: its tip as far along the curve, then cheaper.
bool FartherOrCheaper(const SurveyedPath& q, const SurveyedPath& p);

/// Each module's task narrowed to its pair on each path, from the survey's fit and test (path
/// by path, one task per module of `seg`).
std::vector<ModuleTask> NarrowedTasks(const std::vector<SurveyedPath>& paths, const Segmentation& seg);

}  // namespace hyperfit
