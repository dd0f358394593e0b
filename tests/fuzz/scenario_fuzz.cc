// libFuzzer target: the scenario parser (LoadScenario), the curve it describes (BuildCurve)
// and its motion (BuildMotion, sampled at its start and end). Every input must give a Scenario
// or a one-line ScenarioError: any other exception, a crash, a sanitizer report or a
// multi-line message is a finding.
#include <unistd.h>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>

#include "fuzz_util.h"
#include "hyperfit/io/scenario.h"

namespace {

namespace fs = std::filesystem;

// A private folder tree in which the relative model paths of the seed scenarios resolve:
// <tmp>/a/b/c/in.yaml with <tmp>/models and <tmp>/a/b/models -> the source models/.
std::string InputPath() {
  static const std::string path = [] {
    const fs::path root = fs::temp_directory_path() / ("hyperfit_fuzz_scenario_" + std::to_string(::getpid()));
    fs::create_directories(root / "a/b/c");
    std::error_code ec;
    for (const fs::path& link : {root / "models", root / "a/b/models"}) {
      fs::remove(link, ec);
      fs::create_directory_symlink(fs::path(HYPERFIT_SOURCE_DIR) / "models", link, ec);
    }
    return (root / "a/b/c/in.yaml").string();
  }();
  return path;
}

void CheckMessage(const char* what) {
  HF_FUZZ_CHECK(std::strchr(what, '\n') == nullptr && std::strchr(what, '\r') == nullptr, "multi-line message: %s", what);
  HF_FUZZ_CHECK(std::strlen(what) > 0, "empty message");
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string path = InputPath();
  {
    std::ofstream f(path, std::ios::binary | std::ios::trunc);
    f.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
  }
  hyperfit::Scenario s;
  try {
    s = hyperfit::LoadScenario(path);
  } catch (const hyperfit::ScenarioError& e) {
    CheckMessage(e.what());
    return 0;
  }
  try {
    const hyperfit::Backbone c = hyperfit::BuildCurve(s);
    HF_FUZZ_CHECK(c.size() >= 2 && std::isfinite(c.length()) && c.length() > 0, "bad curve of %d points", c.size());
    // the motion (the 24-joint snake's length), at its start and its end
    const hyperfit::Pose base = hyperfit::BuildBase(s, c, hyperfit::Pose{});
    const hyperfit::Motion m = hyperfit::BuildMotion(s, c, base, 36);
    for (const double t : {0.0, m.duration()}) {
      const hyperfit::Motion::Sample x = m.At(t);
      HF_FUZZ_CHECK(x.curve.size() >= 2 && (x.curve.point(0) - x.base.p).norm() < 1e-6 && x.base.p.allFinite(),
                    "bad motion sample at t = %g", t);
    }
  } catch (const hyperfit::ScenarioError& e) {
    CheckMessage(e.what());
  }
  return 0;
}
