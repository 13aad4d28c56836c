// Holes found by trying the loader from outside, each tested as a class:
//   - the same key twice in a mapping, at any depth, block or flow style:
//     every key of every shipped scenario is duplicated in turn and must be
//     reported at the later occurrence, with the line of the first;
//   - bytes that are not printable text, quoted in a message, are escaped;
//   - singular starts (coinciding robots, a robot on an obstacle's boundary
//     or inside it, zero-size obstacles) are rejected with the distance.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <regex>
#include <sstream>
#include <vector>

#include "formation_io/printable.hpp"
#include "formation_io/scenario_file.hpp"
#include "scenario_text.hpp"
#include "test_support.hpp"

namespace formation::io {
namespace {

using namespace scenario_text;

std::vector<std::string> FileLines(const std::string& text) {
  std::vector<std::string> lines;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) lines.push_back(line);
  return lines;
}

std::string Join(const std::vector<std::string>& lines) {
  std::string out;
  for (const std::string& l : lines) out += l + "\n";
  return out;
}

using test::ReadFile;

// ------------------------------------------------------------ duplicate keys

TEST(ScenarioDuplicateKeys, TopLevelKeyTwiceNamesBothLines) {
  const std::string e = ErrorOf(Edit("duration_s: 2.0\n", "duration_s: 2.0\nduration_s: 9.0\n"));
  EXPECT_EQ(e, "bad.yaml:3:1: duration_s: duplicate key, first at line 2");
}

TEST(ScenarioDuplicateKeys, NestedKeysNameTheirPath) {
  EXPECT_EQ(ErrorOf(Edit("{alpha_m: 1.0}", "{alpha_m: 1.0, alpha_m: 3.0}")),
            "bad.yaml:3:27: formation.alpha_m: duplicate key, first at line 3");
  EXPECT_EQ(ErrorOf(Edit("{id: 2, position_m: [1, 2]}", "{id: 2, position_m: [1, 2], id: 3}")),
            "bad.yaml:10:33: robots[1].id: duplicate key, first at line 10");
  EXPECT_EQ(ErrorOf(Edit("  position_m: [0, 0]\n",
                         "  position_m: [0, 0]\n  law: {kind: none, kind: constant}\n")),
            "bad.yaml:6:21: centre.law.kind: duplicate key, first at line 6");
}

TEST(ScenarioDuplicateKeys, QuotedAndPlainSpellingsAreTheSameKey) {
  EXPECT_EQ(ErrorOf(Edit("duration_s: 2.0\n", "duration_s: 2.0\n\"duration_s\": 9.0\n")),
            "bad.yaml:3:1: duration_s: duplicate key, first at line 2");
}

TEST(ScenarioDuplicateKeys, SameKeyInDifferentMappingsIsFine) {
  // id and position_m occur in both robots, centre_m/position_m in several
  // mappings: not duplicates.
  EXPECT_NO_THROW(ParseScenario(kValid, "ok.yaml"));
}

TEST(ScenarioDuplicateKeys, SecondDocumentIsRejected) {
  const std::string e = ErrorOf(std::string(kValid) + "---\nduration_s: 5.0\n");
  EXPECT_NE(e.find("bad.yaml:11:"), std::string::npos) << e;
  EXPECT_NE(e.find("second YAML document"), std::string::npos) << e;
}

/// Every key of every shipped scenario, duplicated in turn: a block key by a
/// copy on the line before (or, for the first key of a list item, after),
/// a flow key by a copy just before it in the same {...}.
TEST(ScenarioDuplicateKeys, EveryKeyOfEveryShippedScenario) {
  const std::regex block(R"(^(\s*)(- )?([A-Za-z_][A-Za-z0-9_]*):(\s.*)?$)");
  const std::regex flow(R"([{,]\s*([A-Za-z_][A-Za-z0-9_]*):)");
  int cases = 0;
  for (const auto& entry : std::filesystem::directory_iterator(test::SourcePath("scenarios"))) {
    if (entry.path().extension() != ".yaml") continue;
    const std::vector<std::string> lines = FileLines(ReadFile(entry.path()));
    int block_scalar_indent = -1;  // inside a folded/literal scalar deeper than this
    for (size_t i = 0; i < lines.size(); ++i) {
      const std::string& line = lines[i];
      const int indent = static_cast<int>(line.find_first_not_of(' '));
      if (block_scalar_indent >= 0 && (indent < 0 || indent > block_scalar_indent)) continue;
      block_scalar_indent = -1;
      std::smatch m;
      const int L = static_cast<int>(i) + 1;  // line of the original, from 1
      auto expect = [&](std::vector<std::string> edited, int error_line, const std::string& key) {
        const std::string e = ErrorOf(Join(edited));
        SCOPED_TRACE(entry.path().filename().string() + ":" + std::to_string(L) + " " + key);
        EXPECT_EQ(e.rfind("bad.yaml:" + std::to_string(error_line) + ":", 0), 0u) << e;
        const std::string tail = key + ": duplicate key, first at line " + std::to_string(L);
        ASSERT_GE(e.size(), tail.size()) << e;
        EXPECT_EQ(e.substr(e.size() - tail.size()), tail) << e;
        ++cases;
      };
      if (std::regex_match(line, m, block)) {
        const std::string spaces = m[1].str() + (m[2].matched ? "  " : "");
        const std::string key = m[3].str();
        std::string value = m[4].matched ? m[4].str() : "";
        value = value.substr(0, value.find(" #"));
        value.erase(0, value.find_first_not_of(' '));
        if (!value.empty() && (value[0] == '>' || value[0] == '|'))
          block_scalar_indent = static_cast<int>(spaces.size());
        std::vector<std::string> edited = lines;
        if (!m[2].matched) {
          edited.insert(edited.begin() + static_cast<long>(i), spaces + key + ": 0");
          // The copy is line L now, the original L + 1.
          expect(edited, L + 1, key);
        } else if (!value.empty() && value[0] != '>' && value[0] != '|') {
          edited.insert(edited.begin() + static_cast<long>(i) + 1,
                        spaces + line.substr(spaces.size()));
          expect(edited, L + 1, key);
        }
      }
      // Flow keys: "KEY: 0, " inserted before each, on the same line.
      for (auto it = std::sregex_iterator(line.begin(), line.end(), flow);
           it != std::sregex_iterator(); ++it) {
        const std::string key = (*it)[1].str();
        const size_t at = static_cast<size_t>(it->position(1));
        std::vector<std::string> edited = lines;
        edited[i] = line.substr(0, at) + key + ": 0, " + line.substr(at);
        expect(edited, L, key);
      }
    }
  }
  std::cout << "duplicated " << cases << " keys\n";
  EXPECT_GE(cases, 100);  // 12 scenarios, most of them with a dozen keys or more
}

// ------------------------------------------------------- printable messages

TEST(Printable, EscapesControlsAndInvalidUtf8KeepsText) {
  EXPECT_EQ(Printable("plain text, ümlaut, α = 1"), "plain text, ümlaut, α = 1");
  EXPECT_EQ(Printable("\x1b[31mred\x1b[0m"), "\\x1b[31mred\\x1b[0m");
  EXPECT_EQ(Printable(std::string("a\0b", 3)), "a\\x00b");
  EXPECT_EQ(Printable("line\nnext\ttab\r\x7f"), "line\\nnext\\ttab\\r\\x7f");
  EXPECT_EQ(Printable("\xff\xfe"), "\\xff\\xfe");           // never in UTF-8
  EXPECT_EQ(Printable("\xc3"), "\\xc3");                    // truncated sequence
  EXPECT_EQ(Printable("\xc0\xaf"), "\\xc0\\xaf");           // overlong '/'
  EXPECT_EQ(Printable("\xed\xa0\x80"), "\\xed\\xa0\\x80");  // a surrogate
  EXPECT_EQ(Printable("\xc2\x9b"
                      "2J"),
            "\\u{009b}2J");  // C1 CSI
  EXPECT_EQ(Printable("\xe2\x80\xae"
                      "txt"),
            "\\u{202e}txt");  // right-to-left override
  const std::string once = Printable("\x1b\\x1b\xff");
  EXPECT_EQ(Printable(once), once);
}

TEST(Printable, ScenarioMessagesQuoteInputEscaped) {
  // A value, a key, a choice, a YAML syntax error and the file name: none
  // of them reaches the message raw.
  const std::vector<std::string> bad = {
      Edit("duration_s: 2.0", "duration_s: \"\x1b]0;pwned\x07\""),
      Edit("duration_s: 2.0", "dur\x1b[2Jation_s: 2.0"),
      Edit("formation: {alpha_m: 1.0}", "formation: {alpha_m: 1.0}\nkind: \"\xff\x1b[31m\""),
      std::string("\x1b[31m: [\xff\xfe\x00", 8),
      Edit("duration_s: 2.0",
           "duration_s: 2.0\ndura\x9b"
           "tion_s: 1"),
  };
  for (const std::string& text : bad) {
    std::string e;
    try {
      ParseScenario(text, "name\x1b[1m.yaml");
    } catch (const ScenarioError& error) {
      e = error.what();
    }
    SCOPED_TRACE(Printable(text));
    ASSERT_FALSE(e.empty());
    for (unsigned char c : e) {
      EXPECT_TRUE(c >= 0x20 && c != 0x7f) << "raw byte " << int(c) << " in: " << Printable(e);
    }
    EXPECT_EQ(Printable(e), e) << "not printable text: " << Printable(e);
    EXPECT_EQ(e.rfind("name\\x1b[1m.yaml", 0), 0u) << e;
  }
}

TEST(Printable, BinaryFileIsRejectedWithoutRawBytes) {
  const std::filesystem::path p =
      std::filesystem::temp_directory_path() / "formation_binary_scenario.yaml";
  {
    std::ofstream out(p, std::ios::binary);
    for (int i = 0; i < 512; ++i) out.put(static_cast<char>((i * 37 + 11) & 0xff));
  }
  std::string e;
  try {
    LoadScenario(p.string());
  } catch (const ScenarioError& error) {
    e = error.what();
  }
  std::filesystem::remove(p);
  ASSERT_FALSE(e.empty());
  EXPECT_EQ(Printable(e), e) << e;
}

// ----------------------------------------------------------- singular starts

TEST(ScenarioSingularStarts, CoincidingRobotsAreRejectedWithTheDistance) {
  const std::string e = ErrorOf(Edit("[1, 2]}", "[0, 2]}"));
  EXPECT_EQ(e.rfind("bad.yaml:10:25: robots[1].position_m: robot 2 starts 0 m from robot 1", 0), 0u)
      << e;
  EXPECT_NE(e.find("at least 0.02 m apart"), std::string::npos) << e;
}

TEST(ScenarioSingularStarts, SeparationBoundaryIsTheDocumentedMinimum) {
  // Just below the minimum: rejected, with the distance; at it: accepted.
  const std::string below = ErrorOf(Edit("[1, 2]}", "[0.019, 2]}"));
  EXPECT_NE(below.find("robot 2 starts 0.019 m from robot 1"), std::string::npos) << below;
  EXPECT_NO_THROW(ParseScenario(Edit("[1, 2]}", "[0.02, 2]}"), "ok.yaml"));
  // Any pair, not just neighbours in the file, in any direction.
  const std::string far =
      ErrorOf(Edit("  - {id: 2, position_m: [1, 2]}\n",
                   "  - {id: 2, position_m: [1, 2]}\n  - {id: 7, position_m: [0.01, 2.01]}\n"));
  EXPECT_NE(far.find("robots[2].position_m: robot 7 starts 0.0141421 m from robot 1"),
            std::string::npos)
      << far;
}

TEST(ScenarioSingularStarts, RobotOnOrNearAnObstacleBoundaryIsRejected) {
  // Circle of radius 1 at (5, 5): the boundary passes through (4, 5).
  const std::string on = ErrorOf(Edit("[0, 2]}", "[4, 5]}"));
  EXPECT_NE(on.find("robots[0].position_m: robot 1 starts 0 m from the boundary of obstacle 1"),
            std::string::npos)
      << on;
  EXPECT_NE(on.find("avoidance.min_distance_m = 0.02 m"), std::string::npos) << on;
  EXPECT_NE(ErrorOf(Edit("[0, 2]}", "[3.99, 5]}")).find("starts 0.01 m from the boundary"),
            std::string::npos);
  EXPECT_NO_THROW(ParseScenario(Edit("[0, 2]}", "[3.97, 5]}"), "ok.yaml"));
  // The minimum is avoidance.min_distance_m, whatever it is set to.
  EXPECT_NE(ErrorOf(Edit("[0, 2]}", "[3.97, 5]}") + "avoidance: {min_distance_m: 0.5}\n")
                .find("starts 0.03 m from the boundary of obstacle 1 (at least "
                      "avoidance.min_distance_m = 0.5 m"),
            std::string::npos);
  // A rectangle: on a face and at a corner.
  const std::string rect =
      "  - {id: 2, shape: rectangle, centre_m: [-5, 0], half_extent_m: [1, 1], influence_m: 1}\n";
  const std::string with_rect = Edit("influence_m: 1.0}\n", "influence_m: 1.0}\n" + rect);
  std::string s = with_rect;
  s.replace(s.find("[0, 2]}"), 7, "[-4, 0]}");
  EXPECT_NE(ErrorOf(s).find("starts 0 m from the boundary of obstacle 2"), std::string::npos);
  s = with_rect;
  s.replace(s.find("[0, 2]}"), 7, "[-3.99, 1.0]}");
  EXPECT_NE(ErrorOf(s).find("starts 0.01 m from the boundary of obstacle 2"), std::string::npos);
  // Inside, at the centre of the circle (where its normal is undefined).
  EXPECT_NE(ErrorOf(Edit("[0, 2]}", "[5, 5]}")).find("starts inside obstacle 1"),
            std::string::npos);
}

TEST(ScenarioSingularStarts, ZeroSizeObstaclesAreRejected) {
  EXPECT_NE(
      ErrorOf(Edit("radius_m: 1.0", "radius_m: 0")).find("obstacles[0].radius_m: out of range"),
      std::string::npos);
  EXPECT_NE(ErrorOf(Edit("influence_m: 1.0", "influence_m: 0"))
                .find("obstacles[0].influence_m: out of range"),
            std::string::npos);
  const std::string flat =
      ErrorOf(Edit("shape: circle, centre_m: [5, 5], radius_m: 1.0",
                   "shape: rectangle, centre_m: [5, 5], half_extent_m: [1, 0]"));
  EXPECT_NE(flat.find("half sides must be > 0"), std::string::npos) << flat;
}

TEST(ScenarioSingularStarts, ShippedScenariosKeepTheirDistances) {
  // Every shipped scenario loads, so its robots keep the minimum from each
  // other and from every obstacle: recomputed here from the parsed values.
  for (const auto& entry : std::filesystem::directory_iterator(test::SourcePath("scenarios"))) {
    if (entry.path().extension() != ".yaml") continue;
    const Scenario s = LoadScenario(entry.path().string());
    for (size_t i = 0; i < s.robots.size(); ++i) {
      for (size_t j = 0; j < i; ++j)
        EXPECT_GE((s.robots[i].position_m - s.robots[j].position_m).norm(), kMinStartSeparation_m);
      for (const Obstacle& o : s.navigation.obstacles)
        EXPECT_GE(DistanceToBoundary(o, s.robots[i].position_m).distance_m,
                  s.navigation.avoidance.min_distance_m);
    }
  }
}

}  // namespace
}  // namespace formation::io
