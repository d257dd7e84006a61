// Loading and validating the character configuration.
#include "guff/config/character.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <random>

#include "guff/config/assets.h"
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
  EXPECT_EQ(find_state(*r, "flee"), 1);
  // camelCase JSON names are accepted too (Protobuf's JSON mapping).
  EXPECT_TRUE(parse_character(with(kValid, "\"from_state\"", "\"fromState\""), "x.json"));
}

TEST(ConfigLoad, ErrorsNameFileAndFieldPath) {
  EXPECT_EQ(first_error(with(kValid, "\"segments\": [1, 1, 1, 1]", "\"segments\": [1, 1, 1, -1]")),
            "walker.character.json: sequences[2].segments[3]: must be >= 0");
  EXPECT_EQ(first_error(with(kValid, "\"from_sequence\": \"run\", \"to\": \"idle\"", "\"from_sequence\": \"run\", \"to\": \"runn\"")),
            "walker.character.json: transitions[1].to: no sequence named \"runn\" (did you mean \"run\"?)");
  EXPECT_EQ(first_error(with(kValid, "\"timing\": 1.5", "\"timing\": 0")),
            "walker.character.json: sequences[1].timing: must be > 0");
  EXPECT_EQ(first_error(with(kValid, "\"kind\": \"DETERMINISTIC\", ", "")),
            "walker.character.json: transitions[1].kind: must be DETERMINISTIC or NON_DETERMINISTIC");
  EXPECT_EQ(first_error(with(kValid, "\"blend_frames\": 2", "\"blend_frames\": 2, \"start_frame\": 1")),
            "walker.character.json: transitions[0].start_frame: only DETERMINISTIC transitions have a start frame "
            "(this one starts on an event)");
  EXPECT_EQ(first_error(with(kValid, "\"start_frame\": 3, ", "")),
            "walker.character.json: transitions[1].start_frame: is required for a DETERMINISTIC transition");
  EXPECT_EQ(first_error(with(kValid, "\"sequences\": [\"run\", \"stop\"]", "\"sequences\": [\"run\", \"run\"]")),
            "walker.character.json: states[1].sequences[1]: \"run\" is already sequences[0] of this state");
  // Renaming "stop" also leaves the state that plays it dangling: both are reported.
  EXPECT_EQ(first_error(with(kValid, "{\"name\": \"stop\"", "{\"name\": \"idle\"")),
            "walker.character.json: sequences[2].name: \"idle\" is already the name of sequences[0]\n"
            "states[1].sequences[1]: no sequence named \"stop\"");
  EXPECT_EQ(first_error(with(kValid, "\"initial_state\": \"idle\"", "\"initial_state\": \"iddle\"")),
            "walker.character.json: fsm.initial_state: no state named \"iddle\" (did you mean \"idle\"?)");
  EXPECT_EQ(first_error(with(kValid, "\"fps_ref\": 60", "\"fps_ref\": \"NaN\"")),
            "walker.character.json: fsm.fps_ref: must be a finite number");
  EXPECT_EQ(first_error(with(kValid, "{\"from_state\": \"idle\", ", "{")),
            "walker.character.json: transitions[0]: needs from_state or from_sequence");
  EXPECT_EQ(first_error(with(kValid, "\"mesh\": \"chain.md5mesh\",", "")), "walker.character.json: mesh: is required (the .md5mesh file)");
}

TEST(ConfigLoad, EveryProblemIsListed) {
  std::string bad = with(kValid, "\"segments\": [1, 1, 1, 1]", "\"segments\": [-1, 1, 1, -1]");
  bad = with(bad, "\"life\": 3", "\"life\": -3");
  auto r = parse_character(bad, "w.json");
  ASSERT_FALSE(r);
  const std::string text = r.error().to_string();
  EXPECT_NE(text.find("sequences[2].segments[0]: must be >= 0"), std::string::npos) << text;
  EXPECT_NE(text.find("sequences[2].segments[3]: must be >= 0"), std::string::npos) << text;
  EXPECT_NE(text.find("fsm.life: must be >= 0"), std::string::npos) << text;
}

TEST(ConfigLoad, UnknownFieldsAndWrongTypesAreErrors) {
  const std::string unknown = first_error(with(kValid, "\"cycles\": true", "\"cycles\": true, \"cycle\": true"));
  EXPECT_NE(unknown.find("walker.character.json: "), std::string::npos);
  EXPECT_NE(unknown.find("cycle"), std::string::npos) << unknown;
  EXPECT_FALSE(first_error(with(kValid, "\"life\": 3", "\"life\": \"three\"")).empty());
  EXPECT_FALSE(first_error(with(kValid, "\"DETERMINISTIC\"", "\"SOMETIMES\"")).empty());
  EXPECT_FALSE(first_error("[]").empty());
  EXPECT_FALSE(first_error("").empty());
  EXPECT_FALSE(first_error("{}").empty());  // name, mesh, sequences required
}

TEST(ConfigLoad, NeverCrashesOnMangledInput) {
  const std::string valid = kValid;
  // Every truncation is an error (a JSON object that is not closed).
  for (size_t n = 0; n < valid.size() - 1; ++n) EXPECT_FALSE(parse_character(valid.substr(0, n), "t.json")) << n;
  // Random byte flips: any outcome but a crash; valid-looking results must pass validation.
  std::mt19937 rng(1234);
  for (int i = 0; i < 2000; ++i) {
    std::string m = valid;
    for (int k = 0; k < 3; ++k) m[rng() % m.size()] = static_cast<char>(rng() % 256);
    auto r = parse_character(m, "f.json");
    if (r) {
      EXPECT_TRUE(validate_character(*r).empty());
    }
  }
  // Deep nesting and huge numbers.
  EXPECT_FALSE(parse_character(std::string(100000, '['), "d.json"));
  EXPECT_FALSE(parse_character(with(kValid, "\"life\": 3", "\"life\": 1e400"), "n.json"));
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
    EXPECT_EQ(r.errors[0].path, "sequences[1].segments");
    EXPECT_NE(r.errors[0].message.find("has 3 values"), std::string::npos) << r.errors[0].message;
    EXPECT_EQ(r.exit_code(), 1);
  }
  {
    const std::string dir = make_folder(with(kValid, "\"start_frame\": 3", "\"start_frame\": 300"));
    CheckReport r = check_character(dir + "/walker.character.json");
    ASSERT_EQ(r.errors.size(), 1u);
    EXPECT_EQ(r.errors[0].to_string(), "transitions[1].start_frame: 300 is past the end of \"run\" (16 playback frames)");
  }
  {
    const std::string dir = make_folder(with(kValid, "\"stop.md5anim\"", "\"missing.md5anim\""));
    CheckReport r = check_character(dir + "/walker.character.json");
    ASSERT_EQ(r.errors.size(), 1u);
    EXPECT_EQ(r.errors[0].path, "sequences[2].anim");
    EXPECT_NE(r.errors[0].message.find("missing.md5anim"), std::string::npos);
  }
  {
    CheckReport r = check_character("/nonexistent/walker.character.json");
    ASSERT_EQ(r.errors.size(), 1u);
    EXPECT_EQ(r.errors[0].message, "cannot open file");
  }
}

}  // namespace
}  // namespace guff::config
