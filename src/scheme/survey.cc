// The survey rounds of a solve: the module controllers survey candidate junctions, the main
// controller chooses paths through them.
#include <algorithm>
#include <cmath>

#include "hyperfit/scheme/scheme.h"

namespace hyperfit {
namespace {

// After the first complete round, finer rounds around the path chosen so far: rounds of rolls
// (45, then 22.5 degrees with 4 rolls) and of positions (0.075, then 0.0375 on the paper's
// robot), in turn.
constexpr int kFineRounds = 4;
// The cheapest paths of the last round the module controllers solve side by side (with the
// first complete round's and Eq. 1's): a path's tested cost only estimates its solved shape
// (one path: the median shape RMS of the 1000 random curves grows from 0.055 to 0.061).
constexpr int kPathsSolved = 3;

// the same candidate, bit for bit: its point and its frame
bool SameFrame(const EndFrame& a, const EndFrame& b) {
  return a.index == b.index && a.frame.p == b.frame.p && a.frame.R == b.frame.R;
}

bool SameFrames(const std::vector<EndFrame>& a, const std::vector<EndFrame>& b) {
  return std::equal(a.begin(), a.end(), b.begin(), b.end(), SameFrame);
}

// a grid fit a module controller reported: from this start, as far as curve point `far`
struct KnownFit {
  EndFrame start;
  int far = -1;
  ModuleVector q;
};

// a survey's fits run to the farthest end candidate of module j (a partial module: the
// curve's end, -1)
int FitEnd(const Layers& layers, int j) {
  if (j + 1 >= static_cast<int>(layers.size())) return -1;
  int far = 0;
  for (const EndFrame& e : layers[j + 1]) far = std::max(far, e.index);
  return far;
}

// module j's task gets the known fits of its starts
void GiveKnownFits(const Layers& layers, int j, const std::vector<KnownFit>& known, ModuleTask* task) {
  const int far = FitEnd(layers, j);
  task->start_fits.assign(task->starts.size(), ModuleVector());
  for (size_t a = 0; a < task->starts.size(); ++a)
    for (const KnownFit& k : known)
      if (k.far == far && SameFrame(k.start, layers[j][a])) {
        task->start_fits[a] = k.q;
        break;
      }
}

// a survey's fits are kept (a given one is known)
void KeepFits(const Layers& layers, int j, const ModuleTask& task, const Survey& survey,
              std::vector<KnownFit>* known) {
  const int far = FitEnd(layers, j);
  for (size_t a = 0; a < survey.fits.size() && a < layers[j].size(); ++a)
    if (a >= task.start_fits.size() || task.start_fits[a].size() == 0)
      known->push_back({layers[j][a], far, survey.fits[a]});
}

// whether the first survey reached every module's Eq. 1 end from its Eq. 1 start (with a free
// end roll, any roll at Eq. 1's point)
bool EquationOneReached(const Backbone& curve, const Segmentation& seg, const SurveyedPath& p, bool free_roll) {
  // Eq. 1's frames are the candidates of roll 0 at Eq. 1's points
  auto eq1 = [&](int j, const EndFrame& e) {
    const int at = j == 0 ? 0 : seg.end_index[j - 1];
    const double roll = RollOf(curve, seg, j, e);
    return e.index == at && std::min(roll, 2 * M_PI - roll) < 1e-9;
  };
  for (int j = 0; j < seg.full; ++j) {
    const auto& edges = p.surveys[j].edges;
    const bool reached = std::any_of(edges.begin(), edges.end(), [&](const Edge& e) {
      const EndFrame& end = p.layers[j + 1][e.end];
      return eq1(j, p.layers[j][e.start]) && (free_roll ? end.index == seg.end_index[j] : eq1(j + 1, end));
    });
    if (!reached) return false;
  }
  return true;
}

}  // namespace

struct Scheme::Rounds {
  const Backbone& curve;
  const Segmentation& seg;
  SolveMode mode;
  int inject_fault_module;
  int step;  // a junction candidate's shift along the curve (points)
  SchemeResult* r;
  MainClock* main;
  // the fits the module controllers reported so far, per module: a start asked for again over
  // the same stretch goes with its fit, which the controller then does not redo
  std::vector<std::vector<KnownFit>> known;
};

std::vector<SurveyedPath> Scheme::SurveyPaths(const Backbone& curve, SolveMode mode, int inject_fault_module,
                                              SchemeResult* r, MainClock* main) {
  const Segmentation& seg = r->segmentation;
  r->choice.surveyed = true;
  Rounds rounds{curve, seg, mode, inject_fault_module, ShiftStep(chain_, curve), r, main, {}};
  rounds.known.resize(seg.kinds.size());
  // first every junction's rolls at Eq. 1's point; where no path gets past a module, the layers
  // on either side of it widen along the curve, then every layer takes twice the rolls
  FirstRounds first(seg, params_.candidates.rolls, rounds.step, mode.base_roll, mode.free_roll);
  SurveyedPath p = SurveyRound(rounds, first.Candidates(), nullptr);
  const bool eq1_reached = EquationOneReached(curve, seg, p, mode.free_roll);
  bool reuse = false;
  while (!p.choice.complete && first.Escalate(p.choice.deepest, &reuse)) {
    r->choice.escalated = true;
    const SurveyedPath before = std::move(p);
    p = SurveyRound(rounds, first.Candidates(), reuse ? &before : nullptr);
  }
  if (!p.choice.complete) return {};
  std::vector<SurveyedPath> paths{p};
  // then finer candidates around the path, and the finer rounds' best paths
  p = FinerRounds(rounds, std::move(p), first.rolls());
  for (const Choice& c : ChooseJunctions(p.layers, p.surveys, seg.partial, kPathsSolved)) {
    if (!c.complete) continue;
    SurveyedPath q = p;
    q.choice = c;
    paths.push_back(std::move(q));
  }
  // and Eq. 1's own junctions, solved as the scheme without candidates solves them: the choice
  // is never worse than theirs where they are all met (unless the first survey already found a
  // module that does not reach its Eq. 1 end from its Eq. 1 start, even with its end roll free)
  if (eq1_reached) paths.push_back(EquationOnePath(curve, seg, inject_fault_module));
  return paths;
}

SurveyedPath Scheme::SurveyRound(Rounds& rounds, const std::vector<LayerSpec>& spec, const SurveyedPath* reuse) {
  const Segmentation& seg = rounds.seg;
  const int m = static_cast<int>(seg.kinds.size());
  const int controlled = seg.controlled();
  SurveyedPath p;
  rounds.main->Start();
  p.layers = CandidateFrames(rounds.curve, seg, spec);
  p.tasks = Tasks(rounds.curve, seg, p.layers, rounds.inject_fault_module, rounds.mode);
  std::vector<char> keep(m, 0);
  if (reuse)
    for (int j = 0; j < controlled; ++j)
      keep[j] = SameFrames(p.layers[j], reuse->layers[j]) &&
                (j >= seg.full || SameFrames(p.layers[j + 1], reuse->layers[j + 1]));
  for (int j = 0; j < controlled; ++j) GiveKnownFits(p.layers, j, rounds.known[j], &p.tasks[j]);
  for (const auto& layer : p.layers) rounds.r->choice.candidates += static_cast<int>(layer.size());
  rounds.main->Stop();
  p.surveys = SurveyAll(p.tasks, rounds.r, keep);
  for (int j = 0; j < m; ++j)
    if (keep[j]) p.surveys[j] = reuse->surveys[j];
  rounds.main->Start();
  for (int j = 0; j < controlled; ++j)
    if (!keep[j]) KeepFits(p.layers, j, p.tasks[j], p.surveys[j], &rounds.known[j]);
  p.choice = ChooseJunctions(p.layers, p.surveys, seg.partial);
  rounds.main->Stop();
  return p;
}

SurveyedPath Scheme::FinerRounds(Rounds& rounds, SurveyedPath p, int rolls) {
  const CandidateParams& cp = params_.candidates;
  int fine = rounds.step;
  double roll_step = M_PI / rolls;
  for (int round = 0; cp.shifts > 0 && round < kFineRounds; ++round) {
    const bool rolls_round = round % 2 == 0;
    if (rolls_round) roll_step /= 2;
    else fine = std::max(1, fine / 2);
    SurveyedPath q = SurveyRound(rounds,
                                 CandidatesAround(rounds.curve, rounds.seg, p.layers, p.surveys, p.choice, cp.shifts,
                                                  rolls_round ? 0 : fine, roll_step, rounds.mode.base_roll),
                                 nullptr);
    if (FartherOrCheaper(q, p)) p = std::move(q);
  }
  return p;
}

SurveyedPath Scheme::EquationOnePath(const Backbone& curve, const Segmentation& seg, int inject_fault_module) const {
  SurveyedPath p;
  p.fixed = true;
  p.layers = PaperJunctions(seg);
  p.tasks = Tasks(curve, seg, p.layers, inject_fault_module, SolveMode{});  // the paper's six constraints
  p.choice.node.assign(p.layers.size(), 0);
  return p;
}

}  // namespace hyperfit
