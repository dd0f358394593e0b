// RGB images and PNG files (via lodepng).
#pragma once

#include <string>
#include <vector>

namespace hyperfit {

/// An 8-bit RGB image. Pixel (x, y) is at rgb[3 * (y * width + x) + c]; rows are stored
/// top-down (row 0 is the top of the picture), as in PNG files.
struct Image {
  int width = 0;                   ///< pixels per row
  int height = 0;                  ///< number of rows
  std::vector<unsigned char> rgb;  ///< 3 * width * height bytes, rows top-down

  /// Variance of all channel values (0..255) over the image; near 0 for a blank frame.
  /// Returns 0 for an empty image.
  double Variance() const;
};

/// Writes `img` as an RGB PNG, atomically: the data goes to path + ".tmp", which is then
/// renamed to `path`. Throws std::runtime_error("<path>: ...") on any failure (bad image
/// size, unwritable directory, short write), in which case neither `path` nor the
/// temporary file is left behind (an existing `path` is left untouched).
void WritePng(const std::string& path, const Image& img);

/// Reads a PNG file (any colour type; converted to 8-bit RGB). Throws std::runtime_error
/// "<path>: ..." if the file cannot be read or decoded.
Image ReadPng(const std::string& path);

}  // namespace hyperfit
