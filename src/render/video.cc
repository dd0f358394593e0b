#include "hyperfit/render/video.h"

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <stdexcept>
#include <vector>

#include <fcntl.h>
#include <sys/wait.h>
#include <unistd.h>

namespace hyperfit {
namespace {

// full path of `name` on PATH, or empty
std::string FindOnPath(const std::string& name) {
  const char* path = std::getenv("PATH");
  if (!path) return "";
  std::string p = path;
  size_t start = 0;
  while (start <= p.size()) {
    size_t end = p.find(':', start);
    if (end == std::string::npos) end = p.size();
    std::string dir = p.substr(start, end - start);
    if (dir.empty()) dir = ".";
    const std::string candidate = dir + "/" + name;
    if (access(candidate.c_str(), X_OK) == 0) return candidate;
    start = end + 1;
  }
  return "";
}

// Runs argv (argv[0] a full path) with stdin from /dev/null, waits for it and returns its
// wait status; `output` gets the start of what it wrote to stdout and stderr. Throws
// std::runtime_error (naming out_path) when it cannot be started.
int RunCapturingOutput(const std::vector<char*>& argv, const std::string& out_path, std::string* output) {
  int err_pipe[2];
  if (pipe(err_pipe) != 0) {
    throw std::runtime_error(out_path + ": pipe failed: " + std::strerror(errno));
  }
  const pid_t pid = fork();
  if (pid < 0) {
    const int e = errno;
    close(err_pipe[0]);
    close(err_pipe[1]);
    throw std::runtime_error(out_path + ": fork failed: " + std::strerror(e));
  }
  if (pid == 0) {  // child: only async-signal-safe calls
    dup2(err_pipe[1], STDERR_FILENO);
    dup2(err_pipe[1], STDOUT_FILENO);
    close(err_pipe[0]);
    close(err_pipe[1]);
    const int devnull = open("/dev/null", O_RDONLY);
    if (devnull >= 0) dup2(devnull, STDIN_FILENO);
    execv(argv[0], argv.data());
    _exit(127);
  }
  close(err_pipe[1]);
  char buf[4096];
  for (;;) {
    const ssize_t n = read(err_pipe[0], buf, sizeof(buf));
    if (n > 0) {
      if (output->size() < 8192) output->append(buf, static_cast<size_t>(n));
    } else if (n == 0 || errno != EINTR) {
      break;
    }
  }
  close(err_pipe[0]);
  int status = 0;
  while (waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  return status;
}

}  // namespace

bool FfmpegAvailable() { return !FindOnPath("ffmpeg").empty(); }

bool EncodeMp4(const std::string& frame_pattern, double fps, const std::string& out_path) {
  const std::string ffmpeg = FindOnPath("ffmpeg");
  if (ffmpeg.empty()) return false;
  if (!(fps > 0) || !std::isfinite(fps)) {
    throw std::runtime_error(out_path + ": invalid frame rate " + std::to_string(fps));
  }
  const std::string tmp = out_path + ".tmp";
  char rate[64];
  std::snprintf(rate, sizeof(rate), "%.6g", fps);
  std::vector<std::string> args = {
      ffmpeg, "-nostdin", "-hide_banner", "-loglevel", "error", "-y", "-framerate", rate,
      "-i", frame_pattern,
      // H.264 in yuv420p needs even sizes
      "-vf", "pad=ceil(iw/2)*2:ceil(ih/2)*2", "-c:v", "libx264", "-pix_fmt", "yuv420p",
      "-movflags", "+faststart", "-f", "mp4", tmp};
  std::vector<char*> argv;
  for (std::string& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);

  std::string output;
  const int status = RunCapturingOutput(argv, out_path, &output);
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) {
    std::remove(tmp.c_str());
    while (!output.empty() && (output.back() == '\n' || output.back() == '\r')) output.pop_back();
    throw std::runtime_error(out_path + ": ffmpeg failed (" +
                             (WIFEXITED(status) ? "exit status " + std::to_string(WEXITSTATUS(status))
                                                : std::string("killed")) +
                             ")" + (output.empty() ? "" : ": " + output));
  }
  if (std::rename(tmp.c_str(), out_path.c_str()) != 0) {
    const int e = errno;
    std::remove(tmp.c_str());
    throw std::runtime_error(out_path + ": cannot rename " + tmp + ": " + std::strerror(e));
  }
  return true;
}

}  // namespace hyperfit
