// hyperfit: solve, run (simulate + render) and compare scenarios of the modular control scheme.
#include <iostream>
#include <sstream>

#include <CLI/CLI.hpp>

#include "app/commands.h"

int main(int argc, char** argv) {
  CLI::App app{"hyperfit: a testbed for the modular control scheme of hyper-redundant robots"};
  app.require_subcommand(1);
  hf::Overrides o;
  std::string scenario, out, a, b, plot;
  bool no_render = false;
  double tol = 1e-6;
  std::string tip;

  auto add_overrides = [&](CLI::App* c) {
    c->add_option("--method", o.method, "modular | paper | single | fit-only | wln-only");
    c->add_option("--k", o.k, "joints fitted at the same time (1..6)");
    c->add_option("--threads", o.threads, "module-controller threads (0: all cores)");
    c->add_option("--junctions", o.junctions, "paper (Eq. 1 as written) | feasible (planned, default)");
    c->add_option("--beam", o.beam, "junction planner: candidates kept per junction")->check(CLI::Range(1, 1000));
    c->add_option("--rolls", o.rolls, "junction planner: frame rolls tried over [0, 180) deg")->check(CLI::Range(1, 360));
  };
  CLI::App* solve = app.add_subcommand("solve", "solve a scenario's scheme and print the JSON report");
  solve->add_option("scenario", scenario, "scenario file (YAML)")->required();
  add_overrides(solve);
  solve->add_option("--tip", tip, "X,Y,Z: then move the tip there with the last module (paper 2.4)");
  solve->add_option("--bound", o.bound, "also measure the shape bound: N random starts per module, same junctions")
      ->check(CLI::Range(0, 100000));

  CLI::App* run = app.add_subcommand("run", "solve, simulate in MuJoCo, log and render a scenario");
  run->add_option("scenario", scenario, "scenario file (YAML)")->required();
  run->add_option("--out", out, "output folder (default renders/<scenario>)");
  run->add_flag("--no-render", no_render, "logs and summary only");
  run->add_option("--tip", tip, "X,Y,Z: after the shape, move the tip there with the last module");
  add_overrides(run);

  CLI::App* compare = app.add_subcommand("compare", "compare two log.csv or two summary.json files");
  compare->add_option("a", a, "first file")->required();
  compare->add_option("b", b, "second file")->required();
  compare->add_option("--tol", tol, "largest allowed difference");
  compare->add_option("--plot", plot, "write a PNG overlaying both runs' errors (logs only)");

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : hf::kExitBadInput;
  }
  try {
    if (!tip.empty()) {
      std::string t = tip;
      for (char& c : t)
        if (c == ',') c = ' ';
      std::istringstream ss(t);
      double v;
      while (ss >> v) o.tip.push_back(v);
      if (o.tip.size() != 3 || !ss.eof()) throw hf::BadInput("--tip: expected X,Y,Z, got '" + tip + "'");
    }
    if (*solve) return hf::SolveCommand(scenario, o);
    if (*run) return hf::RunCommand(scenario, o, out, !no_render);
    if (*compare) return hf::CompareCommand(a, b, tol, plot);
  } catch (const hf::BadInput& e) {
    std::cerr << "hyperfit: " << e.what() << "\n";
    return hf::kExitBadInput;
  } catch (const std::exception& e) {
    std::cerr << "hyperfit: " << e.what() << "\n";
    return hf::kExitFailed;
  }
  return hf::kExitOk;
}
