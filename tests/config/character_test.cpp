// Loading and validating the character configuration.
#include "guff/config/character.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <random>

#include "guff/config/assets.h"
#include "guff/config/sample_character.h"
#include "guff/md5/md5.h"
#include "support/synthetic.h"
#include "support/test_support.h"

namespace guff::config {
namespace {

constexpr const char* kValid = R"({
  "name": "walker",
  "mesh": "chain.md5mesh",
  "sequences": [
    {"name": "idle", "anim": "idle.md5anim", "cycles": true},
    {"name": "run", "anim": "run.md5anim", "segments": [2, 2, 2, 2], "timing": 1.5},
    {"name": "stop", "anim": "stop.md5anim", "segments": [1, 1, 1, 1]}
  ],
  "states": [{"name": "idle", "sequences": ["idle"]}, {"name": "flee", "sequences": ["run", "stop"]}],
  "transitions": [
    {"from_state": "idle", "to": "run", "kind": "NON_DETERMINISTIC", "blend_frames": 2},
    {"from_sequence": "run", "to": "idle", "kind": "DETERMINISTIC", "start_frame": 3, "blend_frames": 4}
  ],
  "fsm": {"life": 3, "detection_radius": 200, "fps_ref": 60, "initial_state": "idle"}
})";

std::string with(std::string text, const std::string& from, const std::string& to) {
  const size_t at = text.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  if (at != std::string::npos) text.replace(at, from.size(), to);
  return text;
}

std::string first_error(const std::string& json) {
  auto r = parse_character(json, "walker.character.json");
  return r ? std::string() : r.error().to_string();
}

TEST(ConfigLoad, ValidDocumentParses) {
  auto r = parse_character(kValid, "walker.character.json");
  ASSERT_TRUE(r) << r.error().to_string();
  EXPECT_EQ(r->sequences_size(), 3);
  EXPECT_EQ(r->sequences(1).segments_size(), 4);
  EXPECT_DOUBLE_EQ(timing_of(r->sequences(1)), 1.5);
  EXPECT_DOUBLE_EQ(timing_of(r->sequences(0)), 1.0);
  EXPECT_EQ(r->transitions(0).kind(), v1::Transition::NON_DETERMINISTIC);
  EXPECT_EQ(r->transitions(0).from_case(), v1::Transition::kFromState);
  EXPECT_EQ(r->transitions(1).start_frame(), 3);
  EXPECT_TRUE(r->fsm().has_fps_ref());
  EXPECT_EQ(find_state(*r, "flee"), 1);
  // Where each value is: the document, a field, an array element.
  v1::Character c;
  FieldPositions positions;
  ASSERT_TRUE(parse_character_json(kValid, c, &positions).empty());
  EXPECT_EQ(positions.at("").line, 1);
  EXPECT_EQ(positions.at("sequences[1].timing").line, 6);
  EXPECT_EQ(positions.at("sequences[1].timing").column, 80);
  EXPECT_EQ(positions.at("sequences[2].segments[3]").column, 68);
  EXPECT_EQ(positions.at("fsm").line, 14);
}

