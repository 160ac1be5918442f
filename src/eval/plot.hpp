// Internal helpers of the HTML pages of tandem::eval (`tandem report`: report.cpp; `tandem eval
// --report`: benchmark_report.cpp): quoting for the shell, gnuplot and HTML, number formatting, file
// writing, and the gnuplot runner that turns a script into a figure or a warning.
// Not a public header (src/eval only). Not real-time code: writes files, runs gnuplot.
#pragma once

#include <array>
#include <string>
#include <vector>

namespace tandem::eval::detail {

inline constexpr std::array<const char*, 8> kColours = {"#1f77b4", "#d62728", "#2ca02c", "#ff7f0e",
                                                        "#9467bd", "#8c564b", "#e377c2", "#7f7f7f"};

std::string shell_quote(const std::string& s);  ///< a POSIX shell single-quoted word
std::string gp_quote(const std::string& s);     ///< a gnuplot single-quoted string
std::string html_escape(const std::string& s);
std::string csv_field(const std::string& s);    ///< one CSV field (RFC 4180 quoting when needed)
std::string full_precision(double v);           ///< %.17g: round-trips to the same double
std::string fmt(double v, int prec = 4);        ///< %.*g, "n/a" when not finite
std::string safe_name(const std::string& s);    ///< letters, digits, '-', '_' (others become '_')
/// Writes `text` to `path` (truncating); io::DataError on failure.
void write_text(const std::string& path, const std::string& text);

std::string caption_block(const std::string& text);                        ///< <p class="cap">
std::string figure_html(const std::string& rel, const std::string& alt);   ///< <img>, or a warning when rel is ""

/// Runs gnuplot scripts into fig_dir (scripts and logs in data_dir). A figure that cannot be drawn
/// (no gnuplot, a failed script) becomes a warning, never an exception. Every script starts by setting
/// `here` to its own folder (from ARG0), and names its data files (`file()`) and its image relative to
/// it, so `gnuplot DIR/data/x.gp` redraws fig/x.* from any working directory and after the report
/// folder was moved.
struct Plotter {
  std::string gnuplot, terminal, ext, fig_dir, data_dir;
  std::string fig_prefix = "fig/";             ///< how the page refers to fig_dir
  std::vector<std::string>* figures = nullptr;   ///< image files written (may be null)
  std::vector<std::string>* warnings = nullptr;  ///< figures not drawn and why (may be null)

  std::string term_line(int w, int h) const;
  /// The gnuplot expression naming a data file: `(here.'name')` for a file in data_dir (script-
  /// relative), else the absolute path quoted.
  std::string file(const std::string& path) const;
  /// Writes `<data_dir>/<name>.gp` (terminal, output, body) and runs it; returns the image's path
  /// relative to the page (fig_prefix + name + ext), or "" when it was not drawn.
  std::string run(const std::string& name, const std::string& body, int w, int h);
};

/// Creates a page's folder `out_dir` with fig/ and data/ (io::DataError when it cannot) and returns
/// the Plotter drawing into them with the terminal of gnuplot_terminal(gnuplot, format), which is
/// also stored in `terminal`; the figures and warnings go to the given lists.
Plotter page_plotter(const std::string& out_dir, const std::string& gnuplot, const std::string& format,
                     std::string& terminal, std::vector<std::string>& figures, std::vector<std::string>& warnings);

}  // namespace tandem::eval::detail
