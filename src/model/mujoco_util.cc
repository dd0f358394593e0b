#include "hyperfit/model/mujoco_util.h"

#include <algorithm>
#include <atomic>
#include <cstdio>
#include <fstream>
#include <mutex>

#include <stdlib.h>

namespace hyperfit {
namespace {

std::atomic<long> g_warnings{0};
std::mutex g_warning_mutex;
std::string g_last_warning;

void ErrorHandler(const char* msg) { throw MujocoError(std::string("MuJoCo error: ") + msg); }

void WarningHandler(const char* msg) {
  g_warnings.fetch_add(1);
  std::lock_guard<std::mutex> lock(g_warning_mutex);
  g_last_warning = msg;
}

}  // namespace

void InstallMujocoHandlers() {
  static std::once_flag once;
  std::call_once(once, [] {
    mju_user_error = ErrorHandler;
    mju_user_warning = WarningHandler;
  });
}

long MujocoWarningCount() { return g_warnings.load(); }

std::string LastMujocoWarning() {
  std::lock_guard<std::mutex> lock(g_warning_mutex);
  return g_last_warning;
}

void ResetMujocoWarnings() {
  g_warnings.store(0);
  std::lock_guard<std::mutex> lock(g_warning_mutex);
  g_last_warning.clear();
}

MjModelPtr LoadModel(const std::string& path) {
  InstallMujocoHandlers();
  {
    std::ifstream probe(path);
    if (!probe) throw std::runtime_error(path + ": cannot open model file");
  }
  char error[1024] = "";
  mjModel* m = nullptr;
  try {
    m = mj_loadXML(path.c_str(), nullptr, error, sizeof(error));
  } catch (const MujocoError& e) {
    throw std::runtime_error(path + ": " + e.what());
  }
  if (!m) {
    std::string msg = error;  // one line: MuJoCo's message spans several
    for (char& c : msg)
      if (c == '\n') c = ' ';
    while (!msg.empty() && msg.back() == ' ') msg.pop_back();
    throw std::runtime_error(path + ": MuJoCo rejected the model: " + msg);
  }
  return MjModelPtr(m);
}

MjModelPtr LoadModelFromString(const std::string& xml) {
  // a temporary file keeps this independent of the VFS API, which changed in MuJoCo 3
  char path[] = "/tmp/hyperfit_inline_XXXXXX";
  int fd = mkstemp(path);
  if (fd < 0) throw std::runtime_error("inline model: cannot create a temporary file");
  FILE* f = fdopen(fd, "w");
  std::fwrite(xml.data(), 1, xml.size(), f);
  std::fclose(f);
  try {
    MjModelPtr m = LoadModel(path);
    std::remove(path);
    return m;
  } catch (const std::exception& e) {
    std::remove(path);
    std::string msg = e.what();
    const std::string prefix = std::string(path) + ": ";
    if (msg.compare(0, prefix.size(), prefix) == 0) msg = msg.substr(prefix.size());
    throw std::runtime_error("inline model: " + msg);
  }
}

// a rate feed-forward motor: a joint actuator of fixed gain and no bias (its force gear * ctrl)
bool IsRateMotor(const mjModel* m, int a) {
  return m->actuator_trntype[a] == mjTRN_JOINT && m->actuator_biastype[a] == mjBIAS_NONE &&
         m->actuator_gaintype[a] == mjGAIN_FIXED && m->actuator_ctrllimited[a];
}

int RateMotorOf(const mjModel* m, int jid) {
  for (int a = 0; a < m->nu; ++a)
    if (IsRateMotor(m, a) && m->actuator_trnid[2 * a] == jid) return a;
  return -1;
}

double DeclaredSpeedLimit(const mjModel* m, const Chain& chain) {
  double limit = 0;
  for (int i = 0; i < chain.joints(); ++i) {
    if (chain.dof_adr(i) < 0 || chain.dof_adr(i) >= m->nv) return 0;
    const int a = RateMotorOf(m, m->dof_jntid[chain.dof_adr(i)]);
    if (a < 0) return 0;
    const double hi = std::min(-m->actuator_ctrlrange[2 * a], m->actuator_ctrlrange[2 * a + 1]);
    limit = i == 0 ? hi : std::min(limit, hi);
  }
  return limit > 0 ? limit : 0;
}

double JointSpeedLimit(const mjModel* m, const Chain& chain) {
  const double declared = DeclaredSpeedLimit(m, chain);
  return declared > 0 ? declared : kDefaultSpeedLimit;
}

}  // namespace hyperfit