TEST(ConfigLoad, ErrorsNameFileLineColumnAndFieldPath) {
  EXPECT_EQ(first_error(with(kValid, "\"segments\": [1, 1, 1, 1]", "\"segments\": [1, 1, 1, -1]")),
            "walker.character.json:7:68: sequences[2].segments[3]: must be >= 0");
  EXPECT_EQ(first_error(with(kValid, "\"from_sequence\": \"run\", \"to\": \"idle\"",
                             "\"from_sequence\": \"run\", \"to\": \"runn\"")),
            "walker.character.json:12:36: transitions[1].to: no sequence named \"runn\" (did you mean \"run\"?)");
  EXPECT_EQ(first_error(with(kValid, "\"timing\": 1.5", "\"timing\": 0")),
            "walker.character.json:6:80: sequences[1].timing: must be > 0");
  // A missing field: the object that lacks it.
  EXPECT_EQ(first_error(with(kValid, "\"kind\": \"DETERMINISTIC\", ", "")),
            "walker.character.json:12:5: transitions[1].kind: must be DETERMINISTIC or NON_DETERMINISTIC");
  EXPECT_EQ(
      first_error(with(kValid, "\"blend_frames\": 2", "\"blend_frames\": 2, \"start_frame\": 1")),
      "walker.character.json:11:104: transitions[0].start_frame: only DETERMINISTIC transitions have a start frame "
      "(this one starts on an event)");
  EXPECT_EQ(first_error(with(kValid, "\"start_frame\": 3, ", "")),
            "walker.character.json:12:5: transitions[1].start_frame: is required for a DETERMINISTIC transition");
  EXPECT_EQ(first_error(with(kValid, "\"sequences\": [\"run\", \"stop\"]", "\"sequences\": [\"run\", \"run\"]")),
            "walker.character.json:9:93: states[1].sequences[1]: \"run\" is already sequences[0] of this state");
  // Renaming "stop" also leaves the state that plays it dangling: both are reported, each with its place.
  EXPECT_EQ(first_error(with(kValid, "{\"name\": \"stop\"", "{\"name\": \"idle\"")),
            "walker.character.json:7:14: sequences[2].name: \"idle\" is already the name of sequences[0]\n"
            "walker.character.json:9:93: states[1].sequences[1]: no sequence named \"stop\"");
  EXPECT_EQ(first_error(with(kValid, "\"initial_state\": \"idle\"", "\"initial_state\": \"iddle\"")),
            "walker.character.json:14:79: fsm.initial_state: no state named \"iddle\" (did you mean \"idle\"?)");
  EXPECT_EQ(first_error(with(kValid, "{\"from_state\": \"idle\", ", "{")),
            "walker.character.json:11:5: transitions[0]: needs from_state or from_sequence");
  EXPECT_EQ(first_error(with(kValid, "\"mesh\": \"chain.md5mesh\",", "")),
            "walker.character.json:1:1: mesh: is required (the .md5mesh file)");
  auto r = parse_character(with(kValid, "\"timing\": 1.5", "\"timing\": 0"), "w.json");
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().file, "w.json");
  EXPECT_EQ(r.error().line, 6);
  EXPECT_EQ(r.error().column, 80);
}

TEST(ConfigLoad, EveryProblemIsListed) {
  std::string bad = with(kValid, "\"segments\": [1, 1, 1, 1]", "\"segments\": [-1, 1, 1, -1]");
  bad = with(bad, "\"life\": 3", "\"life\": -3");
  EXPECT_EQ(first_error(bad),
            "walker.character.json:7:59: sequences[2].segments[0]: must be >= 0\n"
            "walker.character.json:7:69: sequences[2].segments[3]: must be >= 0\n"
            "walker.character.json:14:19: fsm.life: must be >= 0");
  // Parse errors are all listed too (and then nothing is validated).
  bad = with(kValid, "\"cycles\": true", "\"cycles\": 1");
  bad = with(bad, "\"life\": 3", "\"life\": \"3\"");
  EXPECT_EQ(first_error(bad),
            "walker.character.json:5:56: sequences[0].cycles: expected true or false, got the number 1\n"
            "walker.character.json:14:19: fsm.life: expected an integer, got the string \"3\"");
}

TEST(ConfigLoad, OnlyProtoFieldNamesAreFields) {
  // Protobuf's JSON parser takes the lowerCamelCase names too; this reader does not.
  EXPECT_EQ(first_error(with(kValid, "\"from_state\"", "\"fromState\"")),
            "walker.character.json:11:6: transitions[0]: unknown field \"fromState\" (did you mean \"from_state\"?)");
  EXPECT_EQ(first_error(with(kValid, "\"cycles\": true", "\"cycles\": true, \"rootMotion\": true")),
            "walker.character.json:5:62: sequences[0]: unknown field \"rootMotion\" (did you mean \"root_motion\"?)");
  EXPECT_EQ(first_error(with(kValid, "\"cycles\": true", "\"cycles\": true, \"cycle\": true")),
            "walker.character.json:5:62: sequences[0]: unknown field \"cycle\" (did you mean \"cycles\"?)");
  EXPECT_EQ(first_error(with(kValid, "\"mesh\"", "\"colour\": 1, \"mesh\"")),
            "walker.character.json:3:3: unknown field \"colour\"");
  EXPECT_EQ(first_error(with(kValid, "\"fps_ref\"", "\"fpsRef\"")),
            "walker.character.json:14:47: fsm: unknown field \"fpsRef\" (did you mean \"fps_ref\"?)");
}

