// MP4 encoding of rendered frames with the ffmpeg command-line tool (optional at run time).
#pragma once

#include <string>

namespace hyperfit {

/// True if an executable `ffmpeg` is on PATH.
bool FfmpegAvailable();

/// Encodes the PNG frames matching `frame_pattern` (an ffmpeg image-sequence pattern such as
/// "dir/frame_%05d.png", numbered from 0 or 1) into an H.264 MP4 at `fps` frames per second.
/// Returns false, doing nothing, if ffmpeg is not on PATH. Writes out_path + ".tmp" and
/// renames it to `out_path` on success. Throws std::runtime_error("<out_path>: ...", with
/// ffmpeg's error output) if fps is not positive or ffmpeg fails; no partial file is left.
bool EncodeMp4(const std::string& frame_pattern, double fps, const std::string& out_path);

}  // namespace hyperfit
