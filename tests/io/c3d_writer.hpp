// A minimal C3D writer for tests only: builds files with known content in any processor format
// (Intel, DEC, MIPS) and storage (int16 / float), so that the reader is checked against values set
// here, independently of the files in data/.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <map>
#include <string>
#include <vector>

#include "tandem/io/c3d.hpp"

namespace tandem::test {

struct SynthC3d {
  io::C3dProcessor proc = io::C3dProcessor::kIntel;
  bool floats = false;
  double scale = 0.1;                  ///< |POINT:SCALE|
  double rate = 100;
  int first_frame = 11;
  int frames = 5;
  std::vector<std::string> labels{"LHipAngles", "M1"};
  std::vector<std::string> angle_labels{"LHipAngles"};
  /// points[f][p] = {x, y, z}; invalid[f][p] marks a gap (residual word -1)
  std::vector<std::vector<std::array<double, 3>>> points;
  std::vector<std::vector<bool>> invalid;
  int analog_per_frame = 2;
  std::vector<std::string> analog_labels{"Fz1", "EMG"};
  std::vector<double> analog_scale{2.0, 0.5}, analog_offset{10, -4};
  double gen_scale = 0.25;
  std::vector<std::vector<double>> analog_raw;   ///< [frame * apf + s][channel], stored values
  struct Ev {
    double t;
    std::string ctx, label;
  };
  std::vector<Ev> events{{0.12, "Left", "Foot Strike"}, {0.125, "Right", "Foot Off"}};
  double leg_length_mm = 905;
  bool unsigned_analog = false;        ///< ANALOG:FORMAT "UNSIGNED" (int16 storage: raw 0..65535)
  int event_used = -1;                 ///< EVENT:USED written (-1: the number of events)
  /// Counts written as floats (type 4) with these values instead of int16, e.g. {"EVENT:USED", 1e30}:
  /// keys POINT:USED, POINT:FRAMES, POINT:DATA_START, ANALOG:USED, EVENT:USED.
  std::map<std::string, double> float_params;
  /// TRIAL:ACTUAL_START_FIELD / ACTUAL_END_FIELD (32-bit frame numbers) written when >= 0; the header's
  /// 16-bit frame words then saturate at 65535 and no frames are written (for count checks).
  long actual_first = -1, actual_last = -1;
};

class C3dBytes {
 public:
  explicit C3dBytes(io::C3dProcessor p) : p_(p) {}
  std::string out;
  void u8(int v) { out.push_back(static_cast<char>(static_cast<unsigned char>(v & 0xFF))); }
  void i16(int v) {
    const auto u = static_cast<std::uint16_t>(static_cast<std::int16_t>(v));
    if (p_ == io::C3dProcessor::kMips) {
      u8(u >> 8);
      u8(u & 0xFF);
    } else {
      u8(u & 0xFF);
      u8(u >> 8);
    }
  }
  void f32(double dv) {
    float f = static_cast<float>(dv);
    std::uint32_t u;
    std::memcpy(&u, &f, 4);
    if (p_ == io::C3dProcessor::kIntel) {
      for (int k = 0; k < 4; ++k) u8(static_cast<int>((u >> (8 * k)) & 0xFF));
    } else if (p_ == io::C3dProcessor::kMips) {
      for (int k = 3; k >= 0; --k) u8(static_cast<int>((u >> (8 * k)) & 0xFF));
    } else {
      // DEC: value x 4 (exponent + 2), then the two 16-bit words swapped
      if (f != 0.0f) u += 2u << 23;
      else u = 0;
      const std::uint32_t hi = u >> 16, lo = u & 0xFFFF;
      u8(static_cast<int>(hi & 0xFF));
      u8(static_cast<int>(hi >> 8));
      u8(static_cast<int>(lo & 0xFF));
      u8(static_cast<int>(lo >> 8));
    }
  }
  void pad_to_block() {
    while (out.size() % 512 != 0) out.push_back('\0');
  }