TEST(ConfigLoad, ValuesMustHaveTheFieldsType) {
  struct Case {
    const char* from;
    const char* to;
    const char* error;
  };
  for (const Case& c : {
           // Numbers as strings (Protobuf's parser takes them).
           Case{"\"life\": 3", "\"life\": \"3\"", "14:19: fsm.life: expected an integer, got the string \"3\""},
           Case{"\"detection_radius\": 200", "\"detection_radius\": \"200\"",
                "14:42: fsm.detection_radius: expected a number, got the string \"200\""},
           Case{"\"fps_ref\": 60", "\"fps_ref\": \"NaN\"",
                "14:58: fsm.fps_ref: expected a number, got the string \"NaN\""},
           // Integers: no fraction, no exponent, within int32.
           Case{"\"blend_frames\": 2", "\"blend_frames\": 2.5",
                "11:86: transitions[0].blend_frames: expected an integer (digits only, no fraction or exponent), got "
                "2.5"},
           Case{"\"blend_frames\": 2", "\"blend_frames\": 2.0",
                "11:86: transitions[0].blend_frames: expected an integer (digits only, no fraction or exponent), got "
                "2.0"},
           Case{"\"blend_frames\": 2", "\"blend_frames\": 2e0",
                "11:86: transitions[0].blend_frames: expected an integer (digits only, no fraction or exponent), got "
                "2e0"},
           Case{"\"life\": 3", "\"life\": 3000000000",
                "14:19: fsm.life: must be an integer in [-2147483648, 2147483647], got 3000000000"},
           Case{"\"life\": 3", "\"life\": -2147483649",
                "14:19: fsm.life: must be an integer in [-2147483648, 2147483647], got -2147483649"},
           Case{"\"life\": 3", "\"life\": 1e400", "14:19: fsm.life: invalid JSON: number out of range"},
           // Enums by name only.
           Case{"\"kind\": \"DETERMINISTIC\"", "\"kind\": \"DETERMINISTC\"",
                "12:52: transitions[1].kind: unknown Kind \"DETERMINISTC\" (did you mean \"DETERMINISTIC\"?)"},
           Case{"\"kind\": \"DETERMINISTIC\"", "\"kind\": \"SOMETIMES\"",
                "12:52: transitions[1].kind: unknown Kind \"SOMETIMES\" (one of KIND_UNSPECIFIED, DETERMINISTIC, "
                "NON_DETERMINISTIC)"},
           Case{"\"kind\": \"DETERMINISTIC\"", "\"kind\": 1",
                "12:52: transitions[1].kind: expected the name of a Kind (KIND_UNSPECIFIED, DETERMINISTIC, "
                "NON_DETERMINISTIC), got the number 1"},
           // Arrays, objects, strings, booleans.
           Case{"\"segments\": [2, 2, 2, 2]", "\"segments\": 2",
                "6:56: sequences[1].segments: expected an array, got the number 2"},
           Case{"\"segments\": [2, 2, 2, 2]", "\"segments\": [2, \"2\"]",
                "6:60: sequences[1].segments[1]: expected an integer, got the string \"2\""},
           Case{"\"mesh\": \"chain.md5mesh\",", "\"mesh\": \"chain.md5mesh\", \"analysis\": [],",
                "3:40: analysis: expected an object (a guff.config.v1.AnalysisSettings), got an array"},
           Case{"\"name\": \"walker\"", "\"name\": 5", "2:11: name: expected a string, got the number 5"},
           Case{"\"cycles\": true", "\"cycles\": \"true\"",
                "5:56: sequences[0].cycles: expected true or false, got the string \"true\""},
           // null is not a value (leave the field out).
           Case{"\"timing\": 1.5", "\"timing\": null",
                "6:80: sequences[1].timing: null is not a value here (leave the field out for its default)"},
           Case{"[\"run\", \"stop\"]", "[\"run\", null]", "9:93: states[1].sequences[1]: null is not a value here"},
           // A oneof takes one member.
           Case{"{\"from_state\": \"idle\", ", "{\"from_state\": \"idle\", \"from_sequence\": \"idle\", ",
                "11:28: transitions[0].from_sequence: only one of from_state and from_sequence may be set "
                "(\"from_state\" "
                "is, at line 11)"},
       }) {
    EXPECT_EQ(first_error(with(kValid, c.from, c.to)), std::string("walker.character.json:") + c.error) << c.to;
  }
}

