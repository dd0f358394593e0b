#include "hyperfit/io/report.h"

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <stdexcept>

#include <unistd.h>

namespace hyperfit {

namespace {

Json LoadReport(const Load& l, bool timings) {
  Json j;
  if (timings) j["cpu_seconds"] = l.cpu_seconds;
  j["evaluations"] = l.evaluations;
  return j;
}

Json TimeReport(const SchemeResult& r) {
  return {{"total", r.seconds},
          {"segment", r.segment_seconds},
          {"survey", r.survey_seconds},
          {"solve", r.solve_seconds},
          {"repair", r.repair_seconds}};
}

}  // namespace

Json SolveTimings(const SchemeResult& r) {
  Json modules = Json::array();
  for (const Load& l : r.load.modules) modules.push_back({{"cpu_seconds", l.cpu_seconds}});
  Json j;
  j["time"] = TimeReport(r);
  j["load"] = {{"main", {{"cpu_seconds", r.load.main.cpu_seconds}}}, {"modules", modules}};
  return j;
}

Json SolveReport(const SchemeResult& r, const Chain& chain, bool timings) {
  Json j;
  j["method"] = ToString(r.method);
  j["q"] = r.q;
  Eigen::Quaterniond qb(r.base.R);
  j["base"] = {{"pos", {r.base.p.x(), r.base.p.y(), r.base.p.z()}}, {"quat", {qb.w(), qb.x(), qb.y(), qb.z()}}};
  j["joint_names"] = Json::array();
  for (int i = 0; i < chain.joints(); ++i) j["joint_names"].push_back(chain.joint_name(i));
  Json mods = Json::array();
  for (size_t m = 0; m < r.modules.size(); ++m) {
    const ModuleReport& mr = r.modules[m];
    const ModuleSolution& s = mr.solution;
    Json e;
    e["module"] = static_cast<int>(m) + 1;
    e["kind"] = ToString(mr.kind);
    e["status"] = ToString(s.status);
    e["fit_cost"] = s.fit_cost;
    e["shape_cost"] = s.shape_cost;
    e["wln_iterations"] = s.wln_iterations;
    e["refine_iterations"] = s.refine_iterations;
    e["starts"] = s.starts;
    e["repaired"] = s.repaired;
    e["junction_pos_error"] = mr.junction_pos_error;
    e["junction_rot_error"] = mr.junction_rot_error;
    e["junction_curve_distance"] = mr.junction_curve_distance;
    e["segment_length"] = mr.segment_length;
    if (!s.message.empty()) e["message"] = s.message;
    mods.push_back(e);
  }
  j["modules"] = mods;
  const JunctionReport& c = r.choice;
  j["junctions"] = {{"surveyed", c.surveyed}, {"complete", c.complete},   {"escalated", c.escalated},
                    {"shifts", c.shifts},     {"tip_shift", c.tip_shift}, {"rolls_deg", c.rolls_deg},
                    {"candidates", c.candidates}, {"tests", c.tests}};
  j["all_constraints_met"] = r.all_met;
  j["repaired_modules"] = r.repaired;
  j["shape"] = {{"rms", r.shape.rms}, {"mean", r.shape.mean}, {"max", r.shape.max}, {"frechet", r.shape.frechet},
                {"points", r.shape.points}};
  j["tip_error"] = r.tip_error;
  j["tip_angle_error"] = r.tip_angle_error;
  j["covered_length"] = r.segmentation.covered_length;
  j["ignored_length"] = r.segmentation.ignored_length;
  j["controlled_modules"] = r.segmentation.controlled_modules;
  Json modules_load = Json::array();
  for (const Load& l : r.load.modules) modules_load.push_back(LoadReport(l, timings));
  j["load"] = {{"main", LoadReport(r.load.main, timings)}, {"modules", modules_load}};
  if (timings) j["time"] = TimeReport(r);
  return j;
}

void MakeDirs(const std::string& dir) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec || !std::filesystem::is_directory(dir)) throw std::runtime_error(dir + ": cannot create output folder: " + ec.message());
}

void WriteFileAtomic(const std::string& path, const std::string& text) {
  const std::string tmp = path + ".tmp" + std::to_string(::getpid());
  FILE* f = std::fopen(tmp.c_str(), "wb");
  if (!f) throw std::runtime_error(path + ": cannot write: " + std::strerror(errno));
  const bool ok = std::fwrite(text.data(), 1, text.size(), f) == text.size();
  const bool closed = std::fclose(f) == 0;
  if (!ok || !closed) {
    std::remove(tmp.c_str());
    throw std::runtime_error(path + ": cannot write: short write");
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0) {
    const std::string why = std::strerror(errno);
    std::remove(tmp.c_str());
    throw std::runtime_error(path + ": cannot write: " + why);
  }
}

}  // namespace hyperfit