 private:
  io::C3dProcessor p_;
};

/// Parameter section builder (groups and parameters, each entry with its offset to the next).
class C3dParams {
 public:
  explicit C3dParams(io::C3dProcessor p) : p_(p) {}
  void group(int id, const std::string& name) { entries_.push_back(head(-id, name, "")); }
  void i16(int gid, const std::string& name, const std::vector<int>& v, bool scalar = false) {
    C3dBytes b(p_);
    b.u8(2);
    dims(b, scalar ? std::vector<int>{} : std::vector<int>{static_cast<int>(v.size())});
    for (int x : v) b.i16(x);
    b.u8(0);
    entries_.push_back(head(gid, name, b.out));
  }
  void f32(int gid, const std::string& name, const std::vector<double>& v, std::vector<int> d = {}) {
    C3dBytes b(p_);
    b.u8(4);
    if (d.empty() && v.size() != 1) d = {static_cast<int>(v.size())};
    dims(b, d);
    for (double x : v) b.f32(x);
    b.u8(0);
    entries_.push_back(head(gid, name, b.out));
  }
  void chars(int gid, const std::string& name, const std::vector<std::string>& s) {
    std::size_t len = 1;
    for (const auto& x : s) len = std::max(len, x.size());
    C3dBytes b(p_);
    b.u8(-1);
    dims(b, {static_cast<int>(len), static_cast<int>(s.size())});
    for (const auto& x : s) {
      std::string y = x;
      y.resize(len, ' ');
      b.out += y;
    }
    b.u8(0);
    entries_.push_back(head(gid, name, b.out));
  }
  /// The section: 4-byte header + entries, padded to whole blocks.
  std::string build(int proc_byte) const {
    C3dBytes b(p_);
    b.u8(1);
    b.u8(0x50);
    const std::size_t body = 4 + total();
    const int nblocks = static_cast<int>((body + 511) / 512);
    b.u8(nblocks);
    b.u8(proc_byte);
    for (std::size_t k = 0; k < entries_.size(); ++k) {
      const auto& e = entries_[k];
      const bool last = k + 1 == entries_.size();
      // e = [nlen][id][name][offset placeholder 2 bytes][rest]
      const std::size_t nlen = static_cast<unsigned char>(e[0]);
      b.out += e.substr(0, 2 + nlen);
      b.i16(last ? 0 : static_cast<int>(e.size() - (2 + nlen)));
      b.out += e.substr(2 + nlen + 2);
    }
    b.pad_to_block();
    return b.out;
  }

