#include "hyperfit/model/mujoco_util.h"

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

}  // namespace hyperfit
