// hyperfit_gen: writes a snake robot MJCF (and optionally its scene) from a few parameters.
#include <cstdio>
#include <fstream>
#include <iostream>
#include <string>

#include "hyperfit/model/snake_generator.h"

namespace {

void Usage() {
  std::cerr << "usage: hyperfit_gen [--name NAME] [--joints N] [--module N] [--pattern P] [--link L]\n"
               "                    [--insertion LENGTH] [--out FILE] [--scene FILE]\n"
               "  P: yaw-pitch (default), pitch-yaw, planar, universal, yaw-pitch-roll\n"
               "  --insertion LENGTH: the chain on a carriage, slide joint and position actuator\n"
               "  'insertion' along the base's x axis, range [0, LENGTH] (0: none, the default)\n"
               "  without --out the robot MJCF goes to stdout; --scene also writes a scene\n"
               "  that <include>s the robot file (by its file name, same folder).\n";
}

bool WriteFile(const std::string& path, const std::string& text) {
  const std::string tmp = path + ".tmp";
  {
    std::ofstream f(tmp, std::ios::binary);
    if (!(f << text) || !f.flush()) return false;
  }
  return std::rename(tmp.c_str(), path.c_str()) == 0;
}

}  // namespace

int main(int argc, char** argv) {
  hyperfit::SnakeSpec spec;
  std::string out, scene;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto value = [&]() -> std::string {
      if (i + 1 >= argc) {
        std::cerr << "hyperfit_gen: " << a << " needs a value\n";
        std::exit(2);
      }
      return argv[++i];
    };
    try {
      if (a == "--name") spec.name = value();
      else if (a == "--joints") spec.joints = std::stoi(value());
      else if (a == "--module") spec.module_joints = std::stoi(value());
      else if (a == "--pattern") spec.pattern = value();
      else if (a == "--link") spec.link_length = std::stod(value());
      else if (a == "--insertion") spec.insertion = std::stod(value());
      else if (a == "--out") out = value();
      else if (a == "--scene") scene = value();
      else if (a == "-h" || a == "--help") { Usage(); return 0; }
      else { std::cerr << "hyperfit_gen: unknown option " << a << "\n"; Usage(); return 2; }
    } catch (const std::exception&) {
      std::cerr << "hyperfit_gen: bad value for " << a << "\n";
      return 2;
    }
  }
  try {
    const std::string robot = hyperfit::SnakeXml(spec);
    if (out.empty()) {
      std::cout << robot;
    } else if (!WriteFile(out, robot)) {
      std::cerr << "hyperfit_gen: " << out << ": cannot write\n";
      return 1;
    }
    if (!scene.empty()) {
      const std::string file = out.empty() ? spec.name + ".xml" : out.substr(out.find_last_of('/') + 1);
      if (!WriteFile(scene, hyperfit::SceneXml(spec, file))) {
        std::cerr << "hyperfit_gen: " << scene << ": cannot write\n";
        return 1;
      }
    }
  } catch (const std::exception& e) {
    std::cerr << "hyperfit_gen: " << e.what() << "\n";
    return 2;
  }
  return 0;
}