 private:
  static void dims(C3dBytes& b, const std::vector<int>& d) {
    b.u8(static_cast<int>(d.size()));
    for (int x : d) b.u8(x);
  }
  std::string head(int id, const std::string& name, const std::string& rest) const {
    std::string e;
    e.push_back(static_cast<char>(name.size()));
    e.push_back(static_cast<char>(static_cast<signed char>(id)));
    e += name;
    e += std::string(2, '\0');  // offset, filled in by build()
    if (id < 0) e.push_back('\0');  // group description length
    e += rest;
    return e;
  }
  std::size_t total() const {
    std::size_t n = 0;
    for (const auto& e : entries_) n += e.size();
    return n;
  }
  io::C3dProcessor p_;
  std::vector<std::string> entries_;
};

inline std::string write_c3d(const SynthC3d& s) {
  const int np = static_cast<int>(s.labels.size());
  const int na = static_cast<int>(s.analog_labels.size());
  const double signed_scale = s.floats ? -s.scale : s.scale;
  C3dParams prm(s.proc);
  // a count as int16, or as a float when the test asks (SynthC3d::float_params)
  auto count = [&](int gid, const std::string& key, const std::string& name, int v) {
    const auto it = s.float_params.find(key);
    if (it == s.float_params.end()) prm.i16(gid, name, {v}, true);
    else prm.f32(gid, name, {it->second});
  };
  prm.group(1, "POINT");
  count(1, "POINT:USED", "USED", np);
  prm.f32(1, "SCALE", {signed_scale});
  prm.f32(1, "RATE", {s.rate});
  count(1, "POINT:FRAMES", "FRAMES", s.actual_first >= 0 ? 65535 : s.frames);
  prm.chars(1, "LABELS", s.labels);
  prm.chars(1, "ANGLES", s.angle_labels);
  prm.chars(1, "ANGLE_UNITS", {"deg"});
  prm.group(2, "ANALOG");
  count(2, "ANALOG:USED", "USED", na);
  prm.f32(2, "RATE", {s.rate * s.analog_per_frame});
  prm.f32(2, "SCALE", s.analog_scale);
  std::vector<int> off;
  for (double o : s.analog_offset) off.push_back(static_cast<int>(o));
  prm.i16(2, "OFFSET", off);
  prm.f32(2, "GEN_SCALE", {s.gen_scale});
  prm.chars(2, "LABELS", s.analog_labels);
  prm.chars(2, "UNITS", std::vector<std::string>(static_cast<std::size_t>(na), "N"));
  if (s.unsigned_analog) prm.chars(2, "FORMAT", {"UNSIGNED"});
  prm.group(3, "EVENT");
  count(3, "EVENT:USED", "USED", s.event_used >= 0 ? s.event_used : static_cast<int>(s.events.size()));
  std::vector<double> times;
  std::vector<std::string> ctx, lab;
  for (const auto& e : s.events) {
    const double m = std::floor(e.t / 60.0);
    times.push_back(m);
    times.push_back(e.t - 60.0 * m);
    ctx.push_back(e.ctx);
    lab.push_back(e.label);
  }
  prm.f32(3, "TIMES", times, {2, static_cast<int>(s.events.size())});
  prm.chars(3, "CONTEXTS", ctx);
  prm.chars(3, "LABELS", lab);
  prm.group(4, "PROCESSING");
  prm.f32(4, "LLegLength", {s.leg_length_mm});
  if (s.actual_first >= 0) {
    const auto words = [](long v) { return std::vector<int>{static_cast<int>(static_cast<std::int16_t>(v & 0xFFFF)), static_cast<int>(static_cast<std::int16_t>((v >> 16) & 0xFFFF))}; };
    prm.group(5, "TRIAL");
    prm.i16(5, "ACTUAL_START_FIELD", words(s.actual_first));
    prm.i16(5, "ACTUAL_END_FIELD", words(s.actual_last));
  }
  // POINT:DATA_START last, once the parameter size is known (2 blocks max here)
  const std::string probe = prm.build(83 + static_cast<int>(s.proc));
  const int pblocks = static_cast<int>(probe.size() / 512);
  const int data_start = 2 + pblocks + 1;  // +1: room for DATA_START itself
  count(1, "POINT:DATA_START", "DATA_START", data_start);
  std::string params = prm.build(83 + static_cast<int>(s.proc));
  params.resize(static_cast<std::size_t>(data_start - 2) * 512, '\0');

  C3dBytes h(s.proc);
  h.u8(2);
  h.u8(0x50);
  h.i16(np);
  h.i16(na * s.analog_per_frame);
  h.i16(s.actual_first >= 0 ? static_cast<int>(std::min(s.actual_first, 65535L)) : s.first_frame);
  h.i16(s.actual_first >= 0 ? 65535 : s.first_frame + s.frames - 1);
  h.i16(10);
  h.f32(signed_scale);
  h.i16(data_start);
  h.i16(s.analog_per_frame);
  h.f32(s.rate);
  h.pad_to_block();

  C3dBytes d(s.proc);
  for (int f = 0; f < (s.actual_first >= 0 ? 0 : s.frames); ++f) {
    for (int p = 0; p < np; ++p) {
      const auto& x = s.points[static_cast<std::size_t>(f)][static_cast<std::size_t>(p)];
      const bool bad = !s.invalid.empty() && s.invalid[static_cast<std::size_t>(f)][static_cast<std::size_t>(p)];
      const int word = bad ? -1 : (3 << 8) | 7;  // camera mask 3, residual 7 * scale
      for (int k = 0; k < 3; ++k) {
        if (s.floats) d.f32(x[static_cast<std::size_t>(k)]);
        else d.i16(static_cast<int>(std::lround(x[static_cast<std::size_t>(k)] / s.scale)));
      }
      if (s.floats) d.f32(word);
      else d.i16(word);
    }
    for (int a = 0; a < s.analog_per_frame; ++a)
      for (int c = 0; c < na; ++c) {
        const double v = s.analog_raw[static_cast<std::size_t>(f * s.analog_per_frame + a)][static_cast<std::size_t>(c)];
        if (s.floats) d.f32(v);
        else d.i16(static_cast<int>(v));
      }
  }
  d.pad_to_block();
  return h.out + params + d.out;
}

/// A synthetic trial: point 0 is a hip angle 10 + f (deg) in X, point 1 a marker; analog ramps.
inline SynthC3d synth(io::C3dProcessor proc, bool floats) {
  SynthC3d s;
  s.proc = proc;
  s.floats = floats;
  for (int f = 0; f < s.frames; ++f) {
    s.points.push_back({{10.0 + f, -2.5 * f, 0.5}, {1000.0 + 10 * f, -300.0, 912.3}});
    for (int a = 0; a < s.analog_per_frame; ++a) s.analog_raw.push_back({100.0 + 10 * f + a, -50.0 + f});
  }
  return s;
}

}  // namespace tandem::test
