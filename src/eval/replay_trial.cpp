#include "tandem/eval/replay_trial.hpp"

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <stdexcept>

#include "tandem/fit/gait.hpp"
#include "tandem/fit/signal.hpp"
#include "tandem/io/c3d.hpp"
#include "tandem/io/csv_reader.hpp"
#include "tandem/io/manifest.hpp"
#include "tandem/io/opensim.hpp"

namespace tandem::eval {

namespace fs = std::filesystem;

namespace {

std::string lower_ext(const std::string& p) {
  std::string e = fs::path(p).extension().string();
  for (char& c : e) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return e;
}

bool ends_with(const std::string& s, const std::string& suffix) {
  return s.size() >= suffix.size() && s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
}

io::ColumnMap default_csv_map() {
  io::ColumnMap m;
  m.origin = "built-in angle CSV map (time_s, hip/knee_flexion_<l|r>_deg, flexion positive)";
  m.time_column = "time_s";
  m.add("hip_flexion_l_deg", io::Joint::kHip, io::Side::kLeft, io::Quantity::kAngle, io::Unit::kDeg, 1)
      .add("knee_flexion_l_deg", io::Joint::kKnee, io::Side::kLeft, io::Quantity::kAngle, io::Unit::kDeg, 1)
      .add("hip_flexion_r_deg", io::Joint::kHip, io::Side::kRight, io::Quantity::kAngle, io::Unit::kDeg, 1)
      .add("knee_flexion_r_deg", io::Joint::kKnee, io::Side::kRight, io::Quantity::kAngle, io::Unit::kDeg, 1);
  return m;
}

std::vector<io::Event> events_from_file(const std::string& path) {
  std::vector<io::Event> ev;
  if (lower_ext(path) == ".c3d") {
    ev = io::read_c3d(path).events;
  } else {
    ev = io::read_events_csv(path);
  }
  io::sort_events(ev);
  return ev;
}

io::Side to_side(char c) { return c == 'L' ? io::Side::kLeft : io::Side::kRight; }

std::vector<GaitEvent> to_gait_events(const std::vector<io::Event>& ev) {
  std::vector<GaitEvent> out;
  for (const auto& e : ev) {
    if (e.side == io::Side::kNone) continue;
    GaitEvent g;
    g.t = e.time;
    g.side = e.side == io::Side::kLeft ? 'L' : 'R';
    if (e.label == io::kFootStrike)
      g.kind = GaitEvent::kHeelStrike;
    else if (e.label == io::kFootOff)
      g.kind = GaitEvent::kToeOff;
    else
      continue;
    out.push_back(g);
  }
  return out;
}

Eigen::VectorXd on_grid(const Eigen::VectorXd& t, const Eigen::VectorXd& x, const Eigen::VectorXd& tq) {
  Eigen::VectorXd out(tq.size());
  for (Eigen::Index i = 0; i < tq.size(); ++i) out(i) = interpolate(t, x, tq(i));
  return out;
}

}  // namespace

double slope(const Eigen::VectorXd& t, const Eigen::VectorXd& x) {
  if (t.size() != x.size() || t.size() < 2) throw std::invalid_argument("slope: sizes differ or fewer than 2 samples");
  const Eigen::VectorXd tc = t.array() - t.mean(), xc = x.array() - x.mean();
  const double d = tc.squaredNorm();
  if (!(d > 0)) throw std::invalid_argument("slope: constant time");
  return tc.dot(xc) / d;
}

namespace {

// One stance of a side by its events: samples first..last, from a heel strike (`on`; NaN for a
// stance before the side's first event, when that is a toe off) to the next event, `off` the toe off
// ending it (NaN when the next event is another heel strike or there is none).
struct Stance {
  Eigen::Index first = 0, last = 0;
  double on = std::nan(""), off = std::nan("");
};

// The stances of `side`: a sample is in stance when the side's last event at or before it is a heel
// strike, or, before its first event, when that is a toe off; one Stance per such run between events.
std::vector<Stance> stances(const Eigen::VectorXd& t, const std::vector<GaitEvent>& events, char side) {
  std::vector<GaitEvent> ev;
  for (const auto& e : events)
    if (e.side == side) ev.push_back(e);
  std::sort(ev.begin(), ev.end(), [](const GaitEvent& a, const GaitEvent& b) { return a.t < b.t; });
  std::vector<Stance> out;
  if (ev.empty()) return out;
  std::size_t k = 0, run_k = 0;  // k: first event after t(i); run_k: the k of the open run
  bool open = false;
  for (Eigen::Index i = 0; i < t.size(); ++i) {
    while (k < ev.size() && ev[k].t <= t(i)) ++k;
    const bool stance = k == 0 ? ev[0].kind == GaitEvent::kToeOff : ev[k - 1].kind == GaitEvent::kHeelStrike;
    if (stance && open && run_k == k) {
      out.back().last = i;
    } else if (stance) {
      Stance st;
      st.first = st.last = i;
      if (k > 0) st.on = ev[k - 1].t;
      if (k < ev.size() && ev[k].kind == GaitEvent::kToeOff) st.off = ev[k].t;
      out.push_back(st);
      run_k = k;
    }
    open = stance;
  }
  return out;
}

}  // namespace

Eigen::VectorXd synthesise_load(const Eigen::VectorXd& t, const std::vector<GaitEvent>& events, char side,
                                double amplitude) {
  const double ramp = 0.04;
  Eigen::VectorXd w = Eigen::VectorXd::Zero(t.size());  // 0 in swing
  for (const Stance& st : stances(t, events, side))
    for (Eigen::Index i = st.first; i <= st.last; ++i) {
      const double ti = t(i);
      if (std::isnan(st.on)) {  // before the first event, which is a toe off
        w(i) = std::clamp((st.off - ti) / ramp, 0.0, 1.0);
      } else {
        double wi = std::min(1.0, (ti - st.on) / ramp);
        if (!std::isnan(st.off)) wi = std::min(wi, (st.off - ti) / ramp);
        w(i) = std::clamp(wi, 0.0, 1.0);
      }
    }
  Eigen::VectorXd f(t.size());
  for (Eigen::Index i = 0; i < t.size(); ++i) {
    const double kk = static_cast<double>(i);
    f(i) = amplitude * w(i) + 1.5 * std::sin(0.7 * kk) + 0.5 * std::cos(2.3 * kk);
  }
  return f;
}

namespace {

// The inputs of `tr` (read and validated) for o.sound_side; `ev` the events (already canonical and
// sorted), `ev_source` where they came from ("" if none); `grf` a vertical GRF of both feet (none: no
// load measured).
ReplayInputs build_inputs(const io::Trial& tr, const ReplayTrialOptions& o, std::vector<io::Event> ev,
                          std::string ev_source, const GrfSource& grf,
                          const Eigen::VectorXd& progression, const std::string& progression_note) {
  if (o.sound_side != 'L' && o.sound_side != 'R') throw std::invalid_argument("sound side: expected L or R");
  // the options' physical ranges (the command line checks them too, as usage errors)
  if (!(o.synth_load_n > 0 && o.synth_load_n <= 1e4))
    throw std::invalid_argument("synthesised stance load: expected a number in (0, 10000] N, got " + std::to_string(o.synth_load_n));
  if (!std::isnan(o.reference_speed) && !(o.reference_speed > 0 && o.reference_speed <= 5))
    throw std::invalid_argument("reference speed: expected a number in (0, 5] m/s, got " + std::to_string(o.reference_speed));
  if (!(o.velocity_cutoff_hz >= 0 && o.velocity_cutoff_hz <= 1000))
    throw std::invalid_argument("velocity cutoff: expected a number in [0, 1000] Hz, got " + std::to_string(o.velocity_cutoff_hz));
  const char pros = o.sound_side == 'L' ? 'R' : 'L';
  const io::Side ss = to_side(o.sound_side), ps = to_side(pros);
  ReplayInputs in;
  in.source = tr.source;
  in.prosthetic_side = pros;
  in.t = tr.time;
  {
    const auto it = tr.metadata.find(pros == 'L' ? "leg_length_left_m" : "leg_length_right_m");
    if (it != tr.metadata.end() && std::isfinite(it->second) && it->second >= 0.2 && it->second <= 2)
      in.leg_length = it->second;
  }
  in.warnings = io::check_angle_units(tr);  // throws on a knee in the wrong unit

  // Event labels: the vocabulary's heel strikes and toe offs; nothing ignored without a warning.
  const std::size_t n_events = ev.size();
  const io::EventLabelReport er = io::apply_event_vocabulary(ev, o.event_vocabulary);
  if (!er.unknown.empty())
    in.warnings.push_back("events" + (ev_source.empty() ? std::string() : " of " + ev_source) + ": " + er.unknown_text() +
                          ": ignored (heel strikes and toe offs are " + o.event_vocabulary.origin +
                          " labels; give a vocabulary file with --event-labels)");
  if (er.dropped_no_side > 0)
    in.warnings.push_back("events" + (ev_source.empty() ? std::string() : " of " + ev_source) + ": " +
                          std::to_string(er.dropped_no_side) +
                          " heel strike / toe off events have no side (context or label prefix): ignored");
  if (er.side_from_label > 0)
    in.notes.push_back("events: the side of " + std::to_string(er.side_from_label) + " events from their label's prefix");

  // Angles and their derivatives.
  auto vel = [&](const Eigen::VectorXd& x) { return fit::angular_velocity(in.t, x, o.velocity_cutoff_hz); };
  in.sound_hip = tr.get(io::Joint::kHip, ss).values;
  in.sound_knee = tr.get(io::Joint::kKnee, ss).values;
  in.knee = tr.get(io::Joint::kKnee, ps).values;
  auto given_velocity = [&](io::Joint j, io::Side s, const Eigen::VectorXd& angle) {
    if (const io::Channel* c = tr.find(j, s, io::Quantity::kVelocity)) return Eigen::VectorXd(c->values);
    return vel(angle);
  };
  in.sound_hip_velocity = given_velocity(io::Joint::kHip, ss, in.sound_hip);
  in.sound_knee_velocity = given_velocity(io::Joint::kKnee, ss, in.sound_knee);
  in.knee_velocity = given_velocity(io::Joint::kKnee, ps, in.knee);
  in.sound_hip_accel = fit::derivative(in.t, in.sound_hip_velocity);
  in.sound_knee_accel = fit::derivative(in.t, in.sound_knee_velocity);
  const std::string vnote = o.velocity_cutoff_hz > 0
                                ? "velocities: zero-phase low-pass at " + std::to_string(o.velocity_cutoff_hz) +
                                      " Hz then central differences (offline; a device differentiates causally)"
                                : "velocities: central differences of the recorded angles (offline, non-causal; a "
                                  "device differentiates causally or has gyroscopes)";
  in.notes.push_back(vnote);

  // The MLCM "hip angle": what the parameter file expects (hip_angle_def), from the channels the
  // trial has; a stand-in is named in the notes.
  const io::Channel* th = tr.find(io::Joint::kThigh, ps);
  const io::Channel* hj = tr.find(io::Joint::kHip, ps);
  const io::Channel* tilt = tr.find(io::Joint::kPelvisTilt, io::Side::kNone);
  if (o.hip_angle_def == io::HipAngleDef::kThighInclination) {
    if (th) {
      in.thigh = th->values;
      in.notes.push_back("MLCM hip input: the trial's thigh inclination (" + th->source + ")");
    } else if (tilt) {
      in.thigh = fit::thigh_inclination(tr.get(io::Joint::kHip, ps).values, tilt->values);
      in.notes.push_back("MLCM hip input: thigh inclination = prosthetic-side hip joint angle + pelvis tilt "
                         "(motion capture; the paper uses a thigh IMU)");
    } else {
      in.thigh = tr.get(io::Joint::kHip, ps).values;
      in.notes.push_back("MLCM hip input: the hip JOINT angle stands in for the thigh inclination the parameters "
                         "expect (the trial has no pelvis tilt): they differ by the pelvis tilt (a few degrees)");
    }
  } else if (hj) {
    in.thigh = hj->values;
    in.notes.push_back("MLCM hip input: prosthetic-side hip joint angle");
  } else {
    in.thigh = tr.get(io::Joint::kThigh, ps).values;
    in.notes.push_back("MLCM hip input: the thigh inclination stands in for the hip joint angle the parameters "
                       "expect (the trial has no hip joint angle)");
  }

  // Load: GRF of the prosthetic side, else synthesised from its events.
  bool have_load = false;
  for (const std::string& w : grf.warnings) in.warnings.push_back(w);
  if (grf.present) {
    const io::Trial& g = grf.trial;
    const bool usable = std::any_of(ev.begin(), ev.end(), [](const io::Event& e) {
      return e.side != io::Side::kNone && (e.label == io::kFootStrike || e.label == io::kFootOff);
    });
    if (!usable) {
      fit::ContactParams cp;
      cp.on_n = 50;
      cp.off_n = 20;
      ev = fit::events_from_grf(g, cp);
      ev_source = grf.what + " (detected: hysteresis 50/20 N)";
    }
    const io::Channel& fz = g.get(io::Joint::kGrf, ps, io::Quantity::kForce);
    Eigen::VectorXd f = fz.values;
    const double rate = g.rate(), target = tr.rate();
    if (fit::is_uniform(g.time) && rate > 1.25 * target) f = fit::lowpass(f, rate, 0.4 * target);
    in.load = on_grid(g.time, f, in.t);
    if (in.load.maxCoeff() >= 50) {
      have_load = true;
      // A force plate sees the foot in the stances that land on it; the others (off the plates) get
      // the synthesised stance load, as a load cell would measure every stance.
      int measured = 0, synthesised = 0;
      const std::vector<GaitEvent> gev = to_gait_events(ev);
      const Eigen::VectorXd synth = synthesise_load(in.t, gev, pros, o.synth_load_n);
      for (const Stance& st : stances(in.t, gev, pros)) {
        const Eigen::Index n = st.last - st.first + 1;
        if (in.load.segment(st.first, n).maxCoeff() >= 50) {
          ++measured;
        } else {
          in.load.segment(st.first, n) = synth.segment(st.first, n);
          ++synthesised;
        }
      }
      in.notes.push_back("load: vertical GRF of the prosthetic side from " + grf.what + " in " + std::to_string(measured) +
                         " stance(s)" +
                         (synthesised > 0 ? "; SYNTHESISED from the events in the " + std::to_string(synthesised) +
                                                " stance(s) off the plates (" + std::to_string(static_cast<int>(o.synth_load_n)) +
                                                " N, 40 ms ramps)"
                                          : std::string()));
    } else {
      in.warnings.push_back("load: " + grf.what + " has no contact of the prosthetic foot (" +
                            std::string(pros == 'L' ? "left" : "right") + ", below 50 N throughout): the load is "
                            "synthesised from the events instead");
    }
  }
  in.events = to_gait_events(ev);
  if (!ev_source.empty()) in.notes.push_back("events: " + ev_source);
  else in.notes.push_back("events: none (no cycle metrics)");
  {
    int pros_events = 0;
    for (const auto& e : in.events) pros_events += e.side == pros ? 1 : 0;
    if (n_events > 0 && pros_events == 0)
      in.warnings.push_back("events: " + std::to_string(n_events) + " in " + (ev_source.empty() ? tr.source : ev_source) +
                            ", none a heel strike or toe off of the prosthetic side (" +
                            (pros == 'L' ? "left" : "right") + "): no cycle metrics, and MLCM / FSM get no heel strikes");
  }
  if (!have_load) {
    in.load = synthesise_load(in.t, in.events, pros, o.synth_load_n);
    bool any = false;
    for (const auto& e : in.events) any = any || e.side == pros;
    in.notes.push_back(any ? "load: SYNTHESISED from the prosthetic side's heel strikes and toe offs (" +
                                 std::to_string(static_cast<int>(o.synth_load_n)) +
                                 " N in stance, 40 ms ramps, 2 N ripple): the trial has no load signal"
                           : "load: none (no events of the prosthetic side): no heel strikes for MLCM / FSM");
  }

  // Progression and reference speed; data without forward progression (a treadmill, a fixed pelvis)
  // has no stride length and no speed of its own.
  if (progression.size() == in.t.size()) {
    const double v = in.t.size() >= 2 ? std::abs(slope(in.t, progression)) : 0.0;
    if (v >= o.min_progression_speed) {
      in.progression = progression;
      in.notes.push_back("progression: " + progression_note);
    } else {
      char b[200];
      std::snprintf(b, sizeof b, "%.3f m over %.2f s (%.3f m/s)", progression.maxCoeff() - progression.minCoeff(),
                    in.t(in.t.size() - 1) - in.t(0), v);
      in.warnings.push_back("progression: " + progression_note + " moves " + b +
                            ": the data has no forward progression (a treadmill or a fixed pelvis), so no stride "
                            "length and no speed error" +
                            (std::isfinite(o.reference_speed) ? "" : " (give --reference-speed for a treadmill's speed)"));
    }
  }
  if (std::isfinite(o.reference_speed)) {
    in.reference_speed = o.reference_speed;
    in.notes.push_back("reference speed: given, " + std::to_string(o.reference_speed) + " m/s");
  } else if (in.progression.size() >= 2) {
    in.reference_speed = std::abs(slope(in.t, in.progression));
    in.notes.push_back("reference speed: least-squares slope of the progression (" + progression_note + ") over the trial");
  }
  in.validate();
  return in;
}

}  // namespace

GrfSource grf_from_c3d_plates(const io::C3dFile& f, const ReplayTrialOptions& o) {
  GrfSource g;
  const std::vector<io::C3dForcePlate> plates = io::c3d_force_plates(f);
  if (plates.empty() || f.analog.rows() < 2) return g;
  const Eigen::VectorXd t = io::c3d_analog_time(f);
  std::vector<Eigen::VectorXd> fz;
  for (const auto& p : plates) fz.push_back(fit::compressive(io::c3d_plate_forces(f, p).col(2)));
  std::vector<io::Event> ev = f.events;
  io::apply_event_vocabulary(ev, o.event_vocabulary);
  fit::ContactParams cp;
  cp.on_n = 50;
  cp.off_n = 20;
  const std::vector<fit::PlateContact> contacts = fit::assign_plate_contacts(t, fz, ev, cp);
  int unassigned = 0, assigned = 0;
  for (const auto& c : contacts) (c.side == io::Side::kNone ? unassigned : assigned)++;
  if (contacts.empty()) {
    g.warnings.push_back(f.path + ": " + std::to_string(plates.size()) +
                         " force plate(s), no foot contact on them (50/20 N): the load is synthesised from the events");
    return g;
  }
  if (assigned == 0) {
    g.warnings.push_back(f.path + ": " + std::to_string(contacts.size()) +
                         " foot contact(s) on the force plates, none matched to a heel strike of the file's events "
                         "(within 0.15 s): the load is synthesised from the events");
    return g;
  }
  if (unassigned > 0)
    g.warnings.push_back(f.path + ": " + std::to_string(unassigned) + " of " + std::to_string(contacts.size()) +
                         " force-plate contacts match no heel strike of the file's events: their force is not used");
  g.trial.source = f.path + " (FORCE_PLATFORM)";
  g.trial.time = t;
  for (io::Side s : {io::Side::kLeft, io::Side::kRight}) {
    io::Channel c;
    c.joint = io::Joint::kGrf;
    c.side = s;
    c.quantity = io::Quantity::kForce;
    c.source = "force plates";
    c.values = fit::side_load_from_plates(t, fz, contacts, s);
    g.trial.channels.push_back(std::move(c));
  }
  io::validate(g.trial);
  g.present = true;
  std::string types;
  for (const auto& p : plates) types += (types.empty() ? "" : ", ") + std::to_string(p.type);
  g.what = f.path + "'s " + std::to_string(plates.size()) + " force plate(s) (type " + types + "; " +
           std::to_string(assigned) + " contacts given to a foot by the file's heel strikes)";
  return g;
}

ReplayInputs replay_inputs_from_trial(const io::Trial& tr, const ReplayTrialOptions& o, const Eigen::VectorXd& progression) {
  io::validate(tr);
  std::vector<io::Event> ev = tr.events;
  io::sort_events(ev);
  return build_inputs(tr, o, ev, ev.empty() ? "" : tr.source, GrfSource{}, progression, "given with the trial");
}

ReplayInputs replay_inputs_from_markers(const fit::SagittalKinematics& k, const ReplayTrialOptions& o) {
  return replay_inputs_from_markers(k, o, GrfSource{});
}

ReplayInputs replay_inputs_from_markers(const fit::SagittalKinematics& k, const ReplayTrialOptions& o, const GrfSource& grf) {
  ReplayInputs in = build_inputs(k.trial, o, k.trial.events, k.trial.events.empty() ? "" : k.trial.source, grf,
                                 k.progression_m, "pelvis centre from the ASIS/PSIS markers");
  in.notes.insert(in.notes.begin(), "angles: computed from the leg and pelvis markers (thigh FTC-FLE, shank FLE-FAL "
                                    "lines; marker-line angles, a few degrees from a model's joint angles)");
  const std::vector<std::string> reading = io::marker_reading_notes(k, "markers");  // frames trimmed, gaps filled
  in.notes.insert(in.notes.begin() + 1, reading.begin(), reading.end());
  return in;
}

ReplayInputs replay_inputs_from_c3d_markers(const io::C3dFile& f, const fit::SagittalKinematics& k,
                                            const ReplayTrialOptions& o) {
  return replay_inputs_from_markers(k, o, o.use_force_plates ? grf_from_c3d_plates(f, o) : GrfSource{});
}

ReplayInputs load_replay_trial(const ReplayTrialOptions& o) {
  if (o.sound_side != 'L' && o.sound_side != 'R') throw std::invalid_argument("sound side: expected L or R");
  const std::string ext = lower_ext(o.trial);

  io::Trial tr;
  Eigen::VectorXd pelvis_tx;
  std::string auto_events, auto_grf, auto_grf_map;
  GrfSource plates;
  const fs::path tp(o.trial);
  const std::string stem = tp.stem().string(), dir = tp.parent_path().string();
  auto beside = [&](const std::string& name) { return (fs::path(dir) / name).string(); };
  if (ext == ".csv") {
    tr = io::read_csv(o.trial, o.map.empty() ? default_csv_map() : io::resolve_column_map(o.map));
    if (ends_with(stem, "_angles")) auto_events = beside(stem.substr(0, stem.size() - 7) + "_events.csv");
  } else if (ext == ".mot" || ext == ".sto") {
    const io::StorageFile f = io::read_storage(o.trial);
    tr = io::storage_to_trial(f, o.map.empty() ? io::opensim_ik_map(+1) : io::resolve_column_map(o.map));
    for (std::size_t c = 0; c < f.table.names.size(); ++c)
      if (f.table.names[c] == "pelvis_tx") pelvis_tx = f.table.data.col(static_cast<Eigen::Index>(c));
    if (ends_with(stem, "_ik")) {
      const std::string id = stem.substr(0, stem.size() - 3);
      auto_events = beside(id + ".c3d");
      auto_grf = beside(id + "_grf.mot");
      auto_grf_map = beside(id + "_grf_map.json");
    }
  } else if (ext == ".c3d") {
    const io::C3dFile f = io::read_c3d(o.trial);
    if (o.grf.empty() && o.use_force_plates) plates = grf_from_c3d_plates(f, o);
    const std::string suffix = io::plugin_gait_suffix(f);
    const bool has_angle_points = f.point_index("LHipAngles" + suffix) >= 0 || f.point_index("RHipAngles" + suffix) >= 0;
    const bool markers = o.c3d_angles == C3dAngles::kMarkers ||
                         (o.c3d_angles == C3dAngles::kAuto && o.map.empty() && !has_angle_points);
    if (markers) {
      if (!o.map.empty()) throw std::invalid_argument(o.trial + ": a column map and marker angles exclude each other");
      if (!o.events.empty() || !o.grf.empty())
        throw std::invalid_argument(o.trial + ": marker angles use the C3D's own events; --events / --grf do not apply");
      ReplayInputs mk = replay_inputs_from_c3d_markers(f, io::sagittal_from_markers(f, o.markers), o);
      mk.files = {{"trial", o.trial}};
      return mk;
    }
    if (!o.map.empty()) {
      tr = io::c3d_to_trial(f, io::resolve_column_map(o.map));
    } else {
      const bool pelvis = f.point_index("LPelvisAngles" + suffix) >= 0 || f.point_index("LPelvisAngles") >= 0;
      io::ColumnMap m = io::plugin_gait_map(suffix, false);
      if (pelvis) {
        const std::string pl = f.point_index("LPelvisAngles" + suffix) >= 0 ? "LPelvisAngles" + suffix : "LPelvisAngles";
        m.add(pl + ".X", io::Joint::kPelvisTilt, io::Side::kNone, io::Quantity::kAngle, io::Unit::kAuto, -1);
      }
      tr = io::c3d_to_trial(f, m);
    }
  } else {
    throw io::DataError(o.trial + ": unknown trial format '" + ext + "' (expected .csv, .mot, .sto or .c3d)");
  }
  io::validate(tr);

  // Events.
  std::vector<io::Event> ev = tr.events;
  std::string ev_source = ev.empty() ? "" : o.trial;
  if (!o.events.empty()) {
    ev = events_from_file(o.events);
    ev_source = o.events;
  } else if (ev.empty() && !auto_events.empty() && fs::exists(auto_events)) {
    ev = events_from_file(auto_events);
    ev_source = auto_events;
  }
  const std::string grf = !o.grf.empty() ? o.grf : (fs::exists(auto_grf) ? auto_grf : "");
  const std::string gmap = !o.grf_map.empty() ? o.grf_map : auto_grf_map;
  GrfSource g = std::move(plates);
  if (!grf.empty()) {
    if (gmap.empty() || !fs::exists(gmap))
      throw io::DataError(grf + ": a GRF file needs a column map naming its left and right vertical force (--grf-map)");
    g.trial = io::read_opensim(grf, io::load_column_map(gmap));
    io::validate(g.trial);
    g.present = true;
    g.what = grf;
    g.warnings.clear();
  }
  ReplayInputs in = build_inputs(tr, o, ev, ev_source, g, pelvis_tx, "pelvis_tx of the IK file");
  in.source = o.trial;
  in.files.emplace_back("trial", o.trial);
  if (!o.map.empty() && o.map.rfind("builtin:", 0) != 0) in.files.emplace_back("map", o.map);
  if (!o.events.empty()) in.files.emplace_back("events", o.events);
  else if (ev_source == auto_events && !auto_events.empty()) in.files.emplace_back("events", auto_events);
  if (!grf.empty()) {
    in.files.emplace_back("grf", grf);
    in.files.emplace_back("grf_map", gmap);
  }
  return in;
}

}  // namespace tandem::eval
