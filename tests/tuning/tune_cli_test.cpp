// The real `guff tune` binary: its JSON outputs, files and exit codes.
#include <google/protobuf/struct.pb.h>
#include <google/protobuf/util/json_util.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "guff/config/character.h"
#include "guff/md5/md5.h"
#include "support/synthetic.h"
#include "support/test_support.h"

namespace guff {
namespace {

using google::protobuf::Struct;
using google::protobuf::Value;

std::string guff_cmd() { return test::bin_path("guff"); }

Struct parse_json(const std::string& text) {
  Struct s;
  const auto status = google::protobuf::util::JsonStringToMessage(text, &s);
  EXPECT_TRUE(status.ok()) << status.ToString() << "\n" << text.substr(0, 500);
  return s;
}
const Value& at(const Struct& s, const std::string& key) {
  static const Value empty;
  auto it = s.fields().find(key);
  EXPECT_NE(it, s.fields().end()) << "missing key " << key;
  return it == s.fields().end() ? empty : it->second;
}

std::string bob(const std::string& f) { return test::md5_data_dir() + "/" + f; }

TEST(TuneCli, AnalyzeBobJsonHasOneRowPerKeyframePair) {
  GUFF_REQUIRE_MD5_DATA();
  std::string out, err;
  ASSERT_EQ(test::run_command(guff_cmd() + " tune analyze " + bob("Bob.md5mesh") + " " + bob("Bob.md5anim") + " --json",
                              &out, &err),
            0)
      << err;
  const Struct doc = parse_json(out);
  EXPECT_EQ(at(doc, "format").string_value(), "guff.tune.analyze.v1");
  const auto& rows = at(doc, "segments").list_value().values();
  ASSERT_EQ(rows.size(), 139);
  double total = at(doc, "total").number_value();
  EXPECT_EQ(total, 209);  // Doom's total at 24 fps: 139 * 1.5 rounded
  double sums[5] = {0, 0, 0, 0, 0}, max_norm = 0;
  for (int k = 0; k < rows.size(); ++k) {
    const Struct& r = rows[k].struct_value();
    EXPECT_EQ(at(r, "from").number_value(), k);
    EXPECT_EQ(at(r, "to").number_value(), k + 1);
    EXPECT_GT(at(r, "distance").number_value(), 0.0);
    max_norm = std::max(max_norm, at(r, "normalized").number_value());
    const char* cols[5] = {"uniformity", "sine", "parabola", "cubic", "combined"};
    for (int c = 0; c < 5; ++c) {
      const double n = at(r, cols[c]).number_value();
      EXPECT_GE(n, 0);
      EXPECT_EQ(n, std::floor(n));
      sums[c] += n;
    }
  }
  EXPECT_EQ(max_norm, 1.0);
  for (double s : sums) EXPECT_EQ(s, total);
  // Bob's sword swing (segments ~44-48) is the fastest part: uniformity gives it the most frames.
  const Struct& swing = rows[46].struct_value();
  EXPECT_EQ(at(swing, "normalized").number_value(), 1.0);
  EXPECT_GE(at(swing, "uniformity").number_value(), 5);
  EXPECT_EQ(at(rows[0].struct_value(), "uniformity").number_value(), 0);

  // Timing scales the combined column only.
  ASSERT_EQ(test::run_command(guff_cmd() + " tune analyze " + bob("Bob.md5mesh") + " " + bob("Bob.md5anim") +
                                  " --json --timing 2 --mean 4",
                              &out, &err),
            0)
      << err;
  const Struct timed = parse_json(out);
  EXPECT_EQ(at(timed, "total").number_value(), 556);
  EXPECT_EQ(at(at(timed, "totals").struct_value(), "combined").number_value(), 1112);
  // Human output works too.
  ASSERT_EQ(test::run_command(guff_cmd() + " tune analyze " + bob("Bob.md5mesh") + " " + bob("Bob.md5anim"), &out), 0);
  EXPECT_NE(out.find("combined"), std::string::npos);
}

TEST(TuneCli, PlanWritesAConfigurationThatLoadsAndChecksClean) {
  GUFF_REQUIRE_MD5_DATA();
  const std::string dir = test::temp_dir("tune-plan");
  std::string out, err;
  ASSERT_EQ(test::run_command(guff_cmd() + " tune plan " + bob("Bob.md5mesh") + " " + bob("Bob.md5anim") +
                                  " --uniformity --evolution cubic --timing 1.2 -o " + dir + "/bob.character.json",
                              &out, &err),
            0)
      << err;
  auto c = config::load_character(dir + "/bob.character.json");
  ASSERT_TRUE(c) << c.error().to_string();
  ASSERT_EQ(c->config.sequences_size(), 1);
  const auto& s = c->config.sequences(0);
  EXPECT_EQ(s.name(), "Bob");
  EXPECT_EQ(s.segments_size(), 139);
  EXPECT_DOUBLE_EQ(config::timing_of(s), 1.2);
  EXPECT_EQ(s.plan().evolution(), config::v1::PlanSettings::CUBIC);
  EXPECT_TRUE(std::filesystem::exists(c->mesh_path)) << c->mesh_path;  // relative path written, resolves
  EXPECT_FALSE(std::filesystem::path(c->config.mesh()).is_absolute());
  EXPECT_EQ(test::run_command(guff_cmd() + " tune check " + dir + "/bob.character.json", &out, &err), 0) << out << err;
  // Without --uniformity / --evolution: Doom's default.
  ASSERT_EQ(test::run_command(guff_cmd() + " tune plan " + bob("Bob.md5mesh") + " " + bob("Bob.md5anim") + " -o " +
                                  dir + "/doom.json",
                              &out, &err),
            0)
      << err;
  auto d = config::load_character(dir + "/doom.json");
  ASSERT_TRUE(d);
  EXPECT_EQ(d->config.sequences(0).segments(0), 2);
  EXPECT_EQ(d->config.sequences(0).segments(1), 1);
  EXPECT_EQ(d->config.sequences(0).plan().method(), config::v1::PlanSettings::DOOM_DEFAULT);
}

void write(const std::string& path, const std::string& text) { std::ofstream(path, std::ios::binary) << text; }

// The chain sliding along +X without bending: every frame has the same shape, so no blend between
// such clips is rubber and only the timing warnings can show.
md5::AnimFile sliding_anim() {
  md5::AnimFile a = test::make_chain_anim(4, 5, 2.0f);
  const size_t nc = size_t(a.num_animated_components);
  for (int f = 1; f < a.num_frames; ++f)
    for (size_t c = 1; c < nc; ++c) a.components[size_t(f) * nc + c] = a.components[c];
  return a;
}

// A synthetic character folder: "loop" and "other" (5 keyframes each, Doom default: 10 frames).
std::string synthetic_character(const std::string& transitions) {
  const std::string dir = test::temp_dir("tune-check");
  write(dir + "/chain.md5mesh", md5::write_mesh(test::make_chain_mesh(4)));
  write(dir + "/loop.md5anim", md5::write_anim(sliding_anim()));
  write(dir + "/other.md5anim", md5::write_anim(sliding_anim()));
  write(dir + "/c.json", R"({"name": "chain", "mesh": "chain.md5mesh", "sequences": [
      {"name": "loop", "anim": "loop.md5anim"}, {"name": "other", "anim": "other.md5anim"}],
      "transitions": [)" + transitions +
                             "]}");
  return dir + "/c.json";
}

TEST(TuneCli, CheckExitCodesAndJson) {
  std::string out, err;
  const std::string clean = synthetic_character(
      R"({"from_sequence": "loop", "to": "other", "kind": "DETERMINISTIC", "start_frame": 6, "blend_frames": 4})");
  EXPECT_EQ(test::run_command(guff_cmd() + " tune check " + clean, &out, &err), 0) << out << err;
  EXPECT_EQ(test::run_command(guff_cmd() + " tune check " + clean + " --json", &out, &err), 0);
  Struct doc = parse_json(out);
  EXPECT_EQ(at(doc, "format").string_value(), "guff.tune.check.v1");
  EXPECT_TRUE(at(doc, "clean").bool_value());
  EXPECT_EQ(at(doc, "warnings").list_value().values_size(), 0);
  EXPECT_EQ(at(at(doc, "sequences").list_value().values(0).struct_value(), "playback_frames").number_value(), 10);

  const std::string jumpy = synthetic_character(
      R"({"from_sequence": "loop", "to": "other", "kind": "DETERMINISTIC", "start_frame": 8, "blend_frames": 4})");
  EXPECT_EQ(test::run_command(guff_cmd() + " tune check " + jumpy, &out, &err), 2);
  EXPECT_NE(out.find("jump"), std::string::npos) << out;
  EXPECT_NE(out.find("fix: set start_frame to at most 6"), std::string::npos) << out;
  EXPECT_EQ(test::run_command(guff_cmd() + " tune check " + jumpy + " --json", &out, &err), 2);
  doc = parse_json(out);
  ASSERT_EQ(at(doc, "warnings").list_value().values_size(), 1);
  const Struct& w = at(doc, "warnings").list_value().values(0).struct_value();
  EXPECT_EQ(at(w, "kind").string_value(), "jump");
  EXPECT_EQ(at(w, "current").string_value(), "loop");
  EXPECT_EQ(at(w, "following").string_value(), "other");
  EXPECT_EQ(at(w, "transition").number_value(), 0);
  EXPECT_EQ(at(w, "current_frame").number_value(), 10);
  EXPECT_FALSE(at(w, "fix").string_value().empty());

  const std::string broken = synthetic_character(
      R"({"from_sequence": "loop", "to": "runn", "kind": "DETERMINISTIC", "start_frame": 8, "blend_frames": 4})");
  EXPECT_EQ(test::run_command(guff_cmd() + " tune check " + broken, &out, &err), 1);
  EXPECT_NE(err.find("transitions[0].to: no sequence named \"runn\""), std::string::npos) << err;
  EXPECT_EQ(test::run_command(guff_cmd() + " tune check " + broken + " --json", &out, &err), 1);
  doc = parse_json(out);
  EXPECT_FALSE(at(doc, "ok").bool_value());
  EXPECT_EQ(at(at(doc, "errors").list_value().values(0).struct_value(), "path").string_value(), "transitions[0].to");
  EXPECT_EQ(test::run_command(guff_cmd() + " tune check /nonexistent.json", &out, &err), 1);
}

TEST(TuneCli, ReduceBobWritesAValidAnimAndItsPlan) {
  GUFF_REQUIRE_MD5_DATA();
  const std::string dir = test::temp_dir("tune-reduce");
  std::string out, err;
  ASSERT_EQ(test::run_command(guff_cmd() + " tune reduce " + bob("Bob.md5anim") + " --tolerance 0.2 --json -o " + dir +
                                  "/bob_reduced.md5anim",
                              &out, &err),
            0)
      << err;
  const Struct doc = parse_json(out);
  EXPECT_EQ(at(doc, "format").string_value(), "guff.tune.reduce.v1");
  EXPECT_EQ(at(doc, "metric").string_value(), "vertices");  // found Bob.md5mesh beside the anim
  const int after = static_cast<int>(at(doc, "frames_after").number_value());
  EXPECT_EQ(at(doc, "frames_before").number_value(), 140);
  EXPECT_LT(after, 140);
  EXPECT_LE(at(doc, "max_error").number_value(), 0.2);
  EXPECT_LT(at(doc, "bytes_after").number_value(), at(doc, "bytes_before").number_value());
  EXPECT_EQ(at(doc, "playback_frames_after").number_value(), at(doc, "playback_frames_before").number_value());
  auto anim = md5::load_anim(dir + "/bob_reduced.md5anim");
  ASSERT_TRUE(anim) << anim.error().to_string();
  EXPECT_EQ(anim->num_frames, after);
  config::v1::Sequence plan;
  ASSERT_TRUE(google::protobuf::util::JsonStringToMessage(test::read_file(dir + "/bob_reduced.plan.json"), &plan).ok());
  EXPECT_EQ(plan.segments_size(), after - 1);
  EXPECT_EQ(plan.anim(), "bob_reduced.md5anim");
  EXPECT_EQ(plan.plan().method(), config::v1::PlanSettings::REDUCED);
  // Default tolerance (0.5 mm-equivalent): Bob's baked frames are all real keyframes.
  ASSERT_EQ(test::run_command(guff_cmd() + " tune reduce " + bob("Bob.md5anim") + " --json -o " + dir + "/b2.md5anim",
                              &out, &err),
            0)
      << err;
  EXPECT_NEAR(at(parse_json(out), "tolerance").number_value(), 66.76 * 0.0005 / 1.8, 1e-3);
}

TEST(TuneCli, PlotWritesAReadableSvg) {
  GUFF_REQUIRE_MD5_DATA();
  const std::string dir = test::temp_dir("tune-plot");
  std::string out, err;
  ASSERT_EQ(test::run_command(guff_cmd() + " tune plot " + bob("Bob.md5mesh") + " " + bob("Bob.md5anim") +
                                  " --mean 4 -o " + dir + "/bob.svg",
                              &out, &err),
            0)
      << err;
  const std::string svg = test::read_file(dir + "/bob.svg");
  EXPECT_EQ(svg.rfind("<?xml", 0), 0u);
  EXPECT_NE(svg.find("<svg xmlns=\"http://www.w3.org/2000/svg\""), std::string::npos);
  for (const char* text : {"Fig. 9", "Fig. 10", ">sine<", ">parabola<", ">cubic<", ">uniformity only<",
                           "intermediate frames", "segment (keyframe k to k + 1)"})
    EXPECT_NE(svg.find(text), std::string::npos) << text;
  size_t polylines = 0, bars = 0;
  for (size_t at_ = svg.find("<polyline"); at_ != std::string::npos; at_ = svg.find("<polyline", at_ + 1)) ++polylines;
  for (size_t at_ = svg.find("<rect x="); at_ != std::string::npos; at_ = svg.find("<rect x=", at_ + 1)) ++bars;
  EXPECT_EQ(polylines, 4u);
  EXPECT_GE(bars, 139u);
  EXPECT_NE(svg.rfind("</svg>"), std::string::npos);
}

TEST(TuneCli, SampleSoldierConfigurationPassesCheck) {
  const std::string dir = test::temp_dir("tune-sample");
  std::string out, err;
  ASSERT_EQ(test::run_command(guff_cmd() + " sample " + dir + " --quiet", &out, &err), 0) << err;
  ASSERT_TRUE(std::filesystem::exists(dir + "/soldier.character.json"));
  EXPECT_EQ(test::run_command(guff_cmd() + " tune check " + dir + "/soldier.character.json --json", &out, &err), 0)
      << out << err;
  const Struct doc = parse_json(out);
  EXPECT_TRUE(at(doc, "clean").bool_value());
  EXPECT_EQ(at(doc, "sequences").list_value().values_size(), 8);
  // analyze on the soldier works as well.
  EXPECT_EQ(test::run_command(guff_cmd() + " tune analyze " + dir + "/soldier.md5mesh " + dir + "/walk.md5anim --json",
                              &out, &err),
            0)
      << err;
  EXPECT_EQ(at(parse_json(out), "segments").list_value().values_size(), 24);
}

TEST(TuneCli, UsageErrorsExitOne) {
  std::string out, err;
  EXPECT_EQ(test::run_command(guff_cmd() + " tune", &out, &err), 1);
  EXPECT_EQ(test::run_command(guff_cmd() + " tune frobnicate", &out, &err), 1);
  EXPECT_EQ(test::run_command(guff_cmd() + " tune plan a.md5mesh b.md5anim", &out, &err), 1);  // no -o
  EXPECT_NE(err.find("-o FILE is required"), std::string::npos) << err;
  EXPECT_EQ(test::run_command(guff_cmd() + " tune analyze a b --evolution spline", &out, &err), 1);
  EXPECT_NE(err.find("--evolution"), std::string::npos) << err;
  EXPECT_EQ(test::run_command(guff_cmd() + " tune analyze /nonexistent.md5mesh b.md5anim", &out, &err), 1);
  EXPECT_EQ(test::run_command(guff_cmd() + " tune help", &out, &err), 0);
  EXPECT_NE(out.find("reduce ANIM"), std::string::npos);
}

}  // namespace
}  // namespace guff
