// Edited copies of vendored C3D files, made in memory for tests (write them with TempDir::write).
#pragma once

#include <gtest/gtest.h>

#include <cstring>
#include <string>

#include "io/temp_files.hpp"
#include "tandem/io/c3d.hpp"

namespace tandem::test {

/// The bytes of the C3D file at `path` (Intel float storage) with `label`'s coordinates set to exactly
/// 0 in frames [from, to] (0-based), its residual word kept (>= 0: the point is "valid" by the
/// residual), as writers that mark an occlusion only by zero coordinates store it.
/// Where the frames of a C3D file's bytes are (Intel float storage): from its header, the first frame's
/// byte offset, the bytes per frame, the points per frame and the analog words per frame.
struct C3dFrameLayout {
  std::size_t start = 0, frame_bytes = 0;
  long points = 0, analog_words = 0;
  std::size_t frame(long i) const { return start + static_cast<std::size_t>(i) * frame_bytes; }
};

inline C3dFrameLayout c3d_frame_layout(const std::string& b) {
  auto u16 = [&](std::size_t o) { return static_cast<long>(static_cast<unsigned char>(b[o]) | (static_cast<unsigned char>(b[o + 1]) << 8)); };
  C3dFrameLayout l;
  l.points = u16(2);
  l.analog_words = u16(4);
  l.start = static_cast<std::size_t>((u16(16) - 1) * 512);
  l.frame_bytes = static_cast<std::size_t>(4 * (4 * l.points + l.analog_words));
  return l;
}

inline std::string c3d_with_zero_marker(const std::string& path, const std::string& label, long from, long to) {
  std::string b = slurp(path);
  const io::C3dFile f = io::read_c3d(path);
  EXPECT_TRUE(f.float_storage);
  const C3dFrameLayout l = c3d_frame_layout(b);
  const int p = f.point_index(label);
  EXPECT_GE(p, 0);
  for (long i = from; i <= to; ++i) {
    const std::size_t o = l.frame(i) + static_cast<std::size_t>(16 * p);
    float w;
    std::memcpy(&w, &b[o + 12], 4);
    EXPECT_GE(w, 0.0f) << "frame " << i << " of " << label << " must be valid in " << path;
    std::memset(&b[o], 0, 12);  // x, y, z = +0.0f; the residual word stays
  }
  return b;
}

/// The bytes of the C3D file at `path` (Intel float storage) with every analog word of every frame set
/// to 0 (force plates that never see a foot, when the file's analog offsets are 0).
inline std::string c3d_with_zero_analog(const std::string& path) {
  std::string b = slurp(path);
  const io::C3dFile f = io::read_c3d(path);
  EXPECT_TRUE(f.float_storage);
  const C3dFrameLayout l = c3d_frame_layout(b);
  EXPECT_GT(l.analog_words, 0);
  for (long i = 0; i < f.frames; ++i)
    std::memset(&b[l.frame(i) + static_cast<std::size_t>(16 * l.points)], 0, static_cast<std::size_t>(4 * l.analog_words));
  return b;
}

}  // namespace tandem::test
