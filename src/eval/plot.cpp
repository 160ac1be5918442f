#include "plot.hpp"

#include <cctype>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>

#include "tandem/eval/report.hpp"
#include "tandem/io/errors.hpp"

namespace tandem::eval::detail {

namespace fs = std::filesystem;

std::string shell_quote(const std::string& s) {
  std::string out = "'";
  for (char c : s) out += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return out + "'";
}

std::string gp_quote(const std::string& s) {
  std::string out = "'";
  for (char c : s) out += c == '\'' ? std::string("''") : std::string(1, c);
  return out + "'";
}

std::string html_escape(const std::string& s) {
  std::string o;
  for (char c : s) {
    switch (c) {
      case '&': o += "&amp;"; break;
      case '<': o += "&lt;"; break;
      case '>': o += "&gt;"; break;
      case '"': o += "&quot;"; break;
      default: o += c;
    }
  }
  return o;
}

std::string csv_field(const std::string& s) {
  if (s.find_first_of(",\"\r\n") == std::string::npos) return s;
  std::string q = "\"";
  for (char c : s) q += c == '"' ? std::string("\"\"") : std::string(1, c);
  return q + "\"";
}

std::string full_precision(double v) {
  char b[40];
  std::snprintf(b, sizeof b, "%.17g", v);
  return b;
}

std::string fmt(double v, int prec) {
  if (!std::isfinite(v)) return "n/a";
  char b[64];
  std::snprintf(b, sizeof b, "%.*g", prec, v);
  return b;
}

std::string safe_name(const std::string& s) {
  std::string o;
  for (char c : s) o += (std::isalnum(static_cast<unsigned char>(c)) || c == '-' || c == '_') ? c : '_';
  return o.empty() ? "run" : o;
}

void write_text(const std::string& path, const std::string& text) {
  std::ofstream f(path, std::ios::binary | std::ios::trunc);
  if (!f) throw io::DataError(path + ": cannot write");
  f << text;
  if (!f) throw io::DataError(path + ": write failed");
}

std::string caption_block(const std::string& text) { return "<p class=\"cap\">" + html_escape(text) + "</p>\n"; }

std::string figure_html(const std::string& rel, const std::string& alt) {
  if (rel.empty()) return "<p class=\"warn\">figure not drawn: " + html_escape(alt) + "</p>\n";
  return "<img src=\"" + html_escape(rel) + "\" alt=\"" + html_escape(alt) + "\">\n";
}

std::string Plotter::term_line(int w, int h) const {
  if (terminal == "svg") return "set terminal svg size " + std::to_string(w) + "," + std::to_string(h) + " background '#ffffff'";
  if (terminal == "pngcairo") return "set terminal pngcairo size " + std::to_string(w) + "," + std::to_string(h);
  return "set terminal png size " + std::to_string(w) + "," + std::to_string(h);
}

std::string Plotter::file(const std::string& path) const {
  std::error_code ec;
  const fs::path p = fs::absolute(path, ec), d = fs::absolute(data_dir, ec);
  if (p.parent_path().lexically_normal() == d.lexically_normal()) return "(here." + gp_quote(p.filename().string()) + ")";
  return gp_quote(p.string());
}

namespace {
/// The first lines of every script: `here` = the script's folder ("" when run without a path).
const char* kHerePreamble =
    "# Paths are relative to this script's folder: `gnuplot path/to/this.gp` works from any directory.\n"
    "here = exists(\"ARG0\") ? ARG0 : \"\"\n"
    "here_i = strlen(here); while (here_i > 0 && here[here_i:here_i] ne \"/\") { here_i = here_i - 1 }\n"
    "here = here_i > 0 ? here[1:here_i] : \"\"\n";
}  // namespace

std::string Plotter::run(const std::string& name, const std::string& body, int w, int h) {
  const std::string image = (fs::path(fig_dir) / (name + ext)).string();
  const std::string script = (fs::path(data_dir) / (name + ".gp")).string();
  if (terminal.empty()) {
    if (warnings) warnings->push_back(name + ": not drawn (gnuplot not available)");
    return "";
  }
  std::error_code ec;
  const fs::path rel_img = fs::absolute(image, ec).lexically_normal().lexically_relative(fs::absolute(data_dir, ec).lexically_normal());
  const std::string out_expr = rel_img.empty() ? gp_quote(fs::absolute(image, ec).string()) : "here." + gp_quote(rel_img.string());
  write_text(script, std::string(kHerePreamble) + term_line(w, h) + "\nset termoption noenhanced\nset output " + out_expr +
                         "\n" + body + "\nunset output\n");
  const std::string log = script + ".log";
  const std::string cmd = shell_quote(gnuplot) + " " + shell_quote(script) + " > " + shell_quote(log) + " 2>&1";
  const int rc = std::system(cmd.c_str());
  if (rc != 0 || !fs::exists(image, ec) || fs::file_size(image, ec) == 0) {
    if (warnings) warnings->push_back(name + ": gnuplot failed (see " + log + ")");
    return "";
  }
  if (figures) figures->push_back(image);
  return fig_prefix + name + ext;
}

Plotter page_plotter(const std::string& out_dir, const std::string& gnuplot, const std::string& format,
                     std::string& terminal, std::vector<std::string>& figures, std::vector<std::string>& warnings) {
  const fs::path out(out_dir);
  std::error_code ec;
  fs::create_directories(out / "fig", ec);
  fs::create_directories(out / "data", ec);
  if (ec) throw io::DataError(out_dir + ": cannot create directory: " + ec.message());
  terminal = gnuplot_terminal(gnuplot, format);
  Plotter pl;
  pl.gnuplot = gnuplot;
  pl.terminal = terminal;
  pl.ext = terminal == "svg" ? ".svg" : ".png";
  pl.fig_dir = (out / "fig").string();
  pl.data_dir = (out / "data").string();
  pl.figures = &figures;
  pl.warnings = &warnings;
  return pl;
}

}  // namespace tandem::eval::detail
