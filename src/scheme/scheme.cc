#include "hyperfit/scheme/scheme.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <stdexcept>
#include <thread>

namespace hyperfit {
namespace {

double Since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

// The main controller's CPU time, accumulated over its own stages (the pool's jobs that run on
// the calling thread are the module controllers', not the main's).
int Threads(int threads) {
  if (threads > 0) return threads;
  const unsigned h = std::thread::hardware_concurrency();
  return h ? static_cast<int>(h) : 1;
}

// A module whose base lies this far (times the WLN tolerance) from its planned frame is repaired.
constexpr double kDriftTolerances = 10;
// The survey's schedule. Junction candidates move along the curve in steps of this many mean
// links (0.15 on the paper's robot, three times Eq. 1's epsilon) ...
constexpr double kShiftLinks = 0.1;
// ... on up to this many steps each side of Eq. 1's point when its rolls reach no path (the
// shifts that were needed on 1000 random curves stay within 0.3) ...
constexpr int kMaxWiden = 2;
// ... and then finer around the path chosen so far: rounds of rolls (45, then 22.5 degrees with
// 4 rolls) and of positions (0.075, then 0.0375 on the paper's robot), in turn.
constexpr int kFineRounds = 4;
// The cheapest paths of the last round the module controllers solve side by side (with the
// first complete round's and Eq. 1's): a path's tested cost only estimates its solved shape
// (one path: the median shape RMS of the 1000 random curves grows from 0.055 to 0.061).
constexpr int kPathsSolved = 3;
// A module solved from the frame its predecessor reached starts from its survey's fit and test
// when that frame is within this of its candidate (rad), else from a fit of its own.
constexpr double kSeedAngle = 0.2;
// A control tick's null-space refinement iterations: the previous answer is already near the
// moved curve's best shape, and a tick must fit in a control period.
constexpr int kTrackRefineIterations = 1;
// A control tick whose module misses its junction moves the junction along the curve, within
// this many survey steps of Eq. 1's point (as far as the survey widens, and one more), before
// it chooses every junction again.
constexpr int kTrackShifts = 3;
// ... in quarter steps, nearest first: a junction the previous answer no longer reaches (a
// module at its joint limits) moves as little as it must, and the shape with it (whole steps
// took follow_the_leader's worst link-end distance from 0.05 to 0.68 in single ticks)
constexpr int kTrackShiftDivisions = 4;
// ... and a tick whose shape RMS grows past this factor of the last chosen junctions' chooses
// them again too: each module picks its end roll for its own shape, and as the curve moves the
// rolls drift from what the next module needs.
constexpr double kRechooseAbove = 1.5;
// A control tick solves its modules in runs of this many, side by side (a robot of up to 48
// joints in one run): each run's first junction keeps its frame from the previous tick, so the
// run before must meet its roll too, and more runs mean more such junctions.
constexpr int kTrackRunModules = 6;

// the step a junction candidate moves along the curve, in curve points: kShiftLinks mean links
int ShiftStep(const Chain& chain, const Backbone& curve) {
  const double spacing = curve.size() > 1 ? curve.arc(1) - curve.arc(0) : 1.0;
  return std::max(1, static_cast<int>(std::lround(kShiftLinks * chain.length() / chain.joints() / spacing)));
}

// the same candidate, bit for bit: its point and its frame
bool SameFrame(const EndFrame& a, const EndFrame& b) {
  return a.index == b.index && a.frame.p == b.frame.p && a.frame.R == b.frame.R;
}

bool SameFrames(const std::vector<EndFrame>& a, const std::vector<EndFrame>& b) {
  return std::equal(a.begin(), a.end(), b.begin(), b.end(), SameFrame);
}

}  // namespace

Scheme::Scheme(Chain chain, SchemeParams params)
    : chain_(std::move(chain)), params_(params), pipeline_(PipelineOf(params.method)) {
  params_.Check();
  const int threads = Threads(params_.threads);
  pool_ = std::make_unique<ThreadPool>(threads);
  executor_ = std::make_shared<LocalExecutor>(pool_.get());
}

void Scheme::UseExecutor(std::shared_ptr<ModuleExecutor> executor) {
  executor_ = executor ? std::move(executor) : std::make_shared<LocalExecutor>(pool_.get());
}

ModuleSettings Scheme::Settings() const {
  ModuleSettings s;
  s.fit = params_.fit;
  s.wln = params_.wln;
  s.wln.bounded = pipeline_.bounded;
  s.refine = params_.refine;
  s.fit_stage = pipeline_.fit;
  s.wln_stage = pipeline_.wln;
  s.refine_stage = pipeline_.refine;
  s.free_end_roll = free_roll_;
  return s;
}

SchemeResult Scheme::Solve(const Backbone& curve, const Pose& X_WB, const std::vector<double>* previous,
                           int inject_fault_module) {
  return SolveFrom(curve, X_WB, previous, inject_fault_module, params_.base_roll);
}

SchemeResult Scheme::SolveFrom(const Backbone& curve, const Pose& X_WB, const std::vector<double>* previous,
                               int inject_fault_module, bool base_roll) {
  if (pipeline_.single) return SolveSingle(curve, X_WB);
  base_roll_ = base_roll;
  const auto t0 = std::chrono::steady_clock::now();
  SchemeResult r;
  r.method = params_.method;
  Load main_load;  // the main controller's, over every attempt (r is replaced by the one kept)
  MainClock main(&main_load);

  // 1. the main controller segments the curve (Eq. 1)
  main.Start();
  r.segmentation = Segment(chain_, curve, X_WB, params_);
  r.load.modules.assign(r.segmentation.kinds.size(), Load());
  main.Stop();
  r.segment_seconds = Since(t0);

  // 2. the module controllers survey candidate junctions; the main controller chooses paths
  // through them (Eq. 1's junctions when there is no survey, or no path reaches every module)
  // 3. the module controllers solve each path's segments; the best path is kept. First with
  // each module picking its own end roll; if no path's modules all meet their ends that way,
  // again with the candidates' rolls fixed
  const bool survey = pipeline_.candidates && params_.candidates.survey && r.segmentation.full > 0;
  const SchemeResult segmented = r;
  for (const bool free : {pipeline_.free_roll, false}) {
    free_roll_ = free;
    SchemeResult attempt = segmented;
    attempt.load = r.load;  // the work of every attempt counts, whichever is kept
    const auto ts = std::chrono::steady_clock::now();
    std::vector<Path> paths;
    if (survey) paths = SurveyPaths(curve, inject_fault_module, &attempt, &main);
    attempt.choice.complete = !paths.empty();
    if (paths.empty()) paths.push_back(EquationOnePath(curve, attempt.segmentation, inject_fault_module));
    attempt.survey_seconds = Since(ts);
    const auto tm = std::chrono::steady_clock::now();
    const bool met = SolvePaths(curve, paths, previous, &attempt, &main);
    attempt.solve_seconds = Since(tm);
    const bool first = free == pipeline_.free_roll;
    if (first || met) {
      r = std::move(attempt);
    } else {
      r.load = attempt.load;
    }
    if (met || !free) break;
  }

  // 4. modules whose base was not reached are re-solved from the frame they reached
  if (pipeline_.repair && !r.free_roll) {
    const auto tr = std::chrono::steady_clock::now();
    Repair(&r);
    r.repair_seconds = Since(tr);
  }
  r.seconds = Since(t0);
  r.load.main = main_load;

  // what the result is worth (not part of the controllers' work)
  ReportJunctions(curve, &r);
  Measure(curve, &r);
  r.reference_rms = ModuleShapeRms(r);
  return r;
}

std::vector<Scheme::Path> Scheme::SurveyPaths(const Backbone& curve, int inject_fault_module, SchemeResult* r,
                                              MainClockRef main) {
  const Segmentation& seg = r->segmentation;
  const int m = static_cast<int>(seg.kinds.size());
  const int controlled = seg.controlled();
  const CandidateParams& cp = params_.candidates;
  r->choice.surveyed = true;
  const int step = ShiftStep(chain_, curve);
  // the fits the module controllers reported so far, per module: a start asked for again over
  // the same stretch goes with its fit, which the controller then does not redo
  std::vector<std::vector<KnownFit>> known(m);
  // a survey of the candidates of `spec`; modules whose layers are `reuse`'s keep its answers
  auto survey = [&](const std::vector<LayerSpec>& spec, const Path* reuse) {
    Path p;
    main->Start();
    p.layers = CandidateFrames(curve, seg, spec);
    p.tasks = Tasks(curve, seg, p.layers, inject_fault_module);
    std::vector<char> keep(m, 0);
    if (reuse)
      for (int j = 0; j < controlled; ++j)
        keep[j] = SameFrames(p.layers[j], reuse->layers[j]) &&
                  (j >= seg.full || SameFrames(p.layers[j + 1], reuse->layers[j + 1]));
    for (int j = 0; j < controlled; ++j) GiveKnownFits(p.layers, j, known[j], &p.tasks[j]);
    for (const auto& layer : p.layers) r->choice.candidates += static_cast<int>(layer.size());
    main->Stop();
    p.surveys = SurveyAll(p.tasks, r, keep);
    for (int j = 0; j < m; ++j)
      if (keep[j]) p.surveys[j] = reuse->surveys[j];
    main->Start();
    for (int j = 0; j < controlled; ++j)
      if (!keep[j]) KeepFits(p.layers, j, p.tasks[j], p.surveys[j], &known[j]);
    p.choice = ChooseJunctions(p.layers, p.surveys, seg.partial);
    main->Stop();
    return p;
  };
  std::vector<Path> paths;
  // first every junction's rolls at Eq. 1's point; where no path gets past a module, the layers
  // on either side of it widen along the curve, then every layer takes twice the rolls
  std::vector<int> widen(seg.full + 1, 0);
  int rolls = cp.rolls;
  bool halved = false;  // the last resort: every junction over the widest span, in half steps
  Path p = survey(FirstCandidates(seg, rolls, widen, step, base_roll_, free_roll_), nullptr);
  const bool eq1_reached = EquationOneReached(curve, seg, p);
  while (!p.choice.complete) {
    const int d = p.choice.deepest;  // module d joins layer d to layer d + 1
    bool wider = false;
    for (int j : {d, d + 1})
      if (j <= seg.full && widen[j] < kMaxWiden) {
        ++widen[j];
        wider = true;
      }
    if (!wider) {
      if (halved) break;
      if (rolls > cp.rolls) {
        halved = true;
        rolls = cp.rolls;
      } else {
        rolls *= 2;
      }
    }
    r->choice.escalated = true;
    const Path before = std::move(p);
    if (halved) {
      // a nearly straight segment leaves its module no room to bend: its junctions must move
      // back by less than a step, and the ones after it with them
      std::vector<int> twice(seg.full + 1, 2 * kMaxWiden);
      twice[0] = widen[0];
      p = survey(FirstCandidates(seg, rolls, twice, std::max(1, step / 2), base_roll_, free_roll_), nullptr);
    } else {
      p = survey(FirstCandidates(seg, rolls, widen, step, base_roll_, free_roll_), wider ? &before : nullptr);
    }
  }
  if (!p.choice.complete) return paths;
  paths.push_back(p);
  // then finer candidates around the path: the rolls, then the positions, each at half the
  // step of the round before
  int fine = step;
  double roll_step = M_PI / rolls;
  for (int round = 0; cp.shifts > 0 && round < kFineRounds; ++round) {
    const bool rolls_round = round % 2 == 0;
    if (rolls_round) roll_step /= 2;
    else fine = std::max(1, fine / 2);
    Path q = survey(CandidatesAround(curve, seg, p.layers, p.surveys, p.choice, cp.shifts, rolls_round ? 0 : fine, roll_step,
                                     base_roll_),
                    nullptr);
    const int tip = p.layers.back()[p.choice.node.back()].index;
    const int tip_q = q.choice.complete ? q.layers.back()[q.choice.node.back()].index : -1;
    // (the tip as far along the curve, then the cheaper path)
    if (tip_q > tip || (tip_q == tip && q.choice.cost < p.choice.cost)) p = std::move(q);
  }
  // the finer rounds' best paths
  const std::vector<Choice> best = ChooseJunctions(p.layers, p.surveys, seg.partial, kPathsSolved);
  for (const Choice& c : best) {
    if (!c.complete) continue;
    Path q = p;
    q.choice = c;
    paths.push_back(std::move(q));
  }
  // and Eq. 1's own junctions, solved as the scheme without candidates solves them: the choice
  // is never worse than theirs where they are all met (unless the first survey already found a
  // module that does not reach its Eq. 1 end from its Eq. 1 start, even with its end roll free)
  if (eq1_reached) paths.push_back(EquationOnePath(curve, seg, inject_fault_module));
  return paths;
}

bool Scheme::EquationOneReached(const Backbone& curve, const Segmentation& seg, const Path& p) const {
  // Eq. 1's frames are the candidates of roll 0 at Eq. 1's points
  auto eq1 = [&](int j, const EndFrame& e) {
    const int at = j == 0 ? 0 : seg.end_index[j - 1];
    const double roll = RollOf(curve, seg, j, e);
    return e.index == at && std::min(roll, 2 * M_PI - roll) < 1e-9;
  };
  for (int j = 0; j < seg.full; ++j) {
    const auto& edges = p.surveys[j].edges;
    const bool reached = std::any_of(edges.begin(), edges.end(), [&](const Edge& e) {
      const EndFrame& end = p.layers[j + 1][e.end];  // with a free roll, any roll at Eq. 1's point
      return eq1(j, p.layers[j][e.start]) && (free_roll_ ? end.index == seg.end_index[j] : eq1(j + 1, end));
    });
    if (!reached) return false;
  }
  return true;
}

void Scheme::GiveKnownFits(const Layers& layers, int j, const std::vector<KnownFit>& known, ModuleTask* task) const {
  const int far = FitEnd(layers, j);
  task->start_fits.assign(task->starts.size(), ModuleVector());
  for (size_t a = 0; a < task->starts.size(); ++a)
    for (const KnownFit& k : known)
      if (k.far == far && SameFrame(k.start, layers[j][a])) {
        task->start_fits[a] = k.q;
        break;
      }
}

void Scheme::KeepFits(const Layers& layers, int j, const ModuleTask& task, const Survey& survey,
                      std::vector<KnownFit>* known) const {
  const int far = FitEnd(layers, j);
  for (size_t a = 0; a < survey.fits.size() && a < layers[j].size(); ++a)
    if (a >= task.start_fits.size() || task.start_fits[a].size() == 0)  // (a given one is known)
      known->push_back({layers[j][a], far, survey.fits[a]});
}

int Scheme::FitEnd(const Layers& layers, int j) const {
  // a survey's fits run to the farthest end candidate (a partial module: the curve's end, -1)
  if (j + 1 >= static_cast<int>(layers.size())) return -1;
  int far = 0;
  for (const EndFrame& e : layers[j + 1]) far = std::max(far, e.index);
  return far;
}

void Scheme::Keep(ModuleSolution* kept, ModuleSolution next) {
  next.load += kept->load;  // the work of every try counts
  *kept = std::move(next);
}

Scheme::Path Scheme::EquationOnePath(const Backbone& curve, const Segmentation& seg, int inject_fault_module) const {
  Path p;
  p.fixed = true;
  p.layers = PaperJunctions(seg);
  p.tasks = Tasks(curve, seg, p.layers, inject_fault_module);
  for (ModuleTask& t : p.tasks) t.settings.free_end_roll = false;  // the paper's six constraints
  p.choice.node.assign(p.layers.size(), 0);
  return p;
}

bool Scheme::SolvePaths(const Backbone& curve, const std::vector<Path>& paths, const std::vector<double>* previous,
                        SchemeResult* r, MainClockRef main) {
  const Segmentation& seg = r->segmentation;
  const int m = static_cast<int>(seg.kinds.size());
  const int controlled = seg.controlled();
  // each module's task narrowed to its pair on each path, from the survey's fit and test
  main->Start();
  std::vector<ModuleTask> solve;
  for (const Path& p : paths)
    for (int j = 0; j < m; ++j) {
      if (j >= controlled) {
        solve.push_back(p.tasks[j]);
        continue;
      }
      const int a = p.choice.node[j];
      const int b = j < seg.full ? p.choice.node[j + 1] : -1;
      ModuleVector q_fit, q_seed;
      if (!p.surveys.empty()) {
        q_fit = p.surveys[j].fits[a];
        q_seed = p.surveys[j].edges[p.choice.edge[j]].q;
      }
      solve.push_back(Narrow(p.tasks[j], a, b, q_fit, q_seed));
    }
  main->Stop();
  // a path whose modules pick their own end rolls is solved module after module, each from the
  // frame its predecessor reached (the paths side by side); the others' modules all at once
  std::vector<ModuleSolution> sols;
  if (free_roll_) {
    sols.resize(solve.size());
    auto path_job = [&](int worker, int k) {
      const Pose X_WB = paths[k].layers[0][paths[k].choice.node[0]].frame * chain_.root_offset().Inverse();
      std::vector<double> q(chain_.joints(), 0.0);
      auto take = [&](int j, const ModuleSolution& sol) {
        sols[k * m + j] = sol;
        for (int i = 0; i < sol.q.size(); ++i) q[j * params_.module_joints + i] = sol.q(i);
      };
      for (int j = 0; j < m; ++j) {
        const ModuleTask& planned = solve[k * m + j];
        if (j == 0 || j >= controlled || paths[k].fixed) {
          take(j, SolveOne(worker, planned, previous));
          continue;
        }
        // from the frame reached; the survey's fit and test, from its candidate, seed it only
        // when that frame is near the candidate
        ModuleTask t = planned;
        t.starts[0].frame = ReachedBase(chain_, X_WB, q, j * params_.module_joints);
        if (RotationAngle(t.starts[0].frame.R, planned.starts[0].frame.R) > kSeedAngle) {
          t.q_fit.resize(0);
          t.q_seed.resize(0);
        }
        ModuleSolution sol = SolveOne(worker, t, previous);
        if (sol.status != SolveStatus::kConverged && seg.kinds[j] == ModuleKind::kFull) {
          // the other start: the survey's seeds if they were left out, else a fit of its own
          ModuleTask u = t;
          u.q_fit = t.q_fit.size() ? ModuleVector() : planned.q_fit;
          u.q_seed = t.q_seed.size() ? ModuleVector() : planned.q_seed;
          const ModuleSolution other = SolveOne(worker, u, previous);
          if (other.status == SolveStatus::kConverged) sol = other;
        }
        if (sol.status == SolveStatus::kConverged || seg.kinds[j] != ModuleKind::kFull) {
          take(j, sol);
          continue;
        }
        // not reached from there: the module before ends on the candidate frame instead (its
        // six constraints), where the survey reached this module's end
        ModuleTask before = solve[k * m + j - 1];
        if (j - 1 > 0) before.starts[0].frame = ReachedBase(chain_, X_WB, q, (j - 1) * params_.module_joints);
        before.settings.free_end_roll = false;
        const ModuleSolution fixed = SolveOne(worker, before, previous);
        if (fixed.status != SolveStatus::kConverged) {
          take(j, sol);
          continue;
        }
        take(j - 1, fixed);
        take(j, SolveOne(worker, planned, previous));
      }
    };
    pool_->Run(static_cast<int>(paths.size()), path_job);  // a lost controller is rethrown
  } else {
    sols = SolveAll(solve, previous);
  }
  // the path whose modules all met their end frames at the least shape cost (else the first)
  main->Start();
  size_t best = 0;
  double best_cost = INFINITY;
  for (size_t k = 0; k < paths.size(); ++k) {
    bool met = true;
    double cost = 0;
    for (int j = 0; j < controlled; ++j) {
      const ModuleSolution& s = sols[k * m + j];
      met = met && (seg.kinds[j] != ModuleKind::kFull || s.status == SolveStatus::kConverged);
      cost += s.shape_cost;
    }
    if (met && cost < best_cost) {
      best_cost = cost;
      best = k;
    }
  }
  const Path& path = paths[best];
  r->choice.cost = path.choice.cost;
  for (size_t j = 0; j < path.layers.size(); ++j) r->junctions.push_back(path.layers[j][path.choice.node[j]]);
  r->free_roll = free_roll_ && !path.fixed;
  // the robot assembled from the chosen path's answers
  const int nm = params_.module_joints;
  Compose(curve, &sols[best * m], r);
  for (int j = 0; j < m; ++j)
    for (size_t k = 0; k < paths.size(); ++k) r->load.modules[j] += sols[k * m + j].load;
  if (r->free_roll) {  // the junction frames: their points and tangents, the rolls the modules took
    ChainData data(chain_);
    ForwardKinematics(chain_, r->base, r->q.data(), &data);
    for (int j = 1; j <= seg.full; ++j) {
      Pose& F = r->junctions[j].frame;
      const Eigen::Matrix3d& R = data.frames[j * nm].R;
      F.R = MinimalRotation(R.col(0), F.R.col(0)) * R;
    }
  }
  r->solve_tasks.assign(solve.begin() + best * m, solve.begin() + (best + 1) * m);
  main->Stop();
  return std::isfinite(best_cost);
}

void Scheme::Compose(const Backbone& curve, const ModuleSolution* sols, SchemeResult* r) const {
  const Segmentation& seg = r->segmentation;
  const int m = static_cast<int>(seg.kinds.size());
  const int nm = params_.module_joints;
  r->base = r->junctions[0].frame * chain_.root_offset().Inverse();  // the base roll may have turned
  r->q.assign(chain_.joints(), 0.0);
  r->modules.resize(m);
  for (int j = 0; j < m; ++j) {
    ModuleReport& mr = r->modules[j];
    mr.kind = seg.kinds[j];
    mr.first_joint = j * nm;
    mr.solution = sols[j];
    if (j < seg.controlled()) {
      const int a = r->junctions[j].index;
      const int b = j < seg.full ? r->junctions[j + 1].index : seg.end_index[j];
      mr.segment_length = curve.arc(b) - curve.arc(a);
    }
  }
  Assemble(r->modules, &r->q);
}

struct Scheme::Tick {
  const Backbone& curve;
  const SchemeResult& previous;
  const ModuleSettings& settings;
  SchemeResult& r;  // its junctions: each run writes those after its first
  std::vector<ModuleTask>& tasks;
  std::vector<ModuleSolution>& sols;
  std::vector<double>& q;  // all joints: each run writes its modules'
};

SchemeResult Scheme::Track(const Backbone& curve, const Pose& X_WB, const SchemeResult& previous) {
  const auto t0 = std::chrono::steady_clock::now();
  SchemeResult r;
  r.method = params_.method;
  Load main_load;
  MainClock main(&main_load);
  auto choose_again = [&] {
    SchemeResult again = SolveFrom(curve, X_WB, &previous.q, -1, false);
    again.rechosen = true;
    again.load.main += main_load;
    again.seconds = Since(t0);
    return again;
  };

  // 1. the main controller segments the curve (Eq. 1)
  main.Start();
  r.segmentation = Segment(chain_, curve, X_WB, params_);
  const Segmentation& seg = r.segmentation;
  const Segmentation& before = previous.segmentation;
  const int m = static_cast<int>(seg.kinds.size());
  main.Stop();
  if (pipeline_.single || seg.kinds != before.kinds || seg.full != before.full ||
      static_cast<int>(previous.junctions.size()) != seg.full + 1 ||
      static_cast<int>(previous.q.size()) != chain_.joints() || static_cast<int>(previous.modules.size()) != m)
    return choose_again();

  // 2. the previous junction choice on this curve: its shifts along the curve from Eq. 1's
  // points, its frames' rolls carried onto the new tangents
  main.Start();
  r.segment_seconds = Since(t0);
  r.warm = true;
  r.junctions.push_back({0, X_WB * chain_.root_offset()});
  for (int j = 1; j <= seg.full; ++j) {
    const EndFrame& was = previous.junctions[j];
    const std::vector<double>& shifts = previous.choice.shifts;
    const double shift = j < seg.full ? (j - 1 < static_cast<int>(shifts.size()) ? shifts[j - 1] : 0.0)
                                      : previous.choice.tip_shift;
    const int lo = r.junctions.back().index + 1;
    const int at = std::clamp(curve.IndexAtArc(curve.arc(seg.end_index[j - 1]) + shift + 1e-12), lo, curve.size() - 1);
    Pose F = was.frame;
    F.p = curve.point(at);
    F.R = MinimalRotation(was.frame.R.col(0), curve.tangent(at)) * was.frame.R;
    r.junctions.push_back({at, F});
  }
  // 3. each module controller's settings: from its previous answer, no extra starts
  ModuleSettings settings = Settings();
  settings.free_end_roll = true;
  settings.refine.starts = 0;
  settings.refine.iterations = std::min(settings.refine.iterations, kTrackRefineIterations);
  std::vector<ModuleTask> tasks(m);
  std::vector<ModuleSolution> sols(m);
  std::vector<double> q(chain_.joints(), 0.0);
  r.load.modules.assign(m, Load());
  r.tick = previous.tick + 1;
  // the runs: about kTrackRunModules full modules each, their first junctions shifted by one
  // every other tick; the last run holds the last full module and whatever follows it
  const int count = (seg.full + kTrackRunModules - 1) / kTrackRunModules;
  std::vector<int> firsts{0};
  for (int i = 1; i < count; ++i) {
    const int b = i * seg.full / count + r.tick % 2;
    if (b > firsts.back() && b < seg.full) firsts.push_back(b);
  }
  firsts.push_back(m);
  const int runs = static_cast<int>(firsts.size()) - 1;
  main.Stop();
  const auto ts = std::chrono::steady_clock::now();

  // 4. the runs side by side; when one misses, the tick again as one run, and when that misses
  // too, the junctions are chosen again
  Tick tick{curve, previous, settings, r, tasks, sols, q};
  const std::vector<EndFrame> kept = r.junctions;
  std::vector<Load> run_main(runs);
  std::vector<char> done(runs, 0);
  pool_->Run(runs, [&](int worker, int i) {  // one run: on this thread; a lost controller is rethrown
    done[i] = TrackRun(tick, firsts[i], firsts[i + 1], i + 1 < runs, worker, &run_main[i]);
  });
  for (const Load& l : run_main) main_load += l;
  if (std::count(done.begin(), done.end(), 0) > 0) {
    if (runs == 1) return choose_again();
    r.junctions = kept;  // the tick again as one run, from the kept junctions
    if (!TrackRun(tick, 0, m, false, -1, &main_load)) return choose_again();
  }
  r.solve_seconds = Since(ts);

  // 4. the robot assembled from the answers
  main.Start();
  Compose(curve, sols.data(), &r);
  for (int j = 0; j < m; ++j) r.load.modules[j] += sols[j].load;
  if (seg.full > 0) {  // the tip frame: its point and tangent, the roll the last module took
    ChainData data(chain_);
    ForwardKinematics(chain_, r.base, r.q.data(), &data);
    Pose& F = r.junctions[seg.full].frame;
    const Eigen::Matrix3d& R = data.frames[seg.full * params_.module_joints].R;
    F.R = MinimalRotation(R.col(0), F.R.col(0)) * R;
  }
  r.solve_tasks = std::move(tasks);
  r.free_roll = true;
  main.Stop();
  r.seconds = Since(t0);
  r.load.main = main_load;
  ReportJunctions(curve, &r);
  const double rms = ModuleShapeRms(r);
  r.reference_rms = previous.reference_rms > 0 ? previous.reference_rms : rms;
  if (rms > kRechooseAbove * r.reference_rms) {
    SchemeResult again = choose_again();
    if (again.all_met && ModuleShapeRms(again) < rms) return again;
    r.load.main += again.load.main;  // tried: its work counts
    for (size_t j = 0; j < r.load.modules.size() && j < again.load.modules.size(); ++j)
      r.load.modules[j] += again.load.modules[j];
  }
  return r;
}

bool Scheme::TrackRun(Tick& t, int first, int last, bool fixed_end, int worker, Load* main_load) const {
  const Backbone& curve = t.curve;
  const Segmentation& seg = t.r.segmentation;
  std::vector<EndFrame>& junctions = t.r.junctions;
  const int nm = params_.module_joints;
  MainClock main(main_load);
  // the main controller's task for module j: one start and one end (already narrowed to its
  // segment), seeded by its previous answer
  Layers layers(junctions.size());
  auto task = [&](int j) {
    main.Start();
    for (int l = j; l <= j + 1 && l < static_cast<int>(layers.size()); ++l) layers[l] = {junctions[l]};
    ModuleTask task = MakeTask(chain_, curve, seg, layers, j, nm, t.settings);
    if (j < seg.controlled()) {
      const ModuleSolution& was = t.previous.modules[j].solution;
      task.q_fit = task.q_seed = was.q;
      task.near_arcs = was.near_arcs;
    }
    if (fixed_end && j + 1 == last) task.settings.free_end_roll = false;
    main.Stop();
    return task;
  };
  // a task solved cold: from a grid fit of its own, with the scheme's extra starts
  auto cold = [&](ModuleTask task) {
    task.q_fit.resize(0);
    task.q_seed.resize(0);
    task.near_arcs.resize(0);
    task.settings.refine = params_.refine;
    return task;
  };
  const int step = ShiftStep(chain_, curve);

  // base to tip, each module from the frame its predecessor reached to its junction's point and
  // tangent (its own end roll), from its previous answer: at its junction's point, else at
  // points shifted along the curve as the survey shifts them, else from a grid fit of its own
  ChainData reached(chain_);  // the frames the modules solved so far reached
  reached.frames[first * nm] = junctions[first].frame;
  for (int j = first; j < last; ++j) {
    if (j > first && j <= seg.full) junctions[j].frame = reached.frames[j * nm];
    t.tasks[j] = task(j);
    Keep(&t.sols[j], SolveOne(worker, t.tasks[j], &t.previous.q));
    if (j < seg.full && t.sols[j].status != SolveStatus::kConverged) {
      if (fixed_end && j + 1 == last) return false;  // the next run starts from this junction
      const EndFrame planned = junctions[j + 1];
      // within kTrackShifts steps of Eq. 1's point (the tip: back only), nearer to it first
      const int eq1 = seg.end_index[j];
      const int lo = std::max(junctions[j].index + 2, eq1 - kTrackShifts * step);
      const int hi = j + 1 < seg.full ? std::min(junctions[j + 2].index - 2, eq1 + kTrackShifts * step) : eq1;
      const int fine = std::max(1, step / kTrackShiftDivisions);
      const int toward = planned.index > eq1 ? -fine : fine;
      for (int k = 1; k <= 2 * kTrackShiftDivisions * kTrackShifts && t.sols[j].status != SolveStatus::kConverged; ++k) {
        const int at = planned.index + (k + 1) / 2 * (k % 2 ? toward : -toward);  // +-1, +-2, ... fine steps
        if (at < lo || at > hi) continue;
        junctions[j + 1] = {at, planned.frame};
        junctions[j + 1].frame.p = curve.point(at);
        junctions[j + 1].frame.R = MinimalRotation(planned.frame.R.col(0), curve.tangent(at)) * planned.frame.R;
        t.tasks[j] = task(j);
        Keep(&t.sols[j], SolveOne(worker, t.tasks[j], &t.previous.q));
      }
      if (t.sols[j].status != SolveStatus::kConverged) {
        junctions[j + 1] = planned;
        t.tasks[j] = cold(task(j));
        Keep(&t.sols[j], SolveOne(worker, t.tasks[j], &t.previous.q));
      }
      if (t.sols[j].status != SolveStatus::kConverged) return false;
    }
    for (int i = 0; i < t.sols[j].q.size(); ++i) t.q[j * nm + i] = t.sols[j].q(i);
    ForwardKinematicsFrom(chain_, t.q.data(), j * nm, (j + 1) * nm, &reached);
  }
  return true;
}

double ModuleShapeRms(const SchemeResult& r) {
  double cost = 0;
  int points = 0;
  for (const ModuleReport& m : r.modules) {
    if (m.kind == ModuleKind::kUncontrolled) continue;
    cost += m.solution.shape_cost;
    points += static_cast<int>(m.solution.q.size()) - (m.kind == ModuleKind::kFull ? 1 : 0);  // a met end is exact
  }
  return points > 0 ? std::sqrt(cost / points) : 0.0;
}

void Scheme::ReportJunctions(const Backbone& curve, SchemeResult* r) const {
  const Segmentation& seg = r->segmentation;
  // the junctions' shifts and rolls from Eq. 1's
  for (int j = 1; j < seg.full; ++j)
    r->choice.shifts.push_back(curve.arc(r->junctions[j].index) - curve.arc(seg.end_index[j - 1]));
  if (seg.full > 0)
    r->choice.tip_shift = curve.arc(r->junctions[seg.full].index) - curve.arc(seg.end_index[seg.full - 1]);
  for (int j = 0; j <= seg.full; ++j) {
    const double roll = RollOf(curve, seg, j, r->junctions[j]) / kDeg;
    r->choice.rolls_deg.push_back(roll > 360 - 1e-7 ? 0.0 : roll);
  }
  r->all_met = MeasureJunctions(chain_, r->base, r->q, curve, r->junctions, r->free_roll, &r->modules, &r->tip_error,
                                &r->tip_angle_error);
}

void Scheme::Measure(const Backbone& curve, SchemeResult* r, bool frechet) const {
  const Segmentation& seg = r->segmentation;
  const int controlled = seg.controlled();
  const int links = std::min(chain_.joints(), controlled * params_.module_joints);
  r->shape = MeasureShape(chain_, r->base, r->q.data(), curve, seg.covered_length, links, frechet);
}

std::vector<ModuleTask> Scheme::Tasks(const Backbone& curve, const Segmentation& seg, const Layers& layers,
                                      int inject_fault_module) const {
  const ModuleSettings settings = Settings();
  std::vector<ModuleTask> tasks;
  for (int j = 0; j < static_cast<int>(seg.kinds.size()); ++j) {
    tasks.push_back(MakeTask(chain_, curve, seg, layers, j, params_.module_joints, settings));
    tasks.back().inject_fault = j == inject_fault_module;
  }
  return tasks;
}

std::vector<Survey> Scheme::SurveyAll(const std::vector<ModuleTask>& tasks, SchemeResult* r,
                                      const std::vector<char>& skip) {
  std::vector<Survey> surveys(tasks.size());
  std::vector<const ModuleTask*> asked;
  std::vector<size_t> at;
  for (size_t j = 0; j < tasks.size(); ++j)
    if (tasks[j].kind != ModuleKind::kUncontrolled && !skip[j]) {
      asked.push_back(&tasks[j]);
      at.push_back(j);
    }
  std::vector<ModuleReply> replies = executor_->Run(ModuleCall::kSurvey, asked, -1);
  for (size_t i = 0; i < at.size(); ++i) {
    if (replies[i].ok) {
      surveys[at[i]] = std::move(replies[i].survey);
    } else {
      surveys[at[i]].index = static_cast<int>(at[i]);  // a failed controller reaches nothing
    }
  }
  for (size_t j = 0; j < surveys.size(); ++j) {
    r->load.modules[j] += surveys[j].load;
    r->choice.tests += surveys[j].tests;
  }
  return surveys;
}

ModuleSolution Scheme::SolveOne(int worker, const ModuleTask& t, const std::vector<double>* previous) const {
  ModuleReply reply = std::move(executor_->Run(ModuleCall::kSolve, {&t}, worker)[0]);
  return reply.ok ? std::move(reply.solution) : Failed(t, reply.error, previous);
}

ModuleSolution Scheme::Failed(const ModuleTask& t, const std::string& why, const std::vector<double>* previous) const {
  // a failed controller: keep the module's previous target and say so
  ModuleSolution s;
  s.index = t.index;
  s.status = SolveStatus::kFailed;
  s.message = why;
  const int n = t.chain.joints();
  const int first = t.index * params_.module_joints;
  s.q.setZero(n);
  if (previous && static_cast<int>(previous->size()) == chain_.joints())
    for (int i = 0; i < n; ++i) s.q(i) = (*previous)[first + i];
  s.q_fit = s.q;
  return s;
}

std::vector<ModuleSolution> Scheme::SolveAll(const std::vector<ModuleTask>& tasks, const std::vector<double>* previous) {
  std::vector<ModuleSolution> sols(tasks.size());
  std::vector<const ModuleTask*> asked;
  for (const ModuleTask& t : tasks) asked.push_back(&t);
  std::vector<ModuleReply> replies = executor_->Run(ModuleCall::kSolve, asked, -1);
  for (size_t j = 0; j < tasks.size(); ++j)
    sols[j] = replies[j].ok ? std::move(replies[j].solution) : Failed(tasks[j], replies[j].error, previous);
  return sols;
}

void Scheme::Repair(SchemeResult* r) {
  const std::vector<ModuleTask>& solve = r->solve_tasks;
  // serial: a module's base depends on every module before it
  const int controlled = r->segmentation.controlled();
  for (int j = 1; j < controlled; ++j) {
    ModuleReport& mr = r->modules[j];
    if (mr.solution.status == SolveStatus::kFailed) continue;
    const Pose X = ReachedBase(chain_, r->base, r->q, mr.first_joint);
    const Pose& planned = r->junctions[j].frame;
    if ((X.p - planned.p).norm() <= kDriftTolerances * params_.wln.tol_pos &&
        RotationAngle(X.R, planned.R) <= kDriftTolerances * params_.wln.tol_rot)
      continue;
    ModuleTask t = Narrow(solve[j], 0, solve[j].ends.empty() ? -1 : 0, ModuleVector(), ModuleVector());
    t.starts[0].frame = X;  // the same segment and end frame, seen from where the base is
    ModuleReply reply = std::move(executor_->Run(ModuleCall::kSolve, {&t}, -1)[0]);
    if (!reply.ok) {
      mr.solution.status = SolveStatus::kFailed;
      mr.solution.message = reply.error;
      continue;
    }
    mr.solution = std::move(reply.solution);
    mr.solution.repaired = true;
    r->load.modules[j] += mr.solution.load;
    ++r->repaired;
    for (int i = 0; i < mr.solution.q.size(); ++i) r->q[mr.first_joint + i] = mr.solution.q(i);
  }
}

SchemeResult Scheme::SolveSingle(const Backbone& curve, const Pose& X_WB) {
  const auto t0 = std::chrono::steady_clock::now();
  SchemeResult r;
  r.method = params_.method;
  r.base = X_WB;
  MainClock main(&r.load.main);
  main.Start();
  r.segmentation = Segment(chain_, curve, X_WB, params_);  // for the report: Eq. 1's modules
  const Segmentation& seg = r.segmentation;
  main.Stop();
  const int n = chain_.joints();
  if (n > kMaxModuleJoints)
    throw std::invalid_argument("method single fits all " + std::to_string(n) +
                                " joints as one controller: at most " + std::to_string(kMaxModuleJoints) +
                                " joints are supported");
  // one controller fits every joint along the whole covered curve (a curve shorter than the
  // robot: the links it covers, the rest straight)
  const double cpu0 = ThreadCpuSeconds();
  const int last = std::min(curve.size() - 1, curve.IndexAtArc(chain_.length()) + 1);
  const int fitted = chain_.JointsCovering(curve.arc(last) - curve.arc(0));
  r.q.assign(n, 0.0);
  GridFitter fitter;
  const FitStats fs = fitter.Fit(chain_, curve, 0, last, seg.frames[0], params_.fit, r.q.data(), fitted);
  Load single;
  single.cpu_seconds = ThreadCpuSeconds() - cpu0;
  single.evaluations = fs.evaluations;
  r.load.modules = {single};
  r.solve_seconds = Since(t0);
  const int nm = params_.module_joints;
  const int m = static_cast<int>(seg.kinds.size());
  r.modules.resize(m);
  for (int j = 0; j < m; ++j) {
    ModuleReport& mr = r.modules[j];
    mr.kind = seg.kinds[j];
    mr.first_joint = j * nm;
    mr.segment_length = seg.segment_length[j];
    mr.solution.index = j;
    mr.solution.q = Eigen::Map<const Eigen::VectorXd>(r.q.data() + j * nm, nm);
    mr.solution.q_fit = mr.solution.q;
  }
  r.modules[0].solution.fit_cost = fs.cost;
  r.modules[0].solution.load = single;
  for (const auto& l : PaperJunctions(seg)) r.junctions.push_back(l[0]);
  r.seconds = Since(t0);
  r.all_met = MeasureJunctions(chain_, r.base, r.q, curve, r.junctions, false, &r.modules, &r.tip_error, &r.tip_angle_error);
  const int controlled = seg.controlled();
  r.shape = MeasureShape(chain_, r.base, r.q.data(), curve, seg.covered_length, std::min(n, controlled * nm));
  return r;
}

TipMoveResult Scheme::MoveTip(const std::vector<double>& q, const Pose& X_WB, const Eigen::Vector3d& tip_W,
                              const Eigen::Vector3d* approach_W) {
  const int n = chain_.joints();
  if (static_cast<int>(q.size()) != n) throw std::invalid_argument("MoveTip: q has the wrong size");
  const int nm = params_.module_joints;
  const int first = n - nm;
  const Chain module = chain_.Sub(first, nm);
  ChainData data(chain_);
  ForwardKinematics(chain_, X_WB, q.data(), &data);
  const Pose base = data.frames[first];
  const std::vector<Pose> before = data.frames;
  Pose target;
  target.p = base.Inverse() * tip_W;
  if (approach_W) target.R = MinimalRotation(Eigen::Vector3d::UnitX(), base.R.transpose() * approach_W->normalized());
  TipMoveResult out;
  out.q = q;
  ModuleVector qm(nm), qfit(nm);
  for (int i = 0; i < nm; ++i) qm(i) = qfit(i) = q[first + i];
  WlnSolver wln(module);
  out.wln = wln.Solve(module, target, params_.wln, qfit.data(), qm.data(),
                      approach_W ? TaskMode::kPositionAxis : TaskMode::kPosition);
  for (int i = 0; i < nm; ++i) out.q[first + i] = qm(i);
  ForwardKinematics(chain_, X_WB, out.q.data(), &data);
  out.tip_error = (data.frames[n].p - tip_W).norm();
  double change = 0;
  for (int i = 0; i < n; ++i) change += (out.q[i] - q[i]) * (out.q[i] - q[i]);
  out.config_change = std::sqrt(change);
  for (int c = 0; c <= first; ++c)
    out.max_body_motion = std::max(out.max_body_motion, (data.frames[c].p - before[c].p).norm());
  return out;
}

}  // namespace hyperfit
