// A robot longer than an MJCF can be (MuJoCo 2.2.2's parser nests at most 100 elements): the
// generator's 96-joint snake joined end to end into JOINTS joints, on a helix whose pitch
// breathes from tick to tick. Rank 0 solves it on its threads and then through the other ranks
// (the cold solve and TICKS control ticks) and compares q bit for bit; it prints one JSON line:
// whether every q was equal, the per-rank counters of the solve and per tick.
//
//   mpirun -n R mpi_chain_check [JOINTS [TICKS]]     (R >= 2; exit 0 if equal, 1 if not)
#include <cmath>
#include <cstdio>
#include <cstring>
#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include "hyperfit/curve/backbone.h"
#include "hyperfit/dist/mpi_executor.h"
#include "hyperfit/model/mujoco_util.h"
#include "hyperfit/model/snake_generator.h"
#include "hyperfit/scheme/scheme.h"

using namespace hyperfit;

namespace {

Chain Snake(int joints) {
  constexpr int kPart = 96;
  SnakeSpec spec;
  spec.module_joints = 8;
  spec.joints = std::min(joints, kPart);
  spec.name = "snake" + std::to_string(spec.joints);
  MjModelPtr m = LoadModelFromString(SnakeXml(spec));
  const Chain part = Chain::FromModel(m.get(), spec.name);
  Chain c = part;
  for (int i = kPart; i < joints; i += kPart) c = Chain::Concat(c, part.Sub(0, kPart));
  return c;
}

// the helix of radius 6 whose pitch is 4 + sin(phase): as long as the robot plus half a link
Backbone Helix(const Chain& chain, double phase) {
  const double pitch = 4 + std::sin(phase);
  const double length = chain.length() + 0.75;
  return HelixBackbone(6, pitch, length / std::hypot(2 * M_PI * 6, pitch), Eigen::Vector3d::Zero(), 0.02);
}

bool Same(const std::vector<double>& a, const std::vector<double>& b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(double)) == 0;
}

}  // namespace

int main(int argc, char** argv) {
  MpiSession session(&argc, &argv);
  if (session.rank() != 0) return session.Serve();
  const int joints = argc > 1 ? std::atoi(argv[1]) : 384;
  const int ticks = argc > 2 ? std::atoi(argv[2]) : 3;
  if (joints < 8 || joints % 8 != 0 || (joints > 96 && joints % 96 != 0) || ticks < 0) {
    std::cerr << "mpi_chain_check: JOINTS must be a multiple of 8 (above 96: of 96), TICKS >= 0\n";
    return 2;
  }
  const Chain chain = Snake(joints);
  SchemeParams params;
  params.base_roll = false;  // the base is bolted down: the ticks keep its pose
  params.threads = 0;
  const Backbone first = Helix(chain, 0);
  Pose base;
  base.p = first.point(0);
  base.R = MinimalRotation(Eigen::Vector3d::UnitX(), first.tangent(0));

  Scheme local(chain, params), ranked(chain, params);
  std::shared_ptr<MpiExecutor> mpi = session.Executor(joints / params.module_joints, MpiOptions());
  ranked.UseExecutor(mpi);
  SchemeResult a = local.Solve(first, base), b = ranked.Solve(first, base);
  bool equal = Same(a.q, b.q);
  const nlohmann::ordered_json solve_report = mpi->Report();
  mpi->TickRow();
  std::vector<std::vector<double>> rows;
  for (int t = 1; t <= ticks; ++t) {
    const Backbone c = Helix(chain, 2 * M_PI * t / 50.0);
    a = local.Track(c, base, a);
    b = ranked.Track(c, base, b);
    equal = equal && Same(a.q, b.q);
    rows.push_back(mpi->TickRow());
  }
  nlohmann::ordered_json out;
  out["joints"] = joints;
  out["modules"] = joints / params.module_joints;
  out["ranks"] = session.size();
  out["ticks"] = ticks;
  out["equal"] = equal;
  out["all_met"] = b.all_met;
  out["shape_rms"] = b.shape.rms;
  out["solve"] = solve_report;
  nlohmann::ordered_json per_tick = nlohmann::ordered_json::object();
  const std::vector<std::string> cols = mpi->TickColumns();
  for (size_t c = 0; c < cols.size(); ++c) {
    nlohmann::ordered_json v = nlohmann::ordered_json::array();
    for (const auto& r : rows) v.push_back(r[c]);
    per_tick[cols[c]] = v;
  }
  out["per_tick"] = per_tick;
  out["after"] = mpi->Report();
  std::cout << out.dump() << "\n";
  return equal ? 0 : 1;
}
