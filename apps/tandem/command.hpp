// Subcommands of the `tandem` program register themselves here, one file per subcommand.
#pragma once

#include <CLI/CLI.hpp>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <functional>
#include <stdexcept>
#include <string>
#include <vector>

#include "tandem/core/supervisor.hpp"
#include "tandem/io/errors.hpp"
#include "tandem/io/files.hpp"
#include "tandem/io/side.hpp"

namespace tandem::app {

/// A subcommand adds itself to the parent app and returns the action to run when it was chosen.
using CommandSetup = std::function<std::function<int()>(CLI::App& parent)>;

struct CommandRegistry {
  static std::vector<std::pair<std::string, CommandSetup>>& entries() {
    static std::vector<std::pair<std::string, CommandSetup>> e;
    return e;
  }
};

struct RegisterCommand {
  RegisterCommand(const std::string& name, CommandSetup setup) { CommandRegistry::entries().emplace_back(name, std::move(setup)); }
};

/// A usage error: the command line itself is wrong (an unknown or missing option, a value outside
/// its range, options that exclude each other, an output that is also an input). Exit code 2; every
/// other failure (a file that cannot be read or is malformed, an output that exists, a failed run)
/// exits with 1. Both print one line on stderr. The libraries' jobs (runtime::run_sim_job,
/// eval::run_eval_job) throw the same class for their options.
using UsageError = io::OptionError;

// ---- files named on the command line (docs/parameter_files.md, "Naming files") ----------------

/// The folder that holds the bundled presets (params/) and data (data/): --data-dir when given,
/// else the build's source tree when this program runs from its build folder, else the install's
/// share/tandem. The one place that knows where bundled files live.
std::string data_root();
/// Sets the --data-dir override ("" clears it).
void set_data_dir(const std::string& dir);

/// A file argument as the user wrote it, resolved under data_root() by io::resolve_input
/// (tandem/io/input_names.hpp): "preset:<method>/<name>" is <root>/params/<method>/<name>.json,
/// "data:<path>" <root>/data/<path>; anything else a path as given (relative to the current
/// directory, always). An unknown preset is a UsageError listing the presets. "" stays "".
std::string resolve_input(const std::string& spec);

/// The bundled file `relative` ("params/...", "data/...") under data_root(), for built-in defaults.
std::string bundled(const std::string& relative);

/// Option validators that accept only finite numbers inside a range (CLI::Range lets NaN through).
CLI::Validator finite_range(double lo, double hi, const std::string& unit, bool lo_open = false);

/// The shared --force flag text.
inline constexpr const char* kForceHelp = "Replace existing outputs (only ones tandem wrote: run directories, reports, files)";

/// Refuses (UsageError) an output path that names the same file as one of the inputs, with their
/// roles for the message ("--log and --input are the same file ...").
using io::refuse_output_is_input;

/// The one --prosthetic-side option of every command (docs/glossary.md, "Prosthetic side"): left or
/// right, also l, r, in any case (io::parse_side); with `allow_both` also both (fit, eval: each trial
/// serves both legs). Stores the canonical name ("left", "right", "both") in `out`; any other value is
/// a usage error (exit 2) naming the accepted values. The caller gives the default in `out`.
inline CLI::Option* add_prosthetic_side_option(CLI::App* app, std::string& out, const std::string& help,
                                               bool allow_both = false) {
  const std::string accepted = std::string(io::kSideSpellings) + (allow_both ? ", or both" : "");
  CLI::Validator v(
      [allow_both, accepted](std::string& value) -> std::string {
        if (const auto side = io::parse_side(value)) {
          value = io::to_string(*side);
          return {};
        }
        std::string low;
        for (char c : value) low += static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
        if (allow_both && low == "both") {
          value = low;
          return {};
        }
        return "expected " + accepted + ", got '" + value + "'";
      },
      allow_both ? "left|right|both" : "left|right");
  return app->add_option("--prosthetic-side", out, help)->transform(v);
}

/// The marker options of `--c3d` marker trials (fit mlcm, fit phase, eval): the marker names and the
/// longest gap filled (docs/data_formats.md, "C3D marker trials").
inline void add_marker_options(CLI::App* s, std::vector<std::string>& leg, std::vector<std::string>& prefixes,
                               std::vector<std::string>& pelvis, double& max_gap_s) {
  s->add_option("--leg-markers", leg,
                "With --c3d: hip (greater trochanter), knee (lateral epicondyle), ankle (lateral malleolus) marker "
                "names without the side prefix (default FTC,FLE,FAL)")
      ->expected(3)
      ->delimiter(',');
  s->add_option("--side-prefixes", prefixes, "With --c3d: left and right marker prefixes (default L_,R_)")
      ->expected(2)
      ->delimiter(',');
  s->add_option("--pelvis-markers", pelvis,
                "With --c3d: left and right anterior, then left and right posterior superior iliac spine markers "
                "(default L_IAS,R_IAS,L_IPS,R_IPS)")
      ->expected(4)
      ->delimiter(',');
  s->add_option("--max-marker-gap", max_gap_s,
                "With --c3d: marker gaps inside the record of up to this many seconds of missing frames are filled "
                "(cubic, from the frames around the gap; each named in the notes), longer ones refused; 0 refuses "
                "every gap")
      ->default_val(max_gap_s)
      ->check(finite_range(0, 10, "s"));
}

/// The side of a canonical name stored by add_prosthetic_side_option ("left" / "right"); "" or
/// "both" give io::Side::kNone.
inline io::Side prosthetic_side_of(const std::string& name) {
  return name == "left" ? io::Side::kLeft : name == "right" ? io::Side::kRight : io::Side::kNone;
}

/// The command line this process was started with, shell-quoted (for run records and reports).
const std::string& invocation();

/// A control rate given on the command line (`option`, e.g. "--rate"): finite and in
/// kControlRateMinHz..kControlRateMaxHz, else a UsageError naming the option and the value
/// (0, negative or NaN never mean "the default"). Returns the rate.
inline double checked_rate_option(const char* option, double hz) {
  if (!(std::isfinite(hz) && hz >= kControlRateMinHz && hz <= kControlRateMaxHz)) {
    char b[160];
    std::snprintf(b, sizeof b, "%s: expected a finite control rate in %g..%g Hz, got %g", option, kControlRateMinHz,
                  kControlRateMaxHz, hz);
    throw UsageError(b);
  }
  return hz;
}

}  // namespace tandem::app