TEST(ConfigLoad, MalformedJsonIsReportedWhereItBreaks) {
  EXPECT_EQ(first_error(""), "walker.character.json:1:1: invalid JSON: expected a value, got the end of the file");
  EXPECT_EQ(first_error("[]"),
            "walker.character.json:1:1: expected an object (a guff.config.v1.Character), got an array");
  EXPECT_EQ(first_error("{}"),
            "walker.character.json:1:1: name: is required\n"
            "walker.character.json:1:1: mesh: is required (the .md5mesh file)\n"
            "walker.character.json:1:1: sequences: needs at least one sequence");
  // Duplicate keys name the first one's line.
  EXPECT_EQ(first_error(with(kValid, "\"cycles\": true", "\"cycles\": true,\n \"cycles\": false")),
            "walker.character.json:6:2: sequences[0]: duplicate key \"cycles\" (first at line 5)");
  // Text that is not UTF-8.
  EXPECT_EQ(first_error(with(kValid, "\"walker\"", "\"walk\xff\"")),
            "walker.character.json:2:16: name: invalid JSON: invalid UTF-8 (byte 0xFF)");
  EXPECT_EQ(first_error(with(kValid, "\"idle.md5anim\"",
                             "\"idle\xc0\xae"
                             "md5anim\"")),
            "walker.character.json:5:35: sequences[0].anim: invalid JSON: invalid UTF-8 (byte 0xC0)");
  // Syntax errors name the field they are in.
  EXPECT_EQ(first_error(with(kValid, "\"anim\": \"run.md5anim\",", "\"anim\": \"run.md5anim\"")),
            "walker.character.json:6:43: sequences[1]: invalid JSON: expected ',' or '}', got '\"'");
  EXPECT_EQ(first_error(with(kValid, "[2, 2, 2, 2]", "[2, 2, 2, 2,]")),
            "walker.character.json:6:68: sequences[1].segments[4]: invalid JSON: expected a value, got ']'");
  // A byte order mark is skipped; CR LF line ends count one line each.
  EXPECT_TRUE(parse_character("\xEF\xBB\xBF" + std::string(kValid), "bom.json"));
  std::string crlf;
  for (const char c : with(kValid, "\"timing\": 1.5", "\"timing\": 0")) {
    if (c == '\n') crlf += '\r';
    crlf += c;
  }
  EXPECT_EQ(first_error(crlf), "walker.character.json:6:80: sequences[1].timing: must be > 0");
}

TEST(ConfigLoad, NeverCrashesOnMangledInput) {
  const std::string valid = kValid;
  // Every truncation is an error (a JSON object that is not closed), with a place.
  for (size_t n = 0; n < valid.size() - 1; ++n) {
    auto r = parse_character(valid.substr(0, n), "t.json");
    ASSERT_FALSE(r) << n;
    EXPECT_GE(r.error().line, 1) << n;
    EXPECT_GE(r.error().column, 1) << n;
  }
  // Random byte flips: any outcome but a crash; valid-looking results must pass validation, and
  // every error has a place.
  std::mt19937 rng(1234);
  for (int i = 0; i < 2000; ++i) {
    std::string m = valid;
    for (int k = 0; k < 3; ++k) m[rng() % m.size()] = static_cast<char>(rng() % 256);
    auto r = parse_character(m, "f.json");
    if (r) {
      EXPECT_TRUE(validate_character(*r).empty());
    } else {
      EXPECT_GE(r.error().line, 1) << r.error().to_string();
      EXPECT_GE(r.error().column, 1) << r.error().to_string();
    }
  }
  // Deep nesting.
  std::string path;
  for (int level = 0; level < 32; ++level) path += "[0]";
  EXPECT_EQ(first_error(std::string(100000, '[')),
            "walker.character.json:1:33: " + path + ": invalid JSON: nested deeper than 32 levels");
}

TEST(ConfigLoad, EveryTruncationOfTheSampleFailsWithAPlace) {
  auto sample = make_sample_character(sample::make_soldier());
  ASSERT_TRUE(sample) << sample.error().to_string();
  const std::string json = character_to_json(*sample);
  auto whole = parse_character(json, "soldier.character.json");
  ASSERT_TRUE(whole) << whole.error().to_string();
  EXPECT_EQ(whole->SerializeAsString(), sample->SerializeAsString());
  const size_t last = json.find_last_not_of(" \n");  // the closing brace
  for (size_t n = 0; n <= last; ++n) {
    auto r = parse_character(json.substr(0, n), "soldier.character.json");
    ASSERT_FALSE(r) << n;
    const Error& e = r.error();
    EXPECT_EQ(e.file, "soldier.character.json");
    EXPECT_GE(e.line, 1) << n;
    EXPECT_GE(e.column, 1) << n;
    EXPECT_NE(e.message.find("invalid JSON: "), std::string::npos) << n << ": " << e.to_string();
  }
}

TEST(ConfigLoad, RoundTripsThroughJson) {
  auto r = parse_character(kValid, "w.json");
  ASSERT_TRUE(r);
  const std::string json = character_to_json(*r);
  EXPECT_NE(json.find("\"from_state\": \"idle\""), std::string::npos) << json;  // proto field names
  auto again = parse_character(json, "w2.json");
  ASSERT_TRUE(again) << again.error().to_string();
  EXPECT_EQ(again->SerializeAsString(), r->SerializeAsString());
}

