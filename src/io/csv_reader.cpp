#include "tandem/io/csv_reader.hpp"

#include <cmath>
#include <fstream>
#include <sstream>

#include "json_fields.hpp"

namespace tandem::io {

namespace {

std::string num(double v) {
  std::ostringstream s;
  s.precision(10);
  s << v;
  return s.str();
}

bool unit_fits(Quantity q, Unit u) {
  switch (q) {
    case Quantity::kAngle: return u == Unit::kAuto || u == Unit::kDeg || u == Unit::kRad;
    case Quantity::kVelocity: return u == Unit::kAuto || u == Unit::kDegPerS || u == Unit::kRadPerS;
    case Quantity::kForce: return u == Unit::kNewton;
  }
  return false;
}

Joint parse_joint(const detail::Field& f) {
  const std::string s = f.str();
  if (s == "hip") return Joint::kHip;
  if (s == "knee") return Joint::kKnee;
  if (s == "ankle") return Joint::kAnkle;
  if (s == "pelvis_tilt") return Joint::kPelvisTilt;
  if (s == "thigh") return Joint::kThigh;
  if (s == "grf") return Joint::kGrf;
  f.fail("one of hip, knee, ankle, pelvis_tilt, thigh, grf");
}
Side parse_side(const detail::Field& f) {
  const std::string s = f.str();
  if (s == "left") return Side::kLeft;
  if (s == "right") return Side::kRight;
  if (s == "none") return Side::kNone;
  f.fail("one of left, right, none");
}
Quantity parse_quantity(const detail::Field& f) {
  const std::string s = f.str();
  if (s == "angle") return Quantity::kAngle;
  if (s == "velocity") return Quantity::kVelocity;
  if (s == "force") return Quantity::kForce;
  f.fail("one of angle, velocity, force");
}
Unit parse_unit(const detail::Field& f) {
  const std::string s = f.str();
  if (s == "auto") return Unit::kAuto;
  if (s == "deg") return Unit::kDeg;
  if (s == "rad") return Unit::kRad;
  if (s == "deg/s") return Unit::kDegPerS;
  if (s == "rad/s") return Unit::kRadPerS;
  if (s == "N") return Unit::kNewton;
  f.fail("one of deg, rad, deg/s, rad/s, N, auto");
}

}  // namespace

const char* to_string(Unit u) {
  switch (u) {
    case Unit::kAuto: return "auto";
    case Unit::kDeg: return "deg";
    case Unit::kRad: return "rad";
    case Unit::kDegPerS: return "deg/s";
    case Unit::kRadPerS: return "rad/s";
    case Unit::kNewton: return "N";
  }
  return "?";
}

double to_si(Unit u) {
  constexpr double d2r = 3.14159265358979323846 / 180.0;
  switch (u) {
    case Unit::kDeg:
    case Unit::kDegPerS: return d2r;
    case Unit::kRad:
    case Unit::kRadPerS:
    case Unit::kNewton: return 1.0;
    case Unit::kAuto: break;
  }
  throw DataError("unit \"auto\" has no conversion factor (it must be resolved from the file)");
}

ColumnMap& ColumnMap::add(const std::string& column, Joint j, Side s, Quantity q, Unit u, double sign) {
  columns.push_back(ColumnSpec{column, j, s, q, u, sign});
  return *this;
}

void ColumnMap::validate() const {
  const std::string o = origin.empty() ? std::string("column map") : origin;
  if (time_column.empty()) throw ParamError(o + ": field time.column: empty");
  if (time_unit == TimeUnit::kFrame && !(frame_rate > 0 && std::isfinite(frame_rate)))
    throw ParamError(o + ": field time.rate: expected a frame rate > 0 Hz for time unit \"frame\", got " + num(frame_rate));
  if (columns.empty()) throw ParamError(o + ": field columns: expected at least one column");
  for (std::size_t i = 0; i < columns.size(); ++i) {
    const ColumnSpec& c = columns[i];
    const std::string w = o + ": field columns." + c.column;
    if (c.column.empty()) throw ParamError(o + ": field columns: empty column name");
    if (c.column == time_column) throw ParamError(w + ": the time column cannot also be a channel");
    if (!(c.sign == 1.0 || c.sign == -1.0)) throw ParamError(w + ".sign: expected +1 or -1, got " + num(c.sign));
    if (!unit_fits(c.quantity, c.unit))
      throw ParamError(w + ".unit: unit " + to_string(c.unit) + " does not fit quantity " + to_string(c.quantity));
    if ((c.joint == Joint::kGrf) != (c.quantity == Quantity::kForce))
      throw ParamError(w + ": joint grf goes with quantity force (and only it)");
    const bool leg = c.joint != Joint::kPelvisTilt;
    if (leg && c.side == Side::kNone) throw ParamError(w + ".side: expected left or right for joint " + to_string(c.joint));
    for (std::size_t k = 0; k < i; ++k) {
      if (columns[k].column == c.column) throw ParamError(w + ": column mapped twice");
      if (columns[k].joint == c.joint && columns[k].side == c.side && columns[k].quantity == c.quantity)
        throw ParamError(w + ": " + to_string(c.joint) + " " + to_string(c.quantity) + " " + to_string(c.side) +
                         " already comes from column \"" + columns[k].column + "\"");
    }
  }
}

ColumnMap parse_column_map(const std::string& json_text, const std::string& origin) {
  const detail::json j = detail::parse_json_text(json_text, origin);
  const detail::Field root(j, origin, "");
  if (!j.is_object()) root.fail("a JSON object at the top level");
  ColumnMap m;
  m.origin = origin;
  const detail::Field t = root["time"];
  m.time_column = t["column"].str();
  const std::string tu = t.str_or("unit", "s");
  if (tu == "s") m.time_unit = TimeUnit::kSecond;
  else if (tu == "ms") m.time_unit = TimeUnit::kMillisecond;
  else if (tu == "frame") {
    m.time_unit = TimeUnit::kFrame;
    m.frame_rate = t["rate"].num(Range::positive(1e6, "Hz"));
    m.first_frame = t.num_or("first_frame", 1.0, Range::closed(-1e9, 1e9, "frames"));
  } else {
    t["unit"].fail("one of s, ms, frame");
  }
  const detail::Field cols = root["columns"];
  if (!cols.value().is_object() || cols.value().empty()) cols.fail("an object of column name -> {joint, side, ...}");
  for (auto it = cols.value().begin(); it != cols.value().end(); ++it) {
    const detail::Field c = cols[it.key()];
    ColumnSpec s;
    s.column = it.key();
    s.joint = parse_joint(c["joint"]);
    s.side = c.has("side") ? parse_side(c["side"]) : Side::kNone;
    s.quantity = c.has("quantity") ? parse_quantity(c["quantity"])
                                   : (s.joint == Joint::kGrf ? Quantity::kForce : Quantity::kAngle);
    s.unit = parse_unit(c["unit"]);
    s.sign = c["sign"].num();
    if (s.sign != 1.0 && s.sign != -1.0) c["sign"].fail("+1 or -1");
    for (auto k = c.value().begin(); k != c.value().end(); ++k)
      if (k.key() != "joint" && k.key() != "side" && k.key() != "quantity" && k.key() != "unit" && k.key() != "sign")
        throw ParamError(origin + ": field columns." + s.column + "." + k.key() + ": unknown key");
    m.columns.push_back(s);
  }
  m.validate();
  return m;
}

ColumnMap load_column_map(const std::string& path) {
  std::string text;
  try {
    text = read_file(path, kMaxJsonBytes, "a JSON file");
  } catch (const DataError& e) {
    throw ParamError(e.what());
  }
  return parse_column_map(text, path);
}

Trial table_to_trial(const Table& table, const ColumnMap& map, Unit auto_angle_unit) {
  map.validate();
  const std::string& f = table.path;
  auto line_of = [&](Eigen::Index r) {
    return static_cast<std::size_t>(r) < table.lines.size() ? table.lines[static_cast<std::size_t>(r)]
                                                            : static_cast<std::size_t>(r) + 2;
  };
  if (!table.has(map.time_column))
    throw DataError(f + ": time column \"" + map.time_column + "\" (from " + map.origin + ") not in the file");
  Trial tr;
  tr.source = f;
  const Eigen::VectorXd raw_t = table.column(map.time_column);
  const Eigen::Index n = raw_t.size();
  tr.time.resize(n);
  for (Eigen::Index r = 0; r < n; ++r) {
    const double v = raw_t(r);
    if (!std::isfinite(v))
      throw DataError(f + ":" + std::to_string(line_of(r)) + ": time column \"" + map.time_column + "\": non-finite value");
    tr.time(r) = map.time_unit == TimeUnit::kSecond        ? v
                 : map.time_unit == TimeUnit::kMillisecond ? v * 1e-3
                                                           : (v - map.first_frame) / map.frame_rate;
    if (!(std::fabs(tr.time(r)) <= kMaxTrialTime))
      throw DataError(f + ":" + std::to_string(line_of(r)) + ": time column \"" + map.time_column + "\": " + num(v) +
                      " is outside [-" + num(kMaxTrialTime) + ", " + num(kMaxTrialTime) + "] s");
    if (r > 0 && !(tr.time(r) > tr.time(r - 1)))
      throw DataError(f + ":" + std::to_string(line_of(r)) + ": time " + num(v) +
                      (tr.time(r) == tr.time(r - 1) ? " duplicates the previous row" : " goes backwards from " + num(raw_t(r - 1))) +
                      " (time must increase strictly)");
  }
  if (n < 2) throw DataError(f + ": only " + std::to_string(n) + " data row (need at least 2)");
  for (const ColumnSpec& c : map.columns) {
    if (!table.has(c.column))
      throw DataError(f + ": column \"" + c.column + "\" (" + to_string(c.joint) + " " + to_string(c.side) + ", from " +
                      map.origin + ") not in the file");
    Unit u = c.unit;
    if (u == Unit::kAuto && c.quantity != Quantity::kForce) {
      if (auto_angle_unit == Unit::kAuto)
        throw DataError(f + ": column \"" + c.column + "\": unit \"auto\" but the file does not say its angle unit");
      u = c.quantity == Quantity::kAngle ? auto_angle_unit
                                         : (auto_angle_unit == Unit::kDeg ? Unit::kDegPerS : Unit::kRadPerS);
    }
    const double k = to_si(u) * c.sign;
    const double lim = channel_abs_max(c.quantity) / to_si(u);  // in the file's unit
    const Eigen::VectorXd raw = table.column(c.column);
    Channel ch;
    ch.joint = c.joint;
    ch.side = c.side;
    ch.quantity = c.quantity;
    ch.source = c.column;
    ch.values.resize(n);
    for (Eigen::Index r = 0; r < n; ++r) {
      if (!std::isfinite(raw(r)))
        throw DataError(f + ":" + std::to_string(line_of(r)) + ": column \"" + c.column + "\": non-finite value (NaN/Inf/empty cell)");
      if (!(std::fabs(raw(r)) <= lim))
        throw DataError(f + ":" + std::to_string(line_of(r)) + ": column \"" + c.column + "\": " + num(raw(r)) + " " +
                        to_string(u) + " is outside the plausible " + to_string(c.quantity) + " range [-" + num(lim) +
                        ", " + num(lim) + "] " + to_string(u));
      ch.values(r) = k * raw(r);
    }
    tr.channels.push_back(std::move(ch));
  }
  validate(tr);
  return tr;
}

Trial read_csv(const std::string& path, const ColumnMap& map) {
  TableOptions opt;
  opt.allow_non_finite = true;  // unmapped columns may hold NaN; mapped ones are checked
  opt.require_final_newline = true;
  return table_to_trial(read_table(path, opt), map);
}

std::vector<Event> read_events_csv(const std::string& path) {
  std::istringstream in(read_file(path, kMaxTextTableBytes, "an events CSV (time_s,side,event)"));
  std::string line;
  std::size_t lineno = 0;
  auto trim = [](std::string s) {
    while (!s.empty() && (s.back() == '\r' || s.back() == ' ' || s.back() == '"')) s.pop_back();
    std::size_t b = 0;
    while (b < s.size() && (s[b] == ' ' || s[b] == '"')) ++b;
    return s.substr(b);
  };
  auto split = [&](const std::string& l) {
    std::vector<std::string> out;
    std::stringstream ss(l);
    std::string cell;
    while (std::getline(ss, cell, ',')) out.push_back(trim(cell));
    return out;
  };
  if (!std::getline(in, line)) throw DataError(path + ": empty file");
  ++lineno;
  const auto head = split(line);
  if (head.size() != 3 || head[0] != "time_s" || head[1] != "side" || head[2] != "event")
    throw DataError(path + ":1: expected header \"time_s,side,event\", got \"" + trim(line) + "\"");
  std::vector<Event> ev;
  while (std::getline(in, line)) {
    ++lineno;
    if (trim(line).empty()) continue;
    const auto c = split(line);
    const std::string where = path + ":" + std::to_string(lineno) + ": ";
    if (c.size() != 3) throw DataError(where + "expected 3 cells, got " + std::to_string(c.size()));
    Event e;
    char* end = nullptr;
    e.time = std::strtod(c[0].c_str(), &end);
    if (c[0].empty() || *end != '\0' || !std::isfinite(e.time)) throw DataError(where + "time: not a finite number: \"" + c[0] + "\"");
    if (!(std::fabs(e.time) <= kMaxTrialTime))
      throw DataError(where + "time: " + c[0] + " s is outside [-" + num(kMaxTrialTime) + ", " + num(kMaxTrialTime) + "] s");
    if (c[1] == "Left") e.side = Side::kLeft;
    else if (c[1] == "Right") e.side = Side::kRight;
    else if (c[1] == "General") e.side = Side::kNone;
    else throw DataError(where + "side: expected Left, Right or General, got \"" + c[1] + "\"");
    if (c[2].empty()) throw DataError(where + "event: empty label");
    e.label = c[2];
    if (!ev.empty() && e.time < ev.back().time) throw DataError(where + "events not sorted by time");
    ev.push_back(e);
  }
  if (ev.empty()) throw DataError(path + ": no events");
  return ev;
}

}  // namespace tandem::io
