#include "hyperfit/render/image.h"

#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <stdexcept>

#include <lodepng.h>

namespace hyperfit {
namespace {

struct FreeDeleter {
  void operator()(unsigned char* p) const { std::free(p); }
};

[[noreturn]] void Fail(const std::string& path, const std::string& what) {
  throw std::runtime_error(path + ": " + what);
}

}  // namespace

double Image::Variance() const {
  if (rgb.empty()) return 0.0;
  double sum = 0.0, sum2 = 0.0;
  for (unsigned char v : rgb) {
    sum += v;
    sum2 += static_cast<double>(v) * v;
  }
  const double n = static_cast<double>(rgb.size());
  const double mean = sum / n;
  const double var = sum2 / n - mean * mean;
  return var > 0.0 ? var : 0.0;
}

void WritePng(const std::string& path, const Image& img) {
  if (img.width <= 0 || img.height <= 0 ||
      img.rgb.size() != 3u * static_cast<size_t>(img.width) * static_cast<size_t>(img.height)) {
    Fail(path, "invalid image (" + std::to_string(img.width) + "x" + std::to_string(img.height) +
                   ", " + std::to_string(img.rgb.size()) + " bytes)");
  }
  unsigned char* raw = nullptr;
  size_t size = 0;
  const unsigned err = lodepng_encode24(&raw, &size, img.rgb.data(), static_cast<unsigned>(img.width),
                                        static_cast<unsigned>(img.height));
  std::unique_ptr<unsigned char, FreeDeleter> png(raw);
  if (err) Fail(path, std::string("PNG encoding failed: ") + lodepng_error_text(err));

  const std::string tmp = path + ".tmp";
  FILE* f = std::fopen(tmp.c_str(), "wb");
  if (!f) Fail(path, std::string("cannot open ") + tmp + " for writing: " + std::strerror(errno));
  bool ok = std::fwrite(png.get(), 1, size, f) == size;
  int saved_errno = errno;
  if (std::fflush(f) != 0 && ok) {
    ok = false;
    saved_errno = errno;
  }
  if (std::fclose(f) != 0 && ok) {
    ok = false;
    saved_errno = errno;
  }
  if (!ok) {
    std::remove(tmp.c_str());
    Fail(path, std::string("write failed: ") + std::strerror(saved_errno));
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0) {
    saved_errno = errno;
    std::remove(tmp.c_str());
    Fail(path, std::string("cannot rename ") + tmp + ": " + std::strerror(saved_errno));
  }
}

Image ReadPng(const std::string& path) {
  unsigned char* raw = nullptr;
  unsigned w = 0, h = 0;
  const unsigned err = lodepng_decode24_file(&raw, &w, &h, path.c_str());
  std::unique_ptr<unsigned char, FreeDeleter> data(raw);
  if (err) Fail(path, std::string("cannot read PNG: ") + lodepng_error_text(err));
  Image img;
  img.width = static_cast<int>(w);
  img.height = static_cast<int>(h);
  img.rgb.assign(data.get(), data.get() + 3u * static_cast<size_t>(w) * h);
  return img;
}

}  // namespace hyperfit