void write(const std::string& path, const std::string& text) {
  std::filesystem::create_directories(std::filesystem::path(path).parent_path());
  std::ofstream(path, std::ios::binary) << text;
}

// A configuration folder with the synthetic chain: idle (5 frames), run (5), stop (5).
std::string make_folder(const std::string& json, const std::string& sub = "") {
  const std::string dir = test::temp_dir("config");
  write(dir + "/" + sub + "chain.md5mesh", md5::write_mesh(test::make_chain_mesh(4)));
  for (const char* n : {"idle", "run", "stop"})
    write(dir + "/" + sub + n + ".md5anim", md5::write_anim(test::make_chain_anim(4, 5, 1.0f)));
  write(dir + "/walker.character.json", json);
  return dir;
}

TEST(ConfigFiles, RelativePathsResolveAgainstTheConfigFolder) {
  const std::string dir = make_folder(with(with(kValid, "\"chain.md5mesh\"", "\"assets/chain.md5mesh\""),
                                           "\"idle.md5anim\"", "\"assets/idle.md5anim\""),
                                      "assets/");
  auto c = load_character(dir + "/walker.character.json");
  ASSERT_TRUE(c) << c.error().to_string();
  EXPECT_EQ(c->mesh_path, dir + "/assets/chain.md5mesh");
  EXPECT_EQ(c->anim_paths[0], dir + "/assets/idle.md5anim");
  EXPECT_EQ(resolve_path("/a/b", "/abs/x.md5anim"), "/abs/x.md5anim");
  EXPECT_EQ(resolve_path("/a/b", "../c/x.md5anim"), "/a/c/x.md5anim");
}

TEST(ConfigFiles, AssetsAreCheckedAgainstTheConfiguration) {
  {
    const std::string dir = make_folder(kValid);
    CheckReport r = check_character(dir + "/walker.character.json");
    EXPECT_TRUE(r.errors.empty()) << (r.errors.empty() ? "" : r.errors[0].to_string());
    EXPECT_EQ(r.sequences.size(), 3u);
    // idle: Doom's default 2,1,2,1 -> 10 playback frames; run: 2,2,2,2 at timing 1.5 -> 3,3,3,3 -> 16.
    EXPECT_EQ(r.sequences[0].playback_frames, 10);
    EXPECT_EQ(r.sequences[1].playback_frames, 16);
  }
  {
    const std::string dir = make_folder(with(kValid, "\"segments\": [2, 2, 2, 2]", "\"segments\": [2, 2, 2]"));
    CheckReport r = check_character(dir + "/walker.character.json");
    ASSERT_EQ(r.errors.size(), 1u);
    // Errors found with the assets point into the configuration too.
    EXPECT_EQ(
        r.errors[0].located("w.json"),
        "w.json:6:56: sequences[1].segments: has 3 values but run.md5anim has 5 keyframes: give 4 values (one per "
        "keyframe pair) or none");
    EXPECT_EQ(r.exit_code(), 1);
    const std::string json = check_report_json(r);  // guff tune check --json
    EXPECT_NE(json.find("\"line\":6,\"column\":56,"), std::string::npos) << json;
  }
  {
    const std::string dir = make_folder(with(kValid, "\"start_frame\": 3", "\"start_frame\": 300"));
    CheckReport r = check_character(dir + "/walker.character.json");
    ASSERT_EQ(r.errors.size(), 1u);
    EXPECT_EQ(r.errors[0].located("w.json"),
              "w.json:12:84: transitions[1].start_frame: 300 is past the end of \"run\" (16 playback frames)");
  }
  {
    const std::string dir = make_folder(with(kValid, "\"stop.md5anim\"", "\"missing.md5anim\""));
    CheckReport r = check_character(dir + "/walker.character.json");
    ASSERT_EQ(r.errors.size(), 1u);
    EXPECT_EQ(r.errors[0].path, "sequences[2].anim");
    EXPECT_EQ(r.errors[0].line, 7);
    EXPECT_EQ(r.errors[0].column, 30);
    EXPECT_NE(r.errors[0].message.find(dir + "/missing.md5anim"), std::string::npos) << r.errors[0].message;
  }
  {
    CheckReport r = check_character("/nonexistent/walker.character.json");
    ASSERT_EQ(r.errors.size(), 1u);
    EXPECT_EQ(r.errors[0].message, "cannot open file");
  }
}

}  // namespace
}  // namespace guff::config
