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
inline std::string c3d_with_zero_marker(const std::string& path, const std::string& label, long from, long to) {
  std::string b = slurp(path);
  const io::C3dFile f = io::read_c3d(path);
  EXPECT_TRUE(f.float_storage);
  auto u16 = [&](std::size_t o) { return static_cast<long>(static_cast<unsigned char>(b[o]) | (static_cast<unsigned char>(b[o + 1]) << 8)); };
  const long npoints = u16(2), analog_words = u16(4), data_block = u16(16);
  const long frame_bytes = 4 * (4 * npoints + analog_words);
  const int p = f.point_index(label);
  EXPECT_GE(p, 0);
  for (long i = from; i <= to; ++i) {
    const std::size_t o = static_cast<std::size_t>((data_block - 1) * 512 + i * frame_bytes + 16 * p);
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
  auto u16 = [&](std::size_t o) { return static_cast<long>(static_cast<unsigned char>(b[o]) | (static_cast<unsigned char>(b[o + 1]) << 8)); };
  const long npoints = u16(2), analog_words = u16(4), data_block = u16(16);
  const long frame_bytes = 4 * (4 * npoints + analog_words);
  EXPECT_GT(analog_words, 0);
  for (long i = 0; i < f.frames; ++i) {
    const std::size_t o = static_cast<std::size_t>((data_block - 1) * 512 + i * frame_bytes + 16 * npoints);
    std::memset(&b[o], 0, static_cast<std::size_t>(4 * analog_words));
  }
  return b;
}

}  // namespace tandem::test
