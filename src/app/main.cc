// hyperfit: solve, run (simulate + render) and compare scenarios of the modular control scheme.
#include <cctype>
#include <cmath>
#include <filesystem>
#include <iostream>
#include <sstream>
#include <vector>

#include <CLI/CLI.hpp>

#include "app/commands.h"
#include "app/mpi_app.h"
#include "app/study.h"

namespace {

// an error message on one line, whatever a library put into it
std::string OneLine(std::string s) {
  for (char& c : s)
    if (c == '\n' || c == '\r') c = ' ';
  while (!s.empty() && s.back() == ' ') s.pop_back();
  return s;
}

// a model name: it goes into XML attributes, comments and file names
const CLI::Validator PlainName(
    [](std::string& s) -> std::string {
      bool ok = !s.empty() && s.front() != '-' && s.back() != '-' && s.find("--") == std::string::npos;
      for (char c : s) ok = ok && (std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-');
      return ok ? "" : "'" + s + "' is not a plain name (letters, digits, _ and single - inside)";
    },
    "NAME");

std::string Num(double v) {
  std::ostringstream o;
  o << v;
  return o.str();
}

// a finite number in (lo, hi] or, with `closed`, [lo, hi]
CLI::Validator FiniteIn(double lo, double hi, bool closed) {
  return CLI::Validator(
      [=](std::string& s) -> std::string {
        double v = 0;
        if (!CLI::detail::lexical_cast(s, v)) return "'" + s + "' is not a number";
        if (!std::isfinite(v) || v > hi || (closed ? v < lo : v <= lo))
          return "value " + s + " out of range " + (closed ? "[" : "(") + Num(lo) + ", " + Num(hi) + "]";
        return "";
      },
      "NUMBER");
}

// what the command line sets
struct Options {
  hyperfit::Overrides o;
  std::string scenario, out, a, b, plot, tip, keyframe;
  bool no_render = false;
  double tol = 1e-6;
  std::vector<CLI::Option*> k_opts, thread_opts;  // --k and --threads of solve and run
  bool use_mpi = false;
  double mpi_deadline = 10, mpi_lost = 30;
  hyperfit::StudyOptions st;
  hyperfit::SnakeSpec gen_spec;
  std::string gen_out, gen_scene;
};

// solve's and run's options that override the scenario's scheme (and --mpi)
void AddOverrides(CLI::App* c, Options* op) {
  hyperfit::Overrides& o = op->o;
  c->add_flag("--mpi", op->use_mpi, "module controllers in the other MPI ranks (under mpirun -n N, N >= 2; docs/distributed.md)");
  c->add_option("--mpi-deadline", op->mpi_deadline, "--mpi: seconds a module call may take, else its previous target is kept")
      ->capture_default_str();
  c->add_option("--mpi-lost", op->mpi_lost, "--mpi: seconds without an answer after which a module rank counts as gone")
      ->capture_default_str();
  c->add_option("--method", o.method, "wholebody | modular | paper | single | fit-only | wln-only (default: the scenario's; wholebody)");
  op->k_opts.push_back(c->add_option("--k", o.k, "joints fitted at the same time (1..6)"));
  op->thread_opts.push_back(c->add_option("--threads", o.threads, "module-controller threads (0: all cores)"));
  c->add_option("--junctions", o.junctions, "paper (Eq. 1's junctions only) | candidates (the scenario's candidates; default)");
  c->add_option("--shifts", o.shifts, "junction candidates: positions on each side of Eq. 1's")->check(CLI::Range(0, 20));
  c->add_option("--rolls", o.rolls, "junction candidates: frame rolls over 180 deg")->check(CLI::Range(1, 72));
}

CLI::App* AddSolve(CLI::App& app, Options* op) {
  CLI::App* solve = app.add_subcommand("solve", "solve a scenario's scheme and print the JSON report");
  solve->add_option("scenario", op->scenario, "scenario file (YAML)")->required();
  AddOverrides(solve, op);
  solve->add_option("--tip", op->tip, "X,Y,Z: then move the tip there with the last module (paper 2.4)");
  solve->add_option("--bound", op->o.bound, "also measure the shape bound: N random starts per module, same junctions")
      ->check(CLI::Range(0, 100000));
  solve->add_option("--keyframe", op->keyframe,
                    "also write the solve's q (not a --tip move's) as an MJCF keyframe file, a key named after the "
                    "scenario, to include after the model; joint positions only: the base is fixed, so a solve "
                    "base other than the model's own root pose is not in it (the file says so)");
  return solve;
}

CLI::App* AddRun(CLI::App& app, Options* op) {
  CLI::App* run = app.add_subcommand("run", "solve, simulate in MuJoCo, log and render a scenario");
  run->add_option("scenario", op->scenario, "scenario file (YAML)")->required();
  run->add_option("--out", op->out, "output folder (default renders/<scenario>)");
  run->add_flag("--no-render", op->no_render, "logs and summary only");
  run->add_option("--tip", op->tip, "X,Y,Z: after the shape, move the tip there with the last module");
  AddOverrides(run, op);
  return run;
}

CLI::App* AddStudy(CLI::App& app, Options* op) {
  hyperfit::StudyOptions& st = op->st;
  st.scenario = HYPERFIT_DEFAULT_STUDY_SCENARIO;
  CLI::App* study = app.add_subcommand("study", "solve many random reachable Bezier curves; success rate and failure modes");
  study->add_option("--scenario", st.scenario, "robot and scheme settings (the curve is replaced)")->capture_default_str();
  study->add_option("--curves", st.curves, "number of random curves")->capture_default_str();
  study->add_option("--seed", st.seed, "random seed")->capture_default_str();
  study->add_option("--method", st.method, "wholebody | modular | paper | single | fit-only | wln-only (default: the scenario's)");
  study->add_option("--k", st.k, "joints fitted at the same time (default: the scenario's)");
  study->add_option("--junctions", st.junctions, "paper (Eq. 1's only) | candidates (default: the scenario's)");
  study->add_option("--shifts", st.shifts, "junction candidates: positions on each side of Eq. 1's")->check(CLI::Range(0, 20));
  study->add_option("--rolls", st.rolls, "junction candidates: frame rolls over 180 deg")->check(CLI::Range(1, 72));
  study->add_option("--shape", st.shape_starts,
                    "also check each shape against the single method and the bound of N random starts per module")
      ->check(CLI::Range(0, 10000));
  study->add_option("--repeat", st.repeat, "with --shape: time each curve's solve and the plain scheme's this many times, alternately, and keep the fastest of each")
      ->check(CLI::Range(1, 100))
      ->capture_default_str();
  study->add_option("--jobs", st.jobs, "curves solved at the same time (0: all cores)")->capture_default_str();
  study->add_option("--threads", st.threads, "module-controller threads of each solve, the plain scheme's too (0: all cores)")
      ->check(CLI::Range(0, 256))
      ->capture_default_str();
  study->add_option("--json", st.json, "write every curve's result here");
  study->add_option("--degree", st.generator.degree, "Bezier degree")->capture_default_str();
  study->add_option("--max-curvature", st.generator.max_curvature, "reject curves bending tighter (1/model units)")->capture_default_str();
  study->add_option("--max-turn", st.generator.max_turn_deg, "largest turn of the control polygon per point (deg)")->capture_default_str();
  study->add_flag("--planar", st.generator.planar, "curves in the x-y plane");
  study->add_flag("--progress", st.progress, "a progress line on stderr");
  study->add_flag("--reachable", st.reachable,
                  "robot-made curves instead: splines through the link ends of random joint vectors within "
                  "+-amplitude, solved by every comparison method (the optimum: shape RMS 0)");
  study->add_option("--amplitudes", st.amplitudes_deg, "--reachable: joint amplitudes, deg, in (0, 90]")
      ->delimiter(',')
      ->capture_default_str();
  study->add_flag("--mpi", op->use_mpi, "every curve's module controllers in the other MPI ranks (under mpirun -n N, N >= 2)");
  study->add_option("--mpi-deadline", op->mpi_deadline, "--mpi: seconds a module call may take")->capture_default_str();
  return study;
}

CLI::App* AddGen(CLI::App& app, Options* op) {
  hyperfit::SnakeSpec& spec = op->gen_spec;
  CLI::App* gen = app.add_subcommand("gen", "write a snake robot MJCF (and optionally its scene) from a few parameters");
  gen->add_option("--name", spec.name, "model name")->check(PlainName)->capture_default_str();
  gen->add_option("--joints", spec.joints, "number of hinge joints")->check(CLI::Range(1, 1000))->capture_default_str();
  gen->add_option("--module", spec.module_joints, "joints per module (a boundary site after each)")
      ->check(CLI::Range(1, 1000))
      ->capture_default_str();
  gen->add_option("--pattern", spec.pattern, "the repeating joint axes")
      ->check(CLI::IsMember({"yaw-pitch", "pitch-yaw", "planar", "universal", "yaw-pitch-roll"}))
      ->capture_default_str();
  gen->add_option("--link", spec.link_length, "link length (model units)")->check(FiniteIn(0, 1e6, false))->capture_default_str();
  gen->add_option("--insertion", spec.insertion,
                  "LENGTH > 0: the chain on a carriage, slide joint and position actuator 'insertion' along the "
                  "base's x axis, range [0, LENGTH] (0: none)")
      ->check(FiniteIn(0, 1e6, true))
      ->capture_default_str();
  gen->add_option("--speed-limit", spec.speed_limit, "joint speed limit (rad/s): the range of each joint's rate motor")
      ->check(FiniteIn(0, 1e3, false))
      ->capture_default_str();
  gen->add_option("--out", op->gen_out, "robot MJCF file (default: stdout)");
  gen->add_option("--scene", op->gen_scene, "also write a scene that <include>s the robot file by its file name (same folder)");
  return gen;
}

CLI::App* AddCompare(CLI::App& app, Options* op) {
  CLI::App* compare = app.add_subcommand("compare", "compare two log.csv or two summary.json files");
  compare->add_option("a", op->a, "first file")->required();
  compare->add_option("b", op->b, "second file")->required();
  compare->add_option("--tol", op->tol, "largest allowed difference");
  compare->add_option("--plot", op->plot, "write a PNG overlaying both runs' errors (logs only)");
  return compare;
}

// --tip X,Y,Z: three finite numbers within 1e6; throws BadInput
std::vector<double> ParseTip(const std::string& tip) {
  std::string t = tip;
  for (char& c : t)
    if (c == ',') c = ' ';
  std::istringstream ss(t);
  std::vector<double> xyz;
  double v;
  while (ss >> v) xyz.push_back(v);
  if (xyz.size() != 3 || !ss.eof()) throw hyperfit::BadInput("--tip: expected X,Y,Z, got '" + tip + "'");
  for (double x : xyz)
    if (!std::isfinite(x) || std::abs(x) > 1e6) throw hyperfit::BadInput("--tip: '" + tip + "': values must be finite and within 1e6");
  return xyz;
}

// `hyperfit compare`: its options checked first
int Compare(const Options& op) {
  if (!std::isfinite(op.tol) || op.tol < 0) throw hyperfit::BadInput("--tol: " + std::to_string(op.tol) + " must be finite and >= 0");
  if (!op.plot.empty()) {
    const std::filesystem::path parent = std::filesystem::absolute(op.plot).parent_path();
    if (std::filesystem::is_directory(op.plot)) throw hyperfit::BadInput("--plot: " + op.plot + ": is a folder");
    if (!std::filesystem::is_directory(parent))
      throw hyperfit::BadInput("--plot: " + op.plot + ": folder " + parent.string() + " does not exist");
    hyperfit::CheckOutputFolder("--plot", parent.string());
  }
  return hyperfit::CompareCommand(op.a, op.b, op.tol, op.plot);
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"hyperfit: a testbed for the modular control scheme of hyper-redundant robots"};
  app.set_version_flag("--version", "hyperfit " HYPERFIT_VERSION);
  app.require_subcommand(1);
  Options op;
  const CLI::App* solve = AddSolve(app, &op);
  const CLI::App* run = AddRun(app, &op);
  const CLI::App* study = AddStudy(app, &op);
  const CLI::App* gen = AddGen(app, &op);
  const CLI::App* compare = AddCompare(app, &op);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    if (e.get_exit_code() == 0) return app.exit(e);  // --help
    if (!hyperfit::MpiOtherRank()) std::cerr << "hyperfit: " << e.what() << " (see --help)\n";  // one line, exit code 2
    return hyperfit::kExitBadInput;
  }
  hyperfit::Overrides& o = op.o;
  for (const CLI::Option* opt : op.k_opts) o.has_k = o.has_k || opt->count() > 0;
  for (const CLI::Option* opt : op.thread_opts) o.has_threads = o.has_threads || opt->count() > 0;
  hyperfit::MpiGuard mpi_guard;  // ends MPI after the command, its error printed
  try {
    if (op.use_mpi) {
      const int rank_exit = hyperfit::MpiStart(&argc, &argv, op.mpi_deadline, op.mpi_lost);
      if (rank_exit >= 0) return rank_exit;  // a module rank, done
    }
    if (!op.tip.empty()) o.tip = ParseTip(op.tip);
    if (*solve) return hyperfit::SolveCommand(op.scenario, o, op.keyframe);
    if (*gen) return hyperfit::GenCommand(op.gen_spec, op.gen_out, op.gen_scene);
    if (*run) return hyperfit::RunCommand(op.scenario, o, op.out, !op.no_render);
    if (*study) {
      const int k = op.st.k;
      if (k != 0 && (k < 1 || k > 6)) throw hyperfit::BadInput("--k: " + std::to_string(k) + " out of range [1, 6]");
      return hyperfit::StudyCommand(op.st);
    }
    if (*compare) return Compare(op);
  } catch (const hyperfit::BadInput& e) {
    if (!hyperfit::MpiOtherRank()) std::cerr << "hyperfit: " << OneLine(e.what()) << "\n";  // (rank 0 says it)
    return hyperfit::kExitBadInput;
  } catch (const std::exception& e) {
    if (!hyperfit::MpiOtherRank()) std::cerr << "hyperfit: " << OneLine(e.what()) << "\n";
    return hyperfit::kExitFailed;
  }
  return hyperfit::kExitOk;
}
