// Gait data readers (tandem::io): trials from CSV with a column map, OpenSim .mot/.sto and C3D; the
// C3D file itself; sagittal angles from markers; events; manifests; column maps; file names
// (preset:, data:).
#include <algorithm>
#include <cctype>
#include <filesystem>
#include <stdexcept>

#include "bindings.hpp"
#include "tandem/io/c3d.hpp"
#include "tandem/io/csv_reader.hpp"
#include "tandem/io/input_names.hpp"
#include "tandem/io/manifest.hpp"
#include "tandem/io/markers.hpp"
#include "tandem/io/opensim.hpp"

namespace tandem::python {
namespace {

std::string lower_ext(const std::string& path) {
  std::string e = std::filesystem::path(path).extension().string();
  std::transform(e.begin(), e.end(), e.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return e;
}

/// A column map from what read_trial(map=...) takes: a ColumnMap, JSON text, or a spec.
io::ColumnMap to_map(py::handle h) {
  if (py::isinstance<io::ColumnMap>(h)) return h.cast<io::ColumnMap>();
  const std::string s = h.cast<std::string>();
  const auto first = s.find_first_not_of(" \t\r\n");
  if (first != std::string::npos && s[first] == '{') return io::parse_column_map(s, "column map (JSON text)");
  return io::resolve_column_map(s);
}

bool has_point(const io::C3dFile& f, const std::string& label) { return f.point_index(label) >= 0; }

/// The Plug-in-Gait map of a C3D file that has its angle points (suffix detected, pelvis when
/// present), else an empty map (a marker-only file: use sagittal_from_markers).
io::ColumnMap default_c3d_map(const io::C3dFile& f) {
  const std::string suffix = io::plugin_gait_suffix(f);
  if (!has_point(f, "LHipAngles" + suffix) && !has_point(f, "RHipAngles" + suffix)) {
    io::ColumnMap m;
    m.origin = "no map (the file has no Plug-in-Gait angle points)";
    return m;
  }
  return io::plugin_gait_map(suffix, has_point(f, "LPelvisAngles" + suffix));
}

std::vector<io::Event> events_of_file(const std::string& path) {
  if (lower_ext(path) == ".c3d") return io::read_c3d(path).events;
  return io::read_events_csv(path);
}

io::Trial read_trial(const std::string& path, py::handle map, py::handle events) {
  io::Trial t;
  if (lower_ext(path) == ".c3d") {
    const io::C3dFile f = io::read_c3d(path);
    t = io::c3d_to_trial(f, map.is_none() ? default_c3d_map(f) : to_map(map));
  } else {
    if (map.is_none())
      throw std::invalid_argument(path + ": a column map is needed for " + (lower_ext(path).empty() ? "this file" : lower_ext(path)) +
                                  " files (map=\"builtin:opensim_ik:+1\", a map file, JSON text or a dict; "
                                  "docs/data_formats.md): nothing is guessed from column names");
    t = io::read_gait_trial(path, to_map(map));
  }
  if (!events.is_none()) {
    const std::vector<io::Event> ev = events_of_file(events.cast<std::string>());
    t.events.insert(t.events.end(), ev.begin(), ev.end());
    io::sort_events(t.events);
    io::validate(t);
  }
  return t;
}

py::list column_specs(const io::ColumnMap& m) {
  py::list out;
  for (const auto& c : m.columns)
    out.append(py::dict(py::arg("column") = c.column, py::arg("joint") = io::to_string(c.joint),
                        py::arg("side") = io::to_string(c.side), py::arg("quantity") = io::to_string(c.quantity),
                        py::arg("unit") = io::to_string(c.unit), py::arg("sign") = c.sign));
  return out;
}

std::string channel_key(const io::Channel& c) {
  std::string k = std::string(io::to_string(c.joint)) + "_" + io::to_string(c.quantity);
  if (c.side != io::Side::kNone) k += std::string("_") + io::to_string(c.side);
  return k;
}

py::object parameter_value(const io::C3dParameter& p) {
  if (p.type == -1) return py::cast(p.strings);
  return py::cast(p.numbers);
}

}  // namespace

void bind_readers(py::module_& m) {
  m.def(
      "_resolve_input",
      [](const std::string& name, const std::string& data_root, bool plain_or_bundled) {
        return io::resolve_input(name, data_root, plain_or_bundled ? io::PlainPath::kOrBundled : io::PlainPath::kAsGiven);
      },
      py::arg("name"), py::arg("data_root"), py::arg("plain_or_bundled"),
      "A file argument resolved by the program's rule (io::resolve_input): preset:<method>/<name>, "
      "data:<path> under data_root; an unknown preset or a bad bundled name is a ValueError.");
  py::class_<io::Channel>(m, "Channel", "One channel of a trial on its time vector: SI, tandem's sign convention.")
      .def(py::init([](const std::string& joint, const std::string& side, const std::string& quantity,
                       const Eigen::VectorXd& values, const std::string& source) {
             io::Channel c;
             c.joint = parse_joint(joint);
             c.side = parse_side(side);
             c.quantity = parse_quantity(quantity);
             c.values = values;
             c.source = source;
             return c;
           }),
           py::arg("joint"), py::arg("side"), py::arg("quantity"), py::arg("values"), py::arg("source") = "")
      .def_property("joint", [](const io::Channel& c) { return std::string(io::to_string(c.joint)); },
                    [](io::Channel& c, const std::string& s) { c.joint = parse_joint(s); })
      .def_property("side", [](const io::Channel& c) { return std::string(io::to_string(c.side)); },
                    [](io::Channel& c, const std::string& s) { c.side = parse_side(s); })
      .def_property("quantity", [](const io::Channel& c) { return std::string(io::to_string(c.quantity)); },
                    [](io::Channel& c, const std::string& s) { c.quantity = parse_quantity(s); })
      .def_property_readonly("unit", [](const io::Channel& c) { return std::string(unit_of(c.quantity)); },
                             "rad, rad/s or N")
      .def_property_readonly("key", &channel_key, "<joint>_<quantity>[_<side>], e.g. knee_angle_left")
      .def_readwrite("source", &io::Channel::source, "the file's column / point it came from")
      .def_readwrite("values", &io::Channel::values)
      .def("__repr__", [](const io::Channel& c) {
        return "<Channel " + channel_key(c) + " [" + unit_of(c.quantity) + "] from '" + c.source + "', " +
               std::to_string(c.values.size()) + " samples>";
      });

  py::class_<io::Event>(m, "Event", "A gait event: label \"Foot Strike\" (heel strike) or \"Foot Off\" (toe off).")
      .def(py::init([](double time, const std::string& side, const std::string& label) {
             return io::Event{time, parse_side(side), label};
           }),
           py::arg("time"), py::arg("side"), py::arg("label"))
      .def_readwrite("time", &io::Event::time, "s")
      .def_property("side", [](const io::Event& e) { return std::string(io::to_string(e.side)); },
                    [](io::Event& e, const std::string& s) { e.side = parse_side(s); })
      .def_readwrite("label", &io::Event::label)
      .def("__repr__", [](const io::Event& e) {
        return "Event(time=" + std::to_string(e.time) + ", side='" + io::to_string(e.side) + "', label='" + e.label + "')";
      });
  m.attr("FOOT_STRIKE") = io::kFootStrike;
  m.attr("FOOT_OFF") = io::kFootOff;

  py::class_<io::AnalogChannel>(m, "AnalogChannel", "A raw analog channel (C3D ANALOG) at its own rate, scaled.")
      .def_readonly("name", &io::AnalogChannel::name)
      .def_readonly("unit", &io::AnalogChannel::unit)
      .def_readonly("values", &io::AnalogChannel::values);

  py::class_<io::Trial>(m, "Trial",
                        "A recorded trial: time (s), channels in SI with side, events, analog channels, metadata. "
                        "Lists (channels, events) are copies: assign them back to change the trial.")
      .def(py::init([](const Eigen::VectorXd& time, const std::vector<io::Channel>& channels,
                       const std::vector<io::Event>& events, const std::string& source) {
             io::Trial t;
             t.source = source;
             t.time = time;
             t.channels = channels;
             t.events = events;
             io::sort_events(t.events);
             io::validate(t);
             return t;
           }),
           py::arg("time"), py::arg("channels") = std::vector<io::Channel>{}, py::arg("events") = std::vector<io::Event>{},
           py::arg("source") = "python", "A trial from arrays (validated like a file: increasing time, finite values).")
      .def_readwrite("source", &io::Trial::source)
      .def_readwrite("time", &io::Trial::time, "s, strictly increasing")
      .def_readwrite("channels", &io::Trial::channels)
      .def_readwrite("events", &io::Trial::events)
      .def_readwrite("analog_time", &io::Trial::analog_time)
      .def_readwrite("analog", &io::Trial::analog)
      .def_readwrite("metadata", &io::Trial::metadata)
      .def_property_readonly("rate", &io::Trial::rate, "Hz, mean sample rate")
      .def(
          "has",
          [](const io::Trial& t, const std::string& joint, const std::string& side, const std::string& quantity) {
            return t.has(parse_joint(joint), parse_side(side), parse_quantity(quantity));
          },
          py::arg("joint"), py::arg("side") = "none", py::arg("quantity") = "angle")
      .def(
          "get",
          [](const io::Trial& t, const std::string& joint, const std::string& side, const std::string& quantity) {
            return t.get(parse_joint(joint), parse_side(side), parse_quantity(quantity)).values;
          },
          py::arg("joint"), py::arg("side") = "none", py::arg("quantity") = "angle",
          "The values of one channel (DataError naming the file if absent).")
      .def(
          "columns",
          [](const io::Trial& t) {
            py::dict d;
            d["time"] = t.time;
            for (const auto& c : t.channels) d[py::str(channel_key(c))] = c.values;
            return d;
          },
          "Every channel as {key: values} (keys as Channel.key) plus 'time'.")
      .def(
          "units",
          [](const io::Trial& t) {
            py::dict d;
            d["time"] = "s";
            for (const auto& c : t.channels) d[py::str(channel_key(c))] = unit_of(c.quantity);
            return d;
          },
          "The unit of every entry of columns().")
      .def(
          "events_of",
          [](const io::Trial& t, const std::string& label, const std::string& side) {
            return t.events_of(label, parse_side(side));
          },
          py::arg("label"), py::arg("side") = "none")
      .def("validate", [](const io::Trial& t) { io::validate(t); },
           "DataError unless time increases strictly, every channel is as long and finite, events are sorted.")
      .def("__repr__", [](const io::Trial& t) {
        return "<Trial '" + t.source + "': " + std::to_string(t.time.size()) + " samples, " +
               std::to_string(t.channels.size()) + " channels, " + std::to_string(t.events.size()) + " events>";
      });

  py::class_<io::ColumnMap>(m, "ColumnMap", "Which column is which joint, side, quantity, unit and sign (docs/data_formats.md).")
      .def_readonly("origin", &io::ColumnMap::origin)
      .def_readonly("time_column", &io::ColumnMap::time_column)
      .def_property_readonly("columns", &column_specs)
      .def("__repr__", [](const io::ColumnMap& c) {
        return "<ColumnMap '" + c.origin + "': " + std::to_string(c.columns.size()) + " columns>";
      });
  m.def("column_map", &to_map, py::arg("spec"),
        "A column map from a spec: \"builtin:opensim_ik:+1\" | \"builtin:opensim_ik:-1\" | \"builtin:plugin_gait[:SUFFIX]\", "
        "a column-map JSON file, or JSON text.");
  m.def("opensim_ik_map", &io::opensim_ik_map, py::arg("knee_sign"),
        "OpenSim IK coordinates; knee_sign -1 for Gait2354/Gait2392 (knee flexion negative), +1 for Rajagopal.");
  m.def("plugin_gait_map", &io::plugin_gait_map, py::arg("suffix") = "", py::arg("pelvis") = false,
        "Vicon Plug-in-Gait angle points (L/RHipAngles.X, ...); pelvis: LPelvisAngles.X as pelvis_tilt (sign -1).");

  m.def("_read_trial", &read_trial, py::arg("path"), py::arg("map"), py::arg("events"));
  m.def("read_events_csv", &io::read_events_csv, py::arg("path"), "Events from a CSV with time_s, side, event.");

  py::class_<io::C3dFile>(m, "C3dFile", "A whole C3D file: points, analog channels, events, parameters.")
      .def_readonly("path", &io::C3dFile::path)
      .def_property_readonly("processor",
                             [](const io::C3dFile& f) {
                               return f.processor == io::C3dProcessor::kIntel ? "intel"
                                      : f.processor == io::C3dProcessor::kDec ? "dec"
                                                                               : "mips";
                             })
      .def_readonly("float_storage", &io::C3dFile::float_storage)
      .def_readonly("point_rate", &io::C3dFile::point_rate, "Hz")
      .def_readonly("analog_rate", &io::C3dFile::analog_rate, "Hz")
      .def_readonly("first_frame", &io::C3dFile::first_frame)
      .def_readonly("frames", &io::C3dFile::frames)
      .def_readonly("point_labels", &io::C3dFile::point_labels)
      .def_property_readonly(
          "points",
          [](const io::C3dFile& f) {
            const py::ssize_t nf = f.points.rows(), np = f.points.cols() / 3;
            py::array_t<double> a({nf, np, py::ssize_t(3)});
            auto r = a.mutable_unchecked<3>();
            for (py::ssize_t i = 0; i < nf; ++i)
              for (py::ssize_t p = 0; p < np; ++p)
                for (py::ssize_t c = 0; c < 3; ++c) r(i, p, c) = f.points(i, 3 * p + c);
            return a;
          },
          "frames x points x 3 (X, Y, Z in POINT:UNITS; angle points in ANGLE_UNITS); NaN where invalid")
      .def_readonly("residuals", &io::C3dFile::residuals)
      .def_readonly("analog_labels", &io::C3dFile::analog_labels)
      .def_readonly("analog_units", &io::C3dFile::analog_units)
      .def_readonly("analog", &io::C3dFile::analog, "(frames * analog_per_frame) x channels, scaled")
      .def_readonly("events", &io::C3dFile::events)
      .def_property_readonly(
          "time", [](const io::C3dFile& f) {
            Eigen::VectorXd t(f.frames);
            for (long i = 0; i < f.frames; ++i) t(i) = f.frame_time(i);
            return t;
          },
          "s, time of every frame on the clock of the events")
      .def_property_readonly(
          "parameters",
          [](const io::C3dFile& f) {
            py::dict d;
            for (const auto& [k, p] : f.parameters) d[py::str(k)] = parameter_value(p);
            return d;
          },
          "{\"GROUP:NAME\": numbers or strings}")
      .def("point_index", &io::C3dFile::point_index, py::arg("label"))
      .def("__repr__", [](const io::C3dFile& f) {
        return "<C3dFile '" + f.path + "': " + std::to_string(f.frames) + " frames at " + std::to_string(f.point_rate) +
               " Hz, " + std::to_string(f.point_labels.size()) + " points>";
      });
  m.def("read_c3d", &io::read_c3d, py::arg("path"), "Reads a whole C3D file (Intel, DEC, MIPS; integer or float).");
  m.def("c3d_to_trial", &io::c3d_to_trial, py::arg("c3d"), py::arg("map"), "A trial from a C3D file and a map.");
  m.def("plugin_gait_suffix", &io::plugin_gait_suffix, py::arg("c3d"));

  py::class_<io::SagittalMarkerSet>(m, "SagittalMarkerSet",
                                    "Marker names of sagittal_from_markers (defaults: ISB / Schreiber 2019 names).")
      .def(py::init<>())
      .def_readwrite("left_prefix", &io::SagittalMarkerSet::left_prefix)
      .def_readwrite("right_prefix", &io::SagittalMarkerSet::right_prefix)
      .def_readwrite("hip", &io::SagittalMarkerSet::hip, "greater trochanter")
      .def_readwrite("knee", &io::SagittalMarkerSet::knee, "lateral femoral epicondyle")
      .def_readwrite("ankle", &io::SagittalMarkerSet::ankle, "lateral malleolus")
      .def_readwrite("pelvis_anterior", &io::SagittalMarkerSet::pelvis_anterior, "averaged")
      .def_readwrite("pelvis_posterior", &io::SagittalMarkerSet::pelvis_posterior, "averaged")
      .def_readwrite("max_gap_s", &io::SagittalMarkerSet::max_gap_s,
                     "gaps inside the record of up to this many seconds of missing frames are filled (cubic), longer "
                     "ones refused; 0 refuses every gap");
  py::class_<fit::SagittalKinematics>(m, "SagittalKinematics",
                                     "Sagittal angles from markers: trial (thigh, knee, hip of both sides, pelvis_tilt), "
                                     "the pelvis progression and the lab frame found from the data.")
      .def_readonly("trial", &fit::SagittalKinematics::trial)
      .def_readonly("progression_m", &fit::SagittalKinematics::progression_m)
      .def_property_readonly("up", [](const fit::SagittalKinematics& k) { return Eigen::Vector3d(k.up); })
      .def_property_readonly("forward", [](const fit::SagittalKinematics& k) { return Eigen::Vector3d(k.forward); })
      .def_readonly("notes", &fit::SagittalKinematics::notes, "what the reading did to the data (marker gaps filled)");
  m.def(
      "sagittal_from_markers",
      [](py::handle c3d, const io::SagittalMarkerSet& ms) {
        if (py::isinstance<io::C3dFile>(c3d)) return io::sagittal_from_markers(c3d.cast<const io::C3dFile&>(), ms);
        return io::sagittal_from_markers(io::read_c3d(c3d.cast<std::string>()), ms);
      },
      py::arg("c3d"), py::arg("markers") = io::SagittalMarkerSet{},
      "Thigh inclination, knee and hip joint angles and pelvis tilt from the lateral leg and pelvis markers of a C3D "
      "file (a path or a C3dFile); docs/training.md, \"MLCM from markers\".");
  m.def("progression_speed", &fit::progression_speed, py::arg("kinematics"), py::arg("t0"), py::arg("t1"),
        "m/s, least-squares slope of the pelvis progression over [t0, t1].");

  py::class_<io::StorageFile>(m, "StorageFile", "An OpenSim Storage file (.mot, .sto): header and numeric table.")
      .def_readonly("path", &io::StorageFile::path)
      .def_readonly("name", &io::StorageFile::name)
      .def_readonly("header", &io::StorageFile::header)
      .def_readonly("in_degrees", &io::StorageFile::in_degrees)
      .def_readonly("has_in_degrees", &io::StorageFile::has_in_degrees)
      .def_property_readonly("names", [](const io::StorageFile& f) { return f.table.names; })
      .def_property_readonly("data", [](const io::StorageFile& f) { return f.table.data; }, "rows x columns")
      .def(
          "column", [](const io::StorageFile& f, const std::string& n) { return f.table.column(n); }, py::arg("name"));
  m.def("read_storage", &io::read_storage, py::arg("path"));
  m.def(
      "read_table",
      [](const std::string& path, const std::string& delimiter, bool allow_non_finite) {
        io::TableOptions o;
        if (delimiter.size() > 1) throw std::invalid_argument("delimiter: expected one character or empty (detect)");
        o.delimiter = delimiter.empty() ? 0 : delimiter[0];
        o.allow_non_finite = allow_non_finite;
        const io::Table t = io::read_table(path, o);
        return py::make_tuple(t.names, t.data);
      },
      py::arg("path"), py::arg("delimiter") = "", py::arg("allow_non_finite") = false,
      "A numeric table with one header line: (names, rows x columns).");

  py::class_<io::TrialSpec>(m, "TrialSpec")
      .def_readonly("file", &io::TrialSpec::file)
      .def_readonly("subject", &io::TrialSpec::subject)
      .def_readonly("map", &io::TrialSpec::map)
      .def_readonly("name", &io::TrialSpec::name)
      .def("__repr__", [](const io::TrialSpec& s) { return "<TrialSpec " + s.subject + " '" + s.file + "'>"; });
  py::class_<io::TrialManifest>(m, "TrialManifest", "A trial manifest (docs/training.md): subject, file, map per trial.")
      .def_readonly("path", &io::TrialManifest::path)
      .def_readonly("activity", &io::TrialManifest::activity)
      .def_readonly("prosthetic_side", &io::TrialManifest::prosthetic_side)
      .def_readonly("trials", &io::TrialManifest::trials);
  m.def("read_manifest", &io::read_trial_manifest, py::arg("path"), py::arg("base") = std::string(),
        "Reads a trial manifest; `base` overrides the manifest's \"base\" folder of the data set (as --manifest-base).");
}

}  // namespace tandem::python
