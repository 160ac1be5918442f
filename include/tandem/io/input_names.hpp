// How a file argument names a file (docs/parameter_files.md, "Naming files"): the one rule of the
// command-line program and the Python module.
//
//   preset:<method>/<name>   the bundled parameter file <root>/params/<method>/<name>.json
//   data:<folder>/<file>     the bundled data file <root>/data/<folder>/<file>
//   anything else            a path, exactly as given (a relative path is relative to the current
//                            directory; it is never looked up elsewhere)
//
// <root> is the folder of the bundled files (the install's share/tandem, or the source tree of a
// build); the caller knows where it runs from and passes it in.
#pragma once

#include <stdexcept>
#include <string>
#include <vector>

namespace tandem::io {

/// A file argument that names no file: an unknown preset, a bundled name that is empty or climbs
/// out of its folder with "..". The message begins with the name as written and says where it was
/// looked for. (An invalid_argument: the command line reports it as a usage error, Python as
/// ValueError.)
class InputNameError : public std::invalid_argument {
 public:
  explicit InputNameError(const std::string& msg) : std::invalid_argument(msg) {}
};

/// How a plain path (neither preset: nor data:) resolves.
enum class PlainPath {
  kAsGiven,    ///< exactly as given: the command line's rule
  kOrBundled,  ///< as given when absolute or existing, else <root>/<path> when that exists, else as given
               ///< (Python's tandem.resource_path: "params/fsm/default_knee.json" from any folder)
};

/// True for "preset:..." and "data:..." names.
bool is_bundled_name(const std::string& name);

/// The file `name` names, under the bundled-files folder `data_root`. A preset must exist (a
/// trailing ".json" is accepted); a data: name is joined without a check, so the reader that opens
/// it names the missing file. Throws InputNameError for an unknown preset (listing the bundled
/// presets) and for an empty bundled name or one with "..". "" stays "".
std::string resolve_input(const std::string& name, const std::string& data_root,
                          PlainPath plain = PlainPath::kAsGiven);

/// resolve_input (the command line's rule) for a job's file option: a name that names no file is an
/// io::OptionError (errors.hpp), the command line's usage error and Python's ValueError.
std::string resolve_option_input(const std::string& name, const std::string& data_root);

/// The bundled presets under <data_root>/params, sorted: "clme/vallery2009_level", ...
std::vector<std::string> bundled_presets(const std::string& data_root);

}  // namespace tandem::io
