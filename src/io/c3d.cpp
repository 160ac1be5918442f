// C3D reader. Written from the format description (c3d.org "The C3D file format", header, parameter
// and data sections; notes for programmers on floating-point data), not from another implementation.
#include "tandem/io/c3d.hpp"

#include "tandem/io/files.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <fstream>
#include <limits>
#include <sstream>

namespace tandem::io {

namespace {

constexpr std::size_t kBlock = 512;

std::string num(double v) {
  std::ostringstream s;
  s.precision(10);
  s << v;
  return s.str();
}

std::string upper(std::string s) {
  for (char& c : s)
    if (c >= 'a' && c <= 'z') c = static_cast<char>(c - 'a' + 'A');
  return s;
}

std::string rtrim(std::string s) {
  while (!s.empty() && (s.back() == ' ' || s.back() == '\0')) s.pop_back();
  return s;
}

/// Byte-level decoding in one of the three processor formats, with bounds checks.
class Bytes {
 public:
  Bytes(const std::string& path, const std::string& b) : path_(path), b_(b) {}
  std::size_t size() const { return b_.size(); }
  C3dProcessor proc = C3dProcessor::kIntel;

  void need(std::size_t at, std::size_t n, const std::string& what) const {
    if (at > b_.size() || n > b_.size() - at)
      throw DataError(path_ + ": " + what + " (byte offset " + std::to_string(at) + ", " + std::to_string(n) +
                      " bytes) runs past the end of the file (" + std::to_string(b_.size()) + " bytes): truncated file");
  }
  unsigned char u8(std::size_t at) const { return static_cast<unsigned char>(b_[at]); }
  int i8(std::size_t at) const { return static_cast<signed char>(b_[at]); }
  std::uint16_t u16(std::size_t at) const {
    const unsigned lo = u8(at), hi = u8(at + 1);
    return static_cast<std::uint16_t>(proc == C3dProcessor::kMips ? (lo << 8) | hi : (hi << 8) | lo);
  }
  int i16(std::size_t at) const { return static_cast<std::int16_t>(u16(at)); }
  float f32(std::size_t at) const {
    const std::uint32_t b0 = u8(at), b1 = u8(at + 1), b2 = u8(at + 2), b3 = u8(at + 3);
    std::uint32_t u = 0;
    if (proc == C3dProcessor::kIntel) {
      u = b0 | (b1 << 8) | (b2 << 16) | (b3 << 24);
    } else if (proc == C3dProcessor::kMips) {
      u = (b0 << 24) | (b1 << 16) | (b2 << 8) | b3;
    } else {
      // DEC (VAX F_floating): two little-endian 16-bit words, the first holding sign, exponent and
      // the high fraction bits; exponent bias 128 with the binary point before the hidden bit, so
      // the same bits read as IEEE single are 4 times the value.
      u = b2 | (b3 << 8) | (b0 << 16) | (b1 << 24);
      const std::uint32_t e = (u >> 23) & 0xFFu;
      if (e == 0) return 0.0f;  // zero (a set sign bit would be a VAX reserved operand: read as 0)
      if (e > 2) {
        u -= 2u << 23;  // divide by 4 exactly, without overflowing the IEEE exponent
      } else {
        float f;
        std::memcpy(&f, &u, 4);
        return f / 4.0f;
      }
    }
    float f;
    std::memcpy(&f, &u, 4);
    return f;
  }

