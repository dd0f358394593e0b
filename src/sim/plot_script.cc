#include "hyperfit/sim/plot_script.h"

#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <filesystem>

#ifndef HYPERFIT_SCRIPTS_DIR
#error "HYPERFIT_SCRIPTS_DIR must name the source tree's scripts/ folder"
#endif
#ifndef HYPERFIT_PYTHON3
#define HYPERFIT_PYTHON3 "python3"
#endif

namespace hyperfit {

namespace {

// exit status of the plot script when matplotlib cannot be imported
constexpr int kNoMatplotlib = 3;

std::string LastLine(const std::string& text) {
  size_t end = text.find_last_not_of("\r\n");
  if (end == std::string::npos) return "";
  const size_t start = text.rfind('\n', end);
  return text.substr(start == std::string::npos ? 0 : start + 1, end + 1 - (start == std::string::npos ? 0 : start + 1));
}

// Runs argv (no shell) with stdout and stderr captured; returns the exit status, 127 if the
// program could not be started, 128 + signal if it was killed.
int RunCaptured(const std::vector<std::string>& argv, std::string* output) {
  int fds[2];
  if (::pipe(fds) != 0) throw std::runtime_error(std::string("plot: cannot make a pipe: ") + std::strerror(errno));
  std::vector<char*> args;
  for (const std::string& a : argv) args.push_back(const_cast<char*>(a.c_str()));
  args.push_back(nullptr);
  const pid_t pid = ::fork();
  if (pid < 0) {
    ::close(fds[0]);
    ::close(fds[1]);
    throw std::runtime_error(std::string("plot: cannot start a process: ") + std::strerror(errno));
  }
  if (pid == 0) {
    ::dup2(fds[1], STDOUT_FILENO);
    ::dup2(fds[1], STDERR_FILENO);
    ::close(fds[0]);
    ::close(fds[1]);
    ::execvp(args[0], args.data());
    ::_exit(127);
  }
  ::close(fds[1]);
  char buf[4096];
  for (;;) {
    const ssize_t n = ::read(fds[0], buf, sizeof buf);
    if (n > 0) {
      output->append(buf, static_cast<size_t>(n));
    } else if (n == 0 || errno != EINTR) {
      break;
    }
  }
  ::close(fds[0]);
  int status = 0;
  while (::waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  if (WIFEXITED(status)) return WEXITSTATUS(status);
  if (WIFSIGNALED(status)) return 128 + WTERMSIG(status);
  return 1;
}

void RunPlot(std::vector<std::string> args) {
  const std::string python = PlotPython(), script = PlotScript();
  std::error_code ec;
  if (!std::filesystem::exists(script, ec)) throw PlotUnavailable("no plot script " + script);
  args.insert(args.begin(), {python, script});
  std::string output;
  const int rc = RunCaptured(args, &output);
  if (rc == 0) return;
  const std::string last = LastLine(output);
  if (rc == 127) throw PlotUnavailable("cannot run " + python + " (set HYPERFIT_PYTHON to a Python 3 with matplotlib)");
  if (rc == kNoMatplotlib) throw PlotUnavailable(last.empty() ? "matplotlib is not installed" : last);
  throw std::runtime_error(last.empty() ? script + " failed (exit status " + std::to_string(rc) + ")" : last);
}

}  // namespace

std::string PlotPython() {
  const char* env = std::getenv("HYPERFIT_PYTHON");
  return env && *env ? env : HYPERFIT_PYTHON3;
}

std::string PlotScript() {
  const char* env = std::getenv("HYPERFIT_PLOT_SCRIPT");
  return env && *env ? env : std::string(HYPERFIT_SCRIPTS_DIR) + "/plot_log.py";
}

void PlotRunErrors(const std::string& log_csv, const std::string& summary_json, const std::string& title,
                   const std::string& out_png) {
  std::vector<std::string> args{log_csv, "--out", out_png};
  if (!summary_json.empty()) args.insert(args.end(), {"--summary", summary_json});
  if (!title.empty()) args.insert(args.end(), {"--title", title});
  RunPlot(args);
}

void PlotCompareErrors(const std::string& a_csv, const std::string& b_csv, const std::string& out_png) {
  RunPlot({a_csv, b_csv, "--out", out_png});
}

}  // namespace hyperfit
