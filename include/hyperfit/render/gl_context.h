// Internal to hyperfit_render: an OSMesa context with a MuJoCo mjrContext in it.
#pragma once

#include <vector>

#include <mujoco/mujoco.h>

struct osmesa_context;  // OSMesaContext is `struct osmesa_context*` (GL/osmesa.h)

namespace hyperfit {
namespace internal {

/// Owns one OSMesa context (with its own window buffer of width x height RGBA pixels) and
/// one mjrContext made in it from model `m`; rendering goes to MuJoCo's offscreen buffer.
/// Non-copyable, non-movable (the mjrContext is tied to this object's GL context).
/// Not thread-safe: use from one thread at a time.
class GlContext {
 public:
  /// Creates and makes current the OSMesa context, then calls mjr_makeContext(m, ...) and
  /// selects mjFB_OFFSCREEN. Throws std::runtime_error if the size is not positive or
  /// exceeds the model's offscreen buffer (<visual><global offwidth/offheight>), or if
  /// OSMesa or MuJoCo's renderer fails. `what` prefixes error messages.
  GlContext(const mjModel* m, int width, int height, int fontscale, const char* what);
  ~GlContext();
  GlContext(const GlContext&) = delete;
  GlContext& operator=(const GlContext&) = delete;

  /// Makes this context current on the calling thread and selects the offscreen buffer.
  /// Must precede any GL/mjr call, since several contexts may exist in one process.
  void MakeCurrent();

  /// Reads the width x height RGB pixels at the lower-left of the offscreen buffer into a
  /// top-down buffer (MakeCurrent first).
  std::vector<unsigned char> ReadTopDown();

  int width() const { return width_; }
  int height() const { return height_; }
  mjrContext* con() { return &con_; }

 private:
  void Destroy();

  int width_, height_;
  osmesa_context* ctx_ = nullptr;
  std::vector<unsigned char> buffer_;  // OSMesa's window buffer (unused by MuJoCo's FBO)
  mjrContext con_;
  bool con_made_ = false;
};

}  // namespace internal
}  // namespace hyperfit
