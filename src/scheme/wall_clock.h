// Wall time of the scheme's stages (the results' *_seconds).
#pragma once

#include <chrono>

namespace hyperfit {

/// Wall seconds since `t0`.
inline double Since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

}  // namespace hyperfit