 private:
  const std::string& path_;
  const std::string& b_;
};

/// A count or block number stored in a parameter (int16, byte or float): finite, a whole number, in
/// [0, max]; else a DataError naming the parameter. Never a cast of an out-of-range float.
long count_value(const std::string& path, const std::string& what, double v, double max) {
  if (!std::isfinite(v) || v < 0 || v > max || v != std::floor(v))
    throw DataError(path + ": " + what + " is " + num(v) + ", expected a whole number in [0, " + num(max) + "]");
  return static_cast<long>(v);
}

}  // namespace

std::vector<double> C3dParameter::unsigned16() const {
  std::vector<double> v = numbers;
  if (type == 2)
    for (double& x : v)
      if (x < 0) x += 65536.0;
  return v;
}

const C3dParameter* C3dFile::find(const std::string& group, const std::string& name) const {
  auto it = parameters.find(upper(group) + ":" + upper(name));
  return it == parameters.end() ? nullptr : &it->second;
}

const C3dParameter& C3dFile::get(const std::string& group, const std::string& name) const {
  if (const C3dParameter* p = find(group, name)) return *p;
  throw DataError(path + ": parameter " + upper(group) + ":" + upper(name) + " missing");
}

int C3dFile::point_index(const std::string& label) const {
  for (std::size_t i = 0; i < point_labels.size(); ++i)
    if (point_labels[i] == label) return static_cast<int>(i);
  return -1;
}

C3dFile read_c3d(const std::string& path) {
  const std::string raw = read_file(path, kMaxBinaryBytes, "a C3D file");
  C3dFile f;
  f.path = path;
  Bytes b(path, raw);
  b.need(0, kBlock, "header block");
  if (b.u8(1) != 0x50)
    throw DataError(path + ": header byte 2 is " + std::to_string(b.u8(1)) + ", expected 80 (0x50): not a C3D file");
  const std::size_t pblock = b.u8(0);
  if (pblock < 2)
    throw DataError(path + ": header byte 1: parameter section pointer is block " + std::to_string(pblock) +
                    " (must be >= 2)");
  const std::size_t pstart = (pblock - 1) * kBlock;
  b.need(pstart, 4, "parameter section header (block " + std::to_string(pblock) + " from the header pointer)");
  const unsigned proc = b.u8(pstart + 3);
  if (proc < 84 || proc > 86)
    throw DataError(path + ": parameter section header (byte offset " + std::to_string(pstart + 3) + "): processor byte " +
                    std::to_string(proc) + ", expected 84 (Intel), 85 (DEC) or 86 (MIPS): bad parameter section pointer or not a C3D file");
  b.proc = static_cast<C3dProcessor>(proc - 83);
  f.processor = b.proc;
  // The parameter section is read by its own structure (each entry points to the next; a zero name
  // length or a zero offset ends it), as ezc3d and BTK do: its block count (byte 3) is only a hint,
  // wrong in many writers' files (too small, or larger than the section and overlapping the data).
  // Entries are bounded by the end of the file; where the section really ends (params_end) is then
  // checked against the data pointer.
  const std::size_t nblocks_hint = b.u8(pstart + 2);
  const std::size_t pend = raw.size();
  const std::string past_end = " runs past the end of the file (" + std::to_string(raw.size()) + " bytes): truncated file";
  std::size_t params_end = pstart + 4;  // first byte after the last entry read

  // ---- parameters ----
  std::map<int, std::string> groups;
  struct Pending {
    int gid;
    C3dParameter p;
  };
  std::vector<Pending> params;
  std::size_t at = pstart + 4;
  std::string from;  // " (reached from ...)" of the current entry
  for (int guard = 0;; ++guard) {
    if (guard > 100000) throw DataError(path + ": parameter section: too many entries (loop in the offsets?)");
    if (at + 2 > pend) {
      // no terminator before the bound: the section fills its space exactly, or the file is cut
      if (pstart + nblocks_hint * kBlock > raw.size())
        throw DataError(path + ": parameter section (" + std::to_string(nblocks_hint) + " blocks from block " +
                        std::to_string(pblock) + ") runs past the end of the file (" + std::to_string(raw.size()) +
                        " bytes): truncated file");
      break;
    }
    const int nlen = std::abs(b.i8(at));
    const int id = b.i8(at + 1);
    if (nlen == 0) {
      params_end = std::max(params_end, at + 2);
      break;
    }
    // the entry that pointed here, for messages (a corrupt offset shows up one entry later)
    const std::string where = "parameter section entry at byte offset " + std::to_string(at) + from;
    if (at + 2 + static_cast<std::size_t>(nlen) + 2 > pend) throw DataError(path + ": " + where + ": name" + past_end);
    std::string name(reinterpret_cast<const char*>(&raw[at + 2]), static_cast<std::size_t>(nlen));
    for (char c : name)
      if (static_cast<unsigned char>(c) < 32 || static_cast<unsigned char>(c) > 126)
        throw DataError(path + ": " + where + ": name contains a non-printable byte: bad parameter block");
    const std::size_t offpos = at + 2 + static_cast<std::size_t>(nlen);
    const int off = b.i16(offpos);
    std::size_t next = 0;
    if (off != 0) {
      if (off < 0 || offpos + static_cast<std::size_t>(off) > pend)
        throw DataError(path + ": " + where + " (\"" + name + "\"): offset to the next entry " + std::to_string(off) +
                        " points outside the parameter section (" +
                        (off < 0 ? std::string("backwards): bad parameter block")
                                 : "past the end of the file, " + std::to_string(pend) +
                                       " bytes): truncated file or bad parameter block"));
      next = offpos + static_cast<std::size_t>(off);
    }
    const std::size_t limit = off != 0 ? next : pend;
    std::size_t q = offpos + 2;
    if (id < 0) {
      groups[-id] = upper(name);
    } else if (id > 0) {
      Pending pp;
      pp.gid = id;
      C3dParameter& p = pp.p;
      p.name = name;
      p.offset = at;
      if (q + 2 > limit) throw DataError(path + ": " + where + " (\"" + name + "\"): entry too short: bad parameter block");
      p.type = b.i8(q);
      const int nd = b.u8(q + 1);
      if (p.type != -1 && p.type != 1 && p.type != 2 && p.type != 4)
        throw DataError(path + ": " + where + " (\"" + name + "\"): data type " + std::to_string(p.type) +
                        ", expected -1, 1, 2 or 4: bad parameter block");
      if (nd > 7) throw DataError(path + ": " + where + " (\"" + name + "\"): " + std::to_string(nd) + " dimensions (max 7): bad parameter block");
      q += 2;
      if (q + static_cast<std::size_t>(nd) > limit) throw DataError(path + ": " + where + " (\"" + name + "\"): dimensions run past the entry");
      std::size_t count = 1;
      for (int k = 0; k < nd; ++k) {
        p.dims.push_back(b.u8(q + static_cast<std::size_t>(k)));
        count *= static_cast<std::size_t>(p.dims.back());
      }
      q += static_cast<std::size_t>(nd);
      const std::size_t esize = static_cast<std::size_t>(std::abs(p.type));
      if (q + count * esize > limit)
        throw DataError(path + ": " + where + " (\"" + name + "\"): " + std::to_string(count) + " values of " +
                        std::to_string(esize) + " bytes" +
                        (off != 0 ? " run past the entry (next entry at byte " + std::to_string(limit) + "): bad parameter block"
                                  : past_end));
      if (p.type == -1) {
        const std::size_t len = nd == 0 ? 1 : static_cast<std::size_t>(p.dims[0]);
        const std::size_t n = len == 0 ? 0 : count / len;
        for (std::size_t s = 0; s < n; ++s)
          p.strings.push_back(rtrim(std::string(reinterpret_cast<const char*>(&raw[q + s * len]), len)));
      } else {
        p.numbers.resize(count);
        for (std::size_t k = 0; k < count; ++k) {
          const std::size_t o = q + k * esize;
          p.numbers[k] = p.type == 1 ? static_cast<double>(b.u8(o))
                       : p.type == 2 ? static_cast<double>(b.i16(o))
                                     : static_cast<double>(b.f32(o));
        }
      }
      params.push_back(std::move(pp));
      q += count * esize;
    }
    if (off == 0) {
      // the last entry: it ends after its description (length byte + text)
      std::size_t end = q;
      if (q < pend) end = std::min(pend, q + 1 + b.u8(q));
      params_end = std::max(params_end, end);
      break;
    }
    params_end = std::max(params_end, next);
    from = " (reached from the entry at byte offset " + std::to_string(at) + ", \"" + name + "\", offset " +
           std::to_string(off) + ")";
    at = next;
  }
  for (auto& pp : params) {
    auto it = groups.find(pp.gid);
    pp.p.group = it != groups.end() ? it->second : "GROUP" + std::to_string(pp.gid);
    const std::string key = pp.p.group + ":" + upper(pp.p.name);
    f.parameters.emplace(key, std::move(pp.p));
  }

  if (f.parameters.empty() || std::none_of(groups.begin(), groups.end(), [](const auto& g) { return g.second == "POINT"; }))
    throw DataError(path + ": parameter section at block " + std::to_string(pblock) +
                    " holds no POINT group (" + std::to_string(f.parameters.size()) +
                    " parameters): bad parameter section pointer or corrupted parameter block");

  auto scalar = [&](const char* g, const char* n, bool as_unsigned, double def, bool* present = nullptr) {
    const C3dParameter* p = f.find(g, n);
    if (present) *present = p && !p->numbers.empty();
    if (!p || p->numbers.empty()) return def;
    return as_unsigned ? p->unsigned16()[0] : p->numbers[0];
  };
  auto concat = [&](const char* g, const char* n, bool strings) {
    // NAME, NAME2, NAME3, ... (files with more than 255 entries continue in numbered parameters)
    std::vector<std::string> s;
    std::vector<double> v;
    for (int k = 1; k < 100; ++k) {
      const std::string nm = k == 1 ? std::string(n) : std::string(n) + std::to_string(k);
      const C3dParameter* p = f.find(g, nm);
      if (!p) break;
      if (strings) s.insert(s.end(), p->strings.begin(), p->strings.end());
      else v.insert(v.end(), p->numbers.begin(), p->numbers.end());
    }
    return std::make_pair(s, v);
  };

  // ---- header vs parameters ----
  const long hpoints = b.u16(2);
  const long hanalog_total = b.u16(4);
  const long hfirst = b.u16(6), hlast = b.u16(8);
  const float hscale = b.f32(12);
  const std::size_t hdata = b.u16(16);
  const long hanalog_per_frame = b.u16(18);
  const float hrate = b.f32(20);

  bool have = false;
  const double pused = scalar("POINT", "USED", true, static_cast<double>(hpoints), &have);
  if (have && pused != static_cast<double>(hpoints))
    throw DataError(path + ": POINT:USED is " + num(pused) + " but the header says " + std::to_string(hpoints) + " points: inconsistent file");
  const long npoints = hpoints;
  f.point_scale = scalar("POINT", "SCALE", false, static_cast<double>(hscale));
  if (!std::isfinite(f.point_scale) || f.point_scale == 0)
    throw DataError(path + ": POINT:SCALE is " + num(f.point_scale) + " (must be finite and non-zero)");
  f.float_storage = f.point_scale < 0;
  f.point_scale = std::fabs(f.point_scale);
  f.point_rate = scalar("POINT", "RATE", false, static_cast<double>(hrate));
  if (!(f.point_rate > 0) || !std::isfinite(f.point_rate))
    throw DataError(path + ": POINT:RATE / header frame rate is " + num(f.point_rate) + " Hz (must be > 0)");
  if (std::fabs(static_cast<double>(hrate) - f.point_rate) > 1e-3 * f.point_rate)
    throw DataError(path + ": header frame rate " + num(static_cast<double>(hrate)) + " Hz disagrees with POINT:RATE " +
                    num(f.point_rate) + " Hz: inconsistent file");

  // frames: header words 4-5, or TRIAL:ACTUAL_START_FIELD / ACTUAL_END_FIELD (32-bit) when present
  long first = hfirst, last = hlast;
  const C3dParameter* as = f.find("TRIAL", "ACTUAL_START_FIELD");
  const C3dParameter* ae = f.find("TRIAL", "ACTUAL_END_FIELD");
  if (as && ae && as->numbers.size() >= 2 && ae->numbers.size() >= 2) {
    const auto u = [&](const C3dParameter* p) {
      const auto v = p->unsigned16();
      const std::string w = "TRIAL:" + upper(p->name);
      return count_value(path, w + "[0]", v[0], 65535) + 65536L * count_value(path, w + "[1]", v[1], 65535);
    };
    first = u(as);
    last = u(ae);
    // the header's 16-bit words saturate for long trials; below that they must agree
    if ((hlast < 65535 && last != hlast) || (hfirst < 65535 && first != hfirst))
      throw DataError(path + ": header frames " + std::to_string(hfirst) + ".." + std::to_string(hlast) +
                      " disagree with TRIAL:ACTUAL_START_FIELD/ACTUAL_END_FIELD " + std::to_string(first) + ".." +
                      std::to_string(last) + ": inconsistent sample counts");
  }
  if (last < first)
    throw DataError(path + ": last frame " + std::to_string(last) + " before first frame " + std::to_string(first) + ": bad header");
  f.first_frame = first;
  f.frames = last - first + 1;
  if (const C3dParameter* pf = f.find("POINT", "FRAMES"); pf && !pf->numbers.empty()) {
    const double v = pf->type == 2 ? pf->unsigned16()[0] : pf->numbers[0];
    if (f.frames <= 65535 && v != static_cast<double>(f.frames))
      throw DataError(path + ": POINT:FRAMES is " + num(v) + " but the header's first/last frames " + std::to_string(first) +
                      ".." + std::to_string(last) + " make " + std::to_string(f.frames) + ": inconsistent sample counts");
  }

  // analog
  f.analog_per_frame = static_cast<int>(hanalog_per_frame);
  const double aused = scalar("ANALOG", "USED", true, 0.0, &have);
  long nanalog = 0;
  if (hanalog_total > 0) {
    if (hanalog_per_frame <= 0)
      throw DataError(path + ": header: " + std::to_string(hanalog_total) + " analog samples per frame but 0 samples per channel");
    if (hanalog_total % hanalog_per_frame != 0)
      throw DataError(path + ": header: analog samples per frame " + std::to_string(hanalog_total) + " is not a multiple of " +
                      std::to_string(hanalog_per_frame) + " samples per channel");
    nanalog = hanalog_total / hanalog_per_frame;
    if (have && aused != static_cast<double>(nanalog))
      throw DataError(path + ": ANALOG:USED is " + num(aused) + " but the header makes " + std::to_string(nanalog) +
                      " channels (" + std::to_string(hanalog_total) + " / " + std::to_string(hanalog_per_frame) + "): inconsistent file");
    f.analog_rate = scalar("ANALOG", "RATE", false, f.point_rate * static_cast<double>(hanalog_per_frame));
    if (!(std::isfinite(f.analog_rate) && f.analog_rate > 0))
      throw DataError(path + ": ANALOG:RATE is " + num(f.analog_rate) + " Hz (must be finite and > 0)");
    if (std::fabs(f.analog_rate - f.point_rate * static_cast<double>(hanalog_per_frame)) > 1e-3 * f.analog_rate)
      throw DataError(path + ": ANALOG:RATE " + num(f.analog_rate) + " Hz is not " + std::to_string(hanalog_per_frame) +
                      " x the frame rate " + num(f.point_rate) + " Hz: inconsistent file");
  } else if (have && aused > 0) {
    throw DataError(path + ": ANALOG:USED is " + num(aused) + " but the header has no analog samples: inconsistent file");
  }

  // data start
  std::size_t dblock = hdata;
  if (const C3dParameter* pd = f.find("POINT", "DATA_START"); pd && !pd->numbers.empty()) {
    const auto v = static_cast<std::size_t>(count_value(path, "POINT:DATA_START", pd->unsigned16()[0], 65535));
    if (v != hdata)
      throw DataError(path + ": POINT:DATA_START is block " + std::to_string(v) + " but the header says block " +
                      std::to_string(hdata) + ": inconsistent data pointer");
    dblock = v;
  }
  if (dblock < 2 || (dblock - 1) * kBlock < params_end)
    throw DataError(path + ": data section pointer is block " + std::to_string(dblock) +
                    ", inside the header or the parameter section (which ends at byte offset " + std::to_string(params_end) +
                    ", block " + std::to_string((params_end + kBlock - 1) / kBlock) + "): bad data pointer");

  // labels
  f.point_labels = concat("POINT", "LABELS", true).first;
  if (static_cast<long>(f.point_labels.size()) < npoints)
    for (long k = static_cast<long>(f.point_labels.size()); k < npoints; ++k) f.point_labels.push_back("point_" + std::to_string(k + 1));
  f.point_labels.resize(static_cast<std::size_t>(npoints));

  // ---- data section ----
  const std::size_t vsize = f.float_storage ? 4 : 2;
  const std::size_t per_frame = static_cast<std::size_t>(npoints) * 4 + static_cast<std::size_t>(hanalog_total);
  const std::size_t dstart = (dblock - 1) * kBlock;
  const std::size_t frame_bytes = per_frame * vsize;
  const std::size_t need = static_cast<std::size_t>(f.frames) * frame_bytes;
  // frames without bytes (no points, no analog channels) are not bounded by the file size
  constexpr long kMaxEmptyFrames = 1000000;
  if (frame_bytes == 0 && f.frames > kMaxEmptyFrames)
    throw DataError(path + ": header: " + std::to_string(f.frames) + " frames (" + std::to_string(first) + ".." +
                    std::to_string(last) + ") of no data (0 points, 0 analog channels): more than " +
                    std::to_string(kMaxEmptyFrames) + ", corrupt frame counts");
  if (dstart > raw.size() || need > raw.size() - dstart) {
    const std::size_t have_bytes = dstart > raw.size() ? 0 : raw.size() - dstart;
    throw DataError(path + ": data section (block " + std::to_string(dblock) + ", byte offset " + std::to_string(dstart) + ") needs " +
                    std::to_string(need) + " bytes for " + std::to_string(f.frames) + " frames, the file holds " +
                    std::to_string(have_bytes) + " (" + std::to_string(frame_bytes ? have_bytes / frame_bytes : 0) +
                    " complete frames): truncated file");
  }
  const double nan = std::numeric_limits<double>::quiet_NaN();
  f.points.resize(f.frames, 3 * npoints);
  f.residuals.resize(f.frames, npoints);
  const long apf = f.analog_per_frame;
  f.analog.resize(f.frames * (nanalog > 0 ? apf : 0), nanalog);

  std::vector<double> ascale(static_cast<std::size_t>(nanalog), 1.0), aoffset(static_cast<std::size_t>(nanalog), 0.0);
  double gen = 1.0;
  bool unsigned_analog = false;
  if (nanalog > 0) {
    const auto sc = concat("ANALOG", "SCALE", false).second;
    std::vector<double> of;
    for (int k = 1; k < 100; ++k) {
      const C3dParameter* p = f.find("ANALOG", k == 1 ? std::string("OFFSET") : "OFFSET" + std::to_string(k));
      if (!p) break;
      const auto v = p->numbers;
      of.insert(of.end(), v.begin(), v.end());
    }
    if (static_cast<long>(sc.size()) < nanalog)
      throw DataError(path + ": ANALOG:SCALE has " + std::to_string(sc.size()) + " values for " + std::to_string(nanalog) + " channels");
    if (of.empty() && !f.find("ANALOG", "OFFSET")) {
      // absent altogether (older Motion Analysis files write "OFFSETS"): zero offsets, as other
      // readers take them, and said so
      of.assign(static_cast<std::size_t>(nanalog), 0.0);
      f.warnings.push_back("ANALOG:OFFSET missing: analog offsets taken as 0" +
                           std::string(f.find("ANALOG", "OFFSETS") ? " (a non-standard ANALOG:OFFSETS is ignored)" : ""));
    }
    if (static_cast<long>(of.size()) < nanalog)
      throw DataError(path + ": ANALOG:OFFSET has " + std::to_string(of.size()) + " values for " + std::to_string(nanalog) + " channels");
    if (const C3dParameter* fm = f.find("ANALOG", "FORMAT"); fm && !fm->strings.empty()) unsigned_analog = upper(fm->strings[0]) == "UNSIGNED";
    for (long c = 0; c < nanalog; ++c) {
      ascale[static_cast<std::size_t>(c)] = sc[static_cast<std::size_t>(c)];
      double o = of[static_cast<std::size_t>(c)];
      if (!std::isfinite(ascale[static_cast<std::size_t>(c)]) || !std::isfinite(o))
        throw DataError(path + ": ANALOG:SCALE / ANALOG:OFFSET of channel " + std::to_string(c + 1) + " is not finite (" +
                        num(ascale[static_cast<std::size_t>(c)]) + ", " + num(o) + ")");
      if (unsigned_analog && o < 0) o += 65536.0;
      aoffset[static_cast<std::size_t>(c)] = o;
    }
    gen = scalar("ANALOG", "GEN_SCALE", false, 1.0);
    if (!std::isfinite(gen)) throw DataError(path + ": ANALOG:GEN_SCALE is " + num(gen) + " (must be finite)");
    f.analog_labels = concat("ANALOG", "LABELS", true).first;
    for (long k = static_cast<long>(f.analog_labels.size()); k < nanalog; ++k) f.analog_labels.push_back("analog_" + std::to_string(k + 1));
    f.analog_labels.resize(static_cast<std::size_t>(nanalog));
    f.analog_units = concat("ANALOG", "UNITS", true).first;
    f.analog_units.resize(static_cast<std::size_t>(nanalog));
  }

  auto value = [&](std::size_t o) -> double {
    return f.float_storage ? static_cast<double>(b.f32(o)) : static_cast<double>(b.i16(o));
  };
  for (long fr = 0; fr < f.frames; ++fr) {
    std::size_t o = dstart + static_cast<std::size_t>(fr) * frame_bytes;
    for (long p = 0; p < npoints; ++p, o += 4 * vsize) {
      const double x = value(o), y = value(o + vsize), z = value(o + 2 * vsize), w = value(o + 3 * vsize);
      const double word = f.float_storage ? std::nearbyint(w) : w;
      // the 4th word is a signed 16-bit integer (stored as a float in float files): anything outside
      // [0, 32767] is an invalid point (negative) or garbage
      const bool valid = std::isfinite(word) && word >= 0 && word <= 32767;
      const double k = f.float_storage ? 1.0 : f.point_scale;
      if (valid && std::isfinite(x) && std::isfinite(y) && std::isfinite(z)) {
        f.points(fr, 3 * p) = x * k;
        f.points(fr, 3 * p + 1) = y * k;
        f.points(fr, 3 * p + 2) = z * k;
        f.residuals(fr, p) = static_cast<double>(static_cast<long>(word) & 0xFF) * f.point_scale;
      } else {
        f.points(fr, 3 * p) = f.points(fr, 3 * p + 1) = f.points(fr, 3 * p + 2) = nan;
        f.residuals(fr, p) = nan;
      }
    }
    for (long s = 0; s < (nanalog > 0 ? apf : 0); ++s)
      for (long c = 0; c < nanalog; ++c, o += vsize) {
        double r = value(o);
        if (!f.float_storage && unsigned_analog) r = static_cast<double>(b.u16(o));
        const auto cu = static_cast<std::size_t>(c);
        f.analog(fr * apf + s, c) = (r - aoffset[cu]) * ascale[cu] * gen;
      }
  }

  // ---- events ----
  const long eused = count_value(path, "EVENT:USED", scalar("EVENT", "USED", true, 0.0), 65535);
  if (eused > 0) {
    const auto n = static_cast<std::size_t>(eused);
    const C3dParameter& times = f.get("EVENT", "TIMES");
    if (times.numbers.size() < 2 * n)
      throw DataError(path + ": EVENT:TIMES holds " + std::to_string(times.numbers.size() / 2) + " events, EVENT:USED says " +
                      std::to_string(n) + ": inconsistent file");
    const auto labels = concat("EVENT", "LABELS", true).first;
    const auto contexts = concat("EVENT", "CONTEXTS", true).first;
    if (labels.size() < n || contexts.size() < n)
      throw DataError(path + ": EVENT:LABELS / CONTEXTS hold " + std::to_string(std::min(labels.size(), contexts.size())) +
                      " entries, EVENT:USED says " + std::to_string(n) + ": inconsistent file");
    for (std::size_t k = 0; k < n; ++k) {
      Event e;
      e.time = times.numbers[2 * k] * 60.0 + times.numbers[2 * k + 1];
      if (!std::isfinite(e.time)) throw DataError(path + ": EVENT:TIMES: event " + std::to_string(k + 1) + " has a non-finite time");
      const std::string ctx = upper(contexts[k]);
      e.side = ctx == "LEFT" ? Side::kLeft : ctx == "RIGHT" ? Side::kRight : Side::kNone;
      e.label = labels[k];
      f.events.push_back(e);
    }
    sort_events(f.events);
  }
  return f;
}

Trial c3d_to_trial(const C3dFile& f, const ColumnMap& map) {
  map.validate();
  Trial t;
  t.source = f.path;
  t.time.resize(f.frames);
  for (long i = 0; i < f.frames; ++i) t.time(i) = f.frame_time(i);
  std::vector<std::string> angle_points;
  if (const C3dParameter* a = f.find("POINT", "ANGLES")) angle_points = a->strings;
  std::string angle_units;
  if (const C3dParameter* a = f.find("POINT", "ANGLE_UNITS"); a && !a->strings.empty()) angle_units = a->strings[0];
  for (const ColumnSpec& c : map.columns) {
    const auto dot = c.column.rfind('.');
    const std::string label = dot == std::string::npos ? c.column : c.column.substr(0, dot);
    const std::string comp = dot == std::string::npos ? std::string() : c.column.substr(dot + 1);
    if (comp != "X" && comp != "Y" && comp != "Z")
      throw DataError(f.path + ": map column \"" + c.column + "\" (from " + map.origin + "): expected <point label>.X, .Y or .Z");
    const int p = f.point_index(label);
    if (p < 0) throw DataError(f.path + ": point \"" + label + "\" (from " + map.origin + ") not in POINT:LABELS");
    const int k = comp == "X" ? 0 : comp == "Y" ? 1 : 2;
    Unit u = c.unit;
    const bool is_angle_point = std::find(angle_points.begin(), angle_points.end(), label) != angle_points.end();
    if (c.quantity == Quantity::kAngle) {
      Unit file_unit = Unit::kAuto;
      if (is_angle_point) {
        if (angle_units == "deg") file_unit = Unit::kDeg;
        else if (angle_units == "rad") file_unit = Unit::kRad;
      }
      if (u == Unit::kAuto) {
        if (file_unit == Unit::kAuto)
          throw DataError(f.path + ": point \"" + label + "\": unit \"auto\" but the file does not give its angle unit (not in POINT:ANGLES with POINT:ANGLE_UNITS deg/rad)");
        u = file_unit;
      } else if (file_unit != Unit::kAuto && file_unit != u) {
        throw DataError(f.path + ": point \"" + label + "\": the map (" + map.origin + ") says " + to_string(u) +
                        " but POINT:ANGLE_UNITS is " + angle_units);
      }
    } else if (u == Unit::kAuto) {
      throw DataError(f.path + ": point \"" + label + "\": unit \"auto\" is only resolved for angle points");
    }
    Channel ch;
    ch.joint = c.joint;
    ch.side = c.side;
    ch.quantity = c.quantity;
    ch.source = c.column;
    ch.values.resize(f.frames);
    const double s = to_si(u) * c.sign;
    for (long i = 0; i < f.frames; ++i) {
      const double v = f.points(i, 3 * p + k);
      if (!std::isfinite(v))
        throw DataError(f.path + ": point \"" + label + "\" is invalid (residual < 0) in frame " + std::to_string(f.first_frame + i) +
                        " (t = " + num(f.frame_time(i)) + " s): gaps in mapped channels are not filled silently");
      ch.values(i) = s * v;
    }
    t.channels.push_back(std::move(ch));
  }
  t.events = f.events;
  if (!f.analog_labels.empty()) {
    const Eigen::Index na = f.analog.rows();
    t.analog_time.resize(na);
    for (Eigen::Index i = 0; i < na; ++i) t.analog_time(i) = f.frame_time(0) + static_cast<double>(i) / f.analog_rate;
    for (std::size_t c = 0; c < f.analog_labels.size(); ++c)
      t.analog.push_back(AnalogChannel{f.analog_labels[c], f.analog_units[c], f.analog.col(static_cast<Eigen::Index>(c))});
  }
  for (const auto& [key, p] : f.parameters) {
    if (p.group != "PROCESSING" || p.numbers.size() != 1) continue;
    t.metadata["PROCESSING:" + p.name] = p.numbers[0];
  }
  auto mm = [&](const char* name, const char* key) {
    const C3dParameter* p = f.find("PROCESSING", name);
    if (!p || p->numbers.size() != 1 || p->numbers[0] == 0) return;  // absent, or 0: not measured
    if (!(p->numbers[0] > 0 && p->numbers[0] <= 3000))
      throw DataError(f.path + ": PROCESSING:" + name + " is " + num(p->numbers[0]) + " mm, expected a leg length in (0, 3000] mm");
    t.metadata[key] = p->numbers[0] * 1e-3;
  };
  mm("LLEGLENGTH", "leg_length_left_m");
  mm("RLEGLENGTH", "leg_length_right_m");
  if (const C3dParameter* p = f.find("PROCESSING", "BODYMASS"); p && p->numbers.size() == 1 && p->numbers[0] != 0) {
    if (!(p->numbers[0] > 0 && p->numbers[0] <= 500))
      throw DataError(f.path + ": PROCESSING:BODYMASS is " + num(p->numbers[0]) + " kg, expected a body mass in (0, 500] kg");
    t.metadata["body_mass_kg"] = p->numbers[0];
  }
  validate(t);
  return t;
}

Trial read_c3d_trial(const std::string& path, const ColumnMap& map) { return c3d_to_trial(read_c3d(path), map); }

std::string plugin_gait_suffix(const C3dFile& f) { return f.point_index("LHipAngles") >= 0 ? "" : "V"; }

ColumnMap plugin_gait_map(const std::string& suffix, bool pelvis) {
  ColumnMap m;
  m.origin = "built-in Plug-in-Gait map (suffix \"" + suffix + "\")";
  m.time_column = "frame time";
  m.add("LHipAngles" + suffix + ".X", Joint::kHip, Side::kLeft, Quantity::kAngle, Unit::kAuto, 1)
      .add("RHipAngles" + suffix + ".X", Joint::kHip, Side::kRight, Quantity::kAngle, Unit::kAuto, 1)
      .add("LKneeAngles" + suffix + ".X", Joint::kKnee, Side::kLeft, Quantity::kAngle, Unit::kAuto, 1)
      .add("RKneeAngles" + suffix + ".X", Joint::kKnee, Side::kRight, Quantity::kAngle, Unit::kAuto, 1)
      .add("LAnkleAngles" + suffix + ".X", Joint::kAnkle, Side::kLeft, Quantity::kAngle, Unit::kAuto, 1)
      .add("RAnkleAngles" + suffix + ".X", Joint::kAnkle, Side::kRight, Quantity::kAngle, Unit::kAuto, 1);
  if (pelvis) m.add("LPelvisAngles" + suffix + ".X", Joint::kPelvisTilt, Side::kNone, Quantity::kAngle, Unit::kAuto, -1);
  return m;
}

}  // namespace tandem::io
