#include "tandem/io/run_record.hpp"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <sstream>

#include "json_fields.hpp"
#include "tandem/io/errors.hpp"
#include "tandem/io/table.hpp"
#include "tandem/io/trial.hpp"

namespace tandem::io {

Eigen::Index RunRecord::column_index(const std::string& name) const {
  for (std::size_t i = 0; i < columns.size(); ++i)
    if (columns[i] == name) return static_cast<Eigen::Index>(i);
  return -1;
}

Eigen::VectorXd RunRecord::column(const std::string& name) const {
  const Eigen::Index i = column_index(name);
  if (i < 0) throw DataError("run '" + input + "': no time-series column '" + name + "'");
  return series.col(i);
}

namespace {

/// %.9g for the data; time (column 0) with all 17 digits, so that times that increase in double still
/// increase once written (e.g. 1 kHz samples after 1e5 s).
std::string format_cell(double v, bool full = false) {
  if (!std::isfinite(v)) return std::isnan(v) ? "nan" : (v > 0 ? "inf" : "-inf");
  char buf[32];
  std::snprintf(buf, sizeof buf, full ? "%.17g" : "%.9g", v);
  return buf;
}

void check(const RunRecord& r) {
  if (r.columns.empty() || r.columns[0] != "t_s") throw DataError("run record: the first column must be t_s");
  if (r.series.cols() != static_cast<Eigen::Index>(r.columns.size()))
    throw DataError("run record: " + std::to_string(r.columns.size()) + " column names but " +
                    std::to_string(r.series.cols()) + " columns of data");
  for (Eigen::Index i = 0; i < r.series.rows(); ++i) {
    if (!std::isfinite(r.series(i, 0))) throw DataError("run record: row " + std::to_string(i) + ": t_s is not finite");
    if (i > 0 && !(r.series(i, 0) > r.series(i - 1, 0)))
      throw DataError("run record: row " + std::to_string(i) + ": t_s does not increase");
  }
  for (const RunEvent& e : r.events)
    if ((e.side != 'L' && e.side != 'R') || (e.kind != "heel_strike" && e.kind != "toe_off") || !std::isfinite(e.t))
      throw DataError("run record: bad event (side must be L or R, kind heel_strike or toe_off, t finite)");
}

}  // namespace

void write_run(const std::string& dir, const RunRecord& r, Overwrite ow) {
  check(r);
  StagedDirectory staged(dir, ow, "run.json");
  const std::filesystem::path d(staged.path());

  std::string csv;
  csv.reserve(static_cast<std::size_t>(r.series.rows() * r.series.cols()) * 12 + 256);
  for (std::size_t c = 0; c < r.columns.size(); ++c) csv += (c ? "," : "") + r.columns[c];
  csv += "\n";
  for (Eigen::Index i = 0; i < r.series.rows(); ++i) {
    for (Eigen::Index c = 0; c < r.series.cols(); ++c) {
      if (c) csv += ',';
      csv += format_cell(r.series(i, c), c == 0);
    }
    csv += '\n';
  }
  write_file_atomic((d / "timeseries.csv").string(), csv, Overwrite::kRefuse);

  detail::json j;
  j["format"] = "tandem-run";
  j["version"] = 1;
  j["kind"] = r.kind;
  j["controller"] = r.controller;
  j["params"] = {{"path", r.params_path}, {"name", r.params_name}, {"hash", r.params_hash}};
  j["input"] = r.input;
  if (r.prosthetic_side != Side::kNone) j["prosthetic_side"] = to_string(r.prosthetic_side);
  detail::json files = detail::json::array();
  for (const UsedFile& u : r.files) files.push_back({{"role", u.role}, {"path", u.path}, {"hash", u.hash}});
  j["files"] = files;
  j["command"] = r.command;
  j["notes"] = r.notes;
  detail::json m = detail::json::object();
  for (const auto& [k, v] : r.metrics) m[k] = std::isfinite(v) ? detail::json(v) : detail::json(nullptr);
  j["metrics"] = m;
  detail::json ev = detail::json::array();
  for (const RunEvent& e : r.events) ev.push_back({{"t", e.t}, {"side", std::string(1, e.side)}, {"kind", e.kind}});
  j["events"] = ev;
  j["columns"] = r.columns;
  j["rows"] = r.series.rows();
  write_file_atomic((d / "run.json").string(), j.dump(2) + "\n", Overwrite::kRefuse);
  staged.commit();
}

RunRecord read_run(const std::string& dir) {
  const std::filesystem::path d(dir);
  const std::string jpath = (d / "run.json").string();
  const detail::json j = detail::parse_json_file(jpath);
  const detail::Field f(j, jpath, "");
  RunRecord r;
  if (f["format"].str() != "tandem-run") f["format"].fail("\"tandem-run\"");
  if (f["version"].integer() != 1) f["version"].fail("1 (the only version this build reads)");
  r.kind = f["kind"].str();
  r.controller = f["controller"].str();
  r.params_path = f["params"]["path"].str();
  r.params_name = f["params"]["name"].str();
  r.params_hash = f["params"]["hash"].str();
  r.input = f["input"].str();
  if (f.has("prosthetic_side")) {
    const std::string v = f["prosthetic_side"].str();
    const std::optional<Side> side = parse_side(v);
    if (!side || v != to_string(*side)) f["prosthetic_side"].fail("\"left\" or \"right\"");
    r.prosthetic_side = *side;
  }
  if (f.has("files"))
    for (std::size_t i = 0; i < f["files"].size(); ++i) {
      const detail::Field u = f["files"].at(i);
      r.files.push_back({u["role"].str(), u["path"].str(), u["hash"].str()});
    }
  r.command = f["command"].str();
  for (std::size_t i = 0; i < f["notes"].size(); ++i) r.notes.push_back(f["notes"].at(i).str());
  const detail::Field m = f["metrics"];
  if (!m.value().is_object()) m.fail("an object");
  for (const auto& [k, v] : m.value().items())
    r.metrics[k] = v.is_null() ? std::nan("") : m[k].num();
  const detail::Field ev = f["events"];
  for (std::size_t i = 0; i < ev.size(); ++i) {
    const std::string side = ev.at(i)["side"].str();
    if (side != "L" && side != "R") ev.at(i)["side"].fail("\"L\" or \"R\"");
    r.events.push_back({ev.at(i)["t"].num(Range::closed(-kMaxTrialTime, kMaxTrialTime, "s")), side[0], ev.at(i)["kind"].str()});
  }
  for (std::size_t i = 0; i < f["columns"].size(); ++i) r.columns.push_back(f["columns"].at(i).str());
  const int rows = f["rows"].integer(0, 100000000);

  TableOptions opt;
  opt.delimiter = ',';
  opt.allow_non_finite = true;
  opt.require_final_newline = true;
  const Table t = read_table((d / "timeseries.csv").string(), opt);
  if (t.names != r.columns) throw DataError(t.path + ": header does not match the columns listed in " + jpath);
  if (t.rows() != rows)
    throw DataError(t.path + ": " + std::to_string(t.rows()) + " rows, but " + jpath + " says " + std::to_string(rows));
  r.series = t.data;
  try {
    check(r);
  } catch (const DataError& e) {
    throw DataError(dir + ": " + e.what());
  }
  return r;
}

std::string command_line(int argc, const char* const* argv) {
  std::string out;
  for (int i = 0; i < argc; ++i) {
    std::string a = argv[i] ? argv[i] : "";
    const bool plain = !a.empty() && a.find_first_not_of(
        "abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789-_./=:,+@%") == std::string::npos;
    if (i) out += ' ';
    if (plain) {
      out += a;
    } else {
      out += '\'';
      for (char ch : a) out += ch == '\'' ? std::string("'\\''") : std::string(1, ch);
      out += '\'';
    }
  }
  return out;
}

}  // namespace tandem::io
