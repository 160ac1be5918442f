// Event label vocabularies: the common labels of other labs and data sets are heel strikes and toe
// offs, a side prefix gives the side, unknown labels are counted (never dropped silently), and a
// lab's own labels come from a vocabulary file.
#include <gtest/gtest.h>

#include "io/temp_files.hpp"
#include "tandem/io/csv_reader.hpp"
#include "tandem/io/trial.hpp"

namespace tandem::io {
namespace {

using test::expect_error;

Event ev(double t, Side s, const std::string& l) { return Event{t, s, l}; }

TEST(EventVocabulary, CommonLabelsOfOtherLabsBecomeFootStrikeAndFootOff) {
  std::vector<Event> e = {ev(0.1, Side::kLeft, "mFS"),          ev(0.2, Side::kLeft, "eFO"),
                          ev(0.3, Side::kRight, "Foot Strike2"), ev(0.4, Side::kRight, "foot_off"),
                          ev(0.5, Side::kLeft, "HS"),            ev(0.6, Side::kLeft, "Toe-Off"),
                          ev(0.7, Side::kRight, "IC"),           ev(0.8, Side::kRight, "Initial Contact"),
                          ev(0.9, Side::kLeft, "Foot Strike"),   ev(1.0, Side::kLeft, "FO")};
  const EventLabelReport r = apply_event_vocabulary(e, EventVocabulary::builtin());
  const char* want[] = {kFootStrike, kFootOff, kFootStrike, kFootOff, kFootStrike,
                        kFootOff,    kFootStrike, kFootStrike, kFootStrike, kFootOff};
  for (std::size_t i = 0; i < e.size(); ++i) EXPECT_EQ(e[i].label, want[i]) << i;
  EXPECT_EQ(r.renamed, 9);  // "Foot Strike" was canonical already
  EXPECT_TRUE(r.unknown.empty());
  EXPECT_EQ(r.unknown_text(), "");
}

TEST(EventVocabulary, ASidePrefixGivesTheSideOfAnEventWithoutOne) {
  std::vector<Event> e = {ev(0.1, Side::kNone, "LHS"),   ev(0.2, Side::kNone, "RTO"),
                          ev(0.3, Side::kNone, "Left Foot Strike"), ev(0.4, Side::kNone, "R_FO"),
                          ev(0.5, Side::kLeft, "RHS"),   // contradicts its context: not used
                          ev(0.6, Side::kNone, "HS")};   // no side at all
  const EventLabelReport r = apply_event_vocabulary(e, EventVocabulary::builtin());
  EXPECT_EQ(e[0].label, kFootStrike);
  EXPECT_EQ(e[0].side, Side::kLeft);
  EXPECT_EQ(e[1].label, kFootOff);
  EXPECT_EQ(e[1].side, Side::kRight);
  EXPECT_EQ(e[2].side, Side::kLeft);
  EXPECT_EQ(e[3].side, Side::kRight);
  EXPECT_EQ(e[4].label, "RHS");
  EXPECT_EQ(r.side_from_label, 4);
  EXPECT_EQ(r.unknown.at("RHS"), 1);
  EXPECT_EQ(r.dropped_no_side, 1);
}

TEST(EventVocabulary, UnknownLabelsAreKeptAndCountedByName) {
  std::vector<Event> e = {ev(0.1, Side::kLeft, "Event"), ev(0.2, Side::kLeft, "Event"),
                          ev(0.3, Side::kNone, "Start"), ev(0.4, Side::kRight, "Foot Strike")};
  const EventLabelReport r = apply_event_vocabulary(e, EventVocabulary::builtin());
  EXPECT_EQ(e[0].label, "Event");
  EXPECT_EQ(r.unknown.at("Event"), 2);
  EXPECT_EQ(r.unknown.at("Start"), 1);
  EXPECT_EQ(r.unknown_text(), "3 event(s) with labels not in the event vocabulary: 'Event' x2, 'Start' x1");
  // canonical_event_labels applies the same built-in vocabulary
  std::vector<Event> c = {ev(0.1, Side::kLeft, "mFS")};
  EXPECT_EQ(canonical_event_labels(c), 1);
  EXPECT_EQ(c[0].label, kFootStrike);
}

TEST(EventVocabulary, ALabsOwnLabelsComeFromAFile) {
  test::TempDir d;
  const EventVocabulary v =
      load_event_vocabulary(d.write("v.json", R"({"foot_strike": ["Contact", "PIED POSE"], "foot_off": ["Lift"]})"));
  std::vector<Event> e = {ev(0.1, Side::kLeft, "contact"), ev(0.2, Side::kLeft, "Lift"),
                          ev(0.3, Side::kNone, "RPied Pose"), ev(0.4, Side::kLeft, "mFS")};
  const EventLabelReport r = apply_event_vocabulary(e, v);
  EXPECT_EQ(e[0].label, kFootStrike);
  EXPECT_EQ(e[1].label, kFootOff);
  EXPECT_EQ(e[2].label, kFootStrike);
  EXPECT_EQ(e[2].side, Side::kRight);
  EXPECT_EQ(e[3].label, kFootStrike);  // the built-in labels stay
  EXPECT_TRUE(r.unknown.empty());
  // a built-in toe-off label listed as a strike, an unknown key, an empty label: errors naming the field
  expect_error<ParamError>([&] { (void)load_event_vocabulary(d.write("a.json", R"({"foot_strike": ["TO"]})")); },
                           {"a.json", "foot_strike[0]", "\"TO\" means Foot Off already"});
  expect_error<ParamError>([&] { (void)load_event_vocabulary(d.write("b.json", R"({"heel_strike": ["x"]})")); },
                           {"b.json", "heel_strike", "unknown key"});
  expect_error<ParamError>([&] { (void)load_event_vocabulary(d.write("c.json", R"({"foot_off": ["  "]})")); },
                           {"c.json", "foot_off[0]"});
}

}  // namespace
}  // namespace tandem::io
