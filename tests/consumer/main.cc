// Loads a model, builds its Chain and prints the tip position at q = 0.
#include <cstdio>
#include <vector>

#include "model/chain.h"
#include "model/mujoco_util.h"

int main(int argc, char** argv) {
  if (argc < 2) return 2;
  hf::MjModelPtr m = hf::LoadModel(argv[1]);
  const hf::Chain chain = hf::Chain::FromModel(m.get(), argv[1]);
  hf::ChainData data(chain);
  std::vector<double> q(chain.joints(), 0.0);
  hf::ForwardKinematics(chain, chain.model_base(), q.data(), &data);
  std::printf("joints %d tip %.6f %.6f %.6f\n", chain.joints(), data.frames.back().p.x(), data.frames.back().p.y(),
              data.frames.back().p.z());
  return 0;
}
