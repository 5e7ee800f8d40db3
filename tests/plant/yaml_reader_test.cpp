// The strict YAML reader's two modes: the first complaint thrown, or every
// complaint of a document collected and reported in file order, with the
// nearest known key for a misspelling (and no "missing" complaint for a key
// an unknown one was taken for).

#include "plant/yaml_reader.hpp"

#include <gtest/gtest.h>

#include <string>
#include <vector>

namespace nmpc {
namespace {

std::vector<std::string> Lines(const InputError& e) {
  std::vector<std::string> out;
  for (const Diagnostic& d : e.diagnostics()) out.push_back(FormatLocation(d.where) + ": " + d.what);
  return out;
}

// Reads `text` as a section with a required number `mass_kg`, an optional
// `length_m` in (0, 10], a flag `enabled` and a mapping `rail` with
// `end_stop_m`; returns the complaints (none: empty).
std::vector<std::string> Read(const std::string& text, bool collect) {
  Diagnostics diagnostics;
  try {
    MapReader top(LoadYamlString(text, "t.yaml"), "t.yaml", "", nullptr, collect ? &diagnostics : nullptr);
    top.Number("mass_kg", Range::Positive());
    top.Number("length_m", 1.0, Range{0.0, 10.0, true, false});
    top.Flag("enabled", true);
    if (top.Has("rail")) {
      MapReader rail = top.Child("rail");
      rail.Number("end_stop_m", 0.5, Range::Positive());
      rail.Finish();
    }
    top.Finish();
    diagnostics.ThrowIfAny();
  } catch (const InputError& e) {
    return Lines(e);
  }
  return {};
}

TEST(NearestName, FindsOneEditMisspellingsAndSwapsButNotStrangers) {
  const std::vector<std::string> keys = {"controller", "plant", "duration_s", "q", "r"};
  EXPECT_EQ(NearestName("controler", keys), "controller");    // a deletion
  EXPECT_EQ(NearestName("contrloler", keys), "controller");   // a swap and a deletion: 2 of 3 allowed
  EXPECT_EQ(NearestName("plnat", keys), "plant");             // a swap counts once
  EXPECT_EQ(NearestName("Duration_S", keys), "duration_s");   // case alone
  EXPECT_EQ(NearestName("x", keys), "q");                     // one edit is always allowed
  EXPECT_EQ(NearestName("horizon", keys), "");
  EXPECT_EQ(NearestName("pla", keys), "");                    // 2 edits for a 3-letter name: too many
  EXPECT_EQ(NearestName("plant", keys), "");                  // itself is no suggestion
}

TEST(MapReader, ThrowingModeStopsAtTheFirstComplaint) {
  const std::vector<std::string> got = Read("mass_kg: -1\nlength_m: 20\n", false);
  ASSERT_EQ(got.size(), 1u);
  EXPECT_EQ(got[0], "t.yaml:1:10: 'mass_kg' = -1 is out of range (0, inf]");
}

TEST(MapReader, CollectingModeReportsEveryComplaintInFileOrder) {
  const std::vector<std::string> got =
      Read("enabled: maybe\nrail:\n  end_stp_m: 1\nmass_kg: -1\nlenght_m: 3\nlength_m: .nan\nmass_kg: 2\n", true);
  const std::vector<std::string> want = {
      "t.yaml:1:10: 'enabled' must be true or false",
      "t.yaml:3:3: unknown key 'rail.end_stp_m'; did you mean 'rail.end_stop_m'?",
      "t.yaml:4:10: 'mass_kg' = -1 is out of range (0, inf]",
      "t.yaml:5:1: unknown key 'lenght_m'; did you mean 'length_m'?",
      "t.yaml:6:11: 'length_m' must be finite, got '.nan'",
      "t.yaml:7:1: duplicate key 'mass_kg' (first given at line 4)",
  };
  EXPECT_EQ(got, want);
}

TEST(MapReader, AMisspeltRequiredKeyIsReportedOnceAsTheMisspelling) {
  EXPECT_EQ(Read("mas_kg: 1\n", true),
            std::vector<std::string>{"t.yaml:1:1: unknown key 'mas_kg'; did you mean 'mass_kg'?"});
  // Without a near key, the missing one is reported at the mapping.
  EXPECT_EQ(Read("weight: 1\n", true), (std::vector<std::string>{"t.yaml:1:1: unknown key 'weight'",
                                                                  "t.yaml:1:1: missing required key 'mass_kg'"}));
  // Throwing, the missing key comes first: it is found first.
  EXPECT_EQ(Read("mas_kg: 1\n", false), std::vector<std::string>{"t.yaml:1:1: missing required key 'mass_kg'"});
}

TEST(MapReader, ASectionThatIsNoMappingIsOneComplaintNotOneAKey) {
  EXPECT_EQ(Read("mass_kg: 1\nrail: [1, 2]\n", true),
            std::vector<std::string>{"t.yaml:2:7: 'rail' must be a mapping of keys to values"});
}

TEST(Diagnostics, EachOnceFilesInTheOrderOfTheirFirstComplaintEachByLine) {
  Diagnostics d;
  d.Add({"b.yaml", 5, 1}, "b5");
  d.Add({"a.yaml", 9, 2}, "a9");
  d.Add({"b.yaml", 2, 7}, "b2");
  d.Add({"a.yaml", 9, 1}, "a9 col 1");
  d.Add({"b.yaml", 2, 7}, "b2 again");
  d.Add({"b.yaml", 5, 1}, "b5");  // the same again: reported once
  try {
    d.ThrowIfAny();
    FAIL() << "no throw";
  } catch (const InputError& e) {
    EXPECT_EQ(Lines(e), (std::vector<std::string>{"b.yaml:2:7: b2", "b.yaml:2:7: b2 again", "b.yaml:5:1: b5",
                                                  "a.yaml:9:1: a9 col 1", "a.yaml:9:2: a9"}));
    EXPECT_EQ(std::string(e.what()), "b.yaml:2:7: b2\nb.yaml:2:7: b2 again\nb.yaml:5:1: b5\na.yaml:9:1: a9 col 1\n"
                                     "a.yaml:9:2: a9");
  }
  Diagnostics none;
  EXPECT_NO_THROW(none.ThrowIfAny());
}

}  // namespace
}  // namespace nmpc
