// guff inspect: a model's (and an animation's) summary for people, or guff.inspect.v1 JSON.
#include <charconv>
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include "commands.h"
#include "guff/base/json.h"
#include "guff/jobs/jobs.h"
#include "guff/rig/bounds_check.h"
#include "guff/rig/model.h"

namespace guff::cli {
namespace {

bool parse_frames(const std::string& list, int num_frames, std::vector<int>& out, std::string& error) {
  size_t i = 0;
  while (i <= list.size()) {
    const size_t comma = std::min(list.find(',', i), list.size());
    const std::string item = list.substr(i, comma - i);
    int f = 0;
    const auto r = std::from_chars(item.data(), item.data() + item.size(), f);
    if (item.empty() || r.ec != std::errc() || r.ptr != item.data() + item.size()) {
      error = "--frames: '" + item + "' is not a frame number";
      return false;
    }
    if (f < 0 || f >= num_frames) {
      error = "--frames: frame " + item + " is out of range (the animation has frames 0.." +
              std::to_string(num_frames - 1) + ")";
      return false;
    }
    out.push_back(f);
    i = comma + 1;
  }
  return true;
}

// The pose of keyframe f in model space and its skinned vertices.
struct FramePose {
  std::vector<Transform> local, model;
  std::vector<JointMatrix> palette;
  std::vector<Vec3> positions;
};

void pose_keyframe(const Model& model, const Clip& clip, int f, FramePose& p) {
  const size_t nj = size_t(model.skeleton->num_joints());
  p.local.resize(nj);
  p.model.resize(nj);
  p.palette.resize(nj);
  p.positions.resize(size_t(model.mesh->num_vertices()));
  SampleJob{&clip, static_cast<float>(f), p.local}.run();
  LocalToModelJob l2m;
  l2m.skeleton = model.skeleton.get();
  l2m.local = p.local;
  l2m.model = p.model;
  l2m.run();
  SkinJob skin;
  skin.mesh = model.mesh.get();
  skin.model = p.model;
  skin.palette = p.palette;
  skin.positions = p.positions;
  skin.run();
}

void write_vertices_by_section(JsonWriter& w, const Mesh& mesh, const std::vector<Vec3>& positions) {
  w.begin_array();
  for (const MeshSection& s : mesh.sections()) {
    w.begin_array();
    for (int v = 0; v < s.num_vertices; ++v) w.value(positions[size_t(s.first_vertex + v)]);
    w.end_array();
  }
  w.end_array();
}

std::string to_json(const md5::MeshFile& file, const Model& model, const md5::AnimFile* anim_file, const Clip* clip,
                    const std::vector<int>& frames, const std::vector<Warning>& warnings) {
  std::string out;
  JsonWriter w(out);
  w.begin_object();
  w.field("format", "guff.inspect.v1");
  w.key("warnings").begin_array();
  for (const Warning& x : warnings) {
    w.begin_object()
        .field("file", x.file)
        .field("line", x.line)
        .field("column", x.column)
        .field("message", x.message)
        .end_object();
  }
  w.end_array();
  w.key("mesh").begin_object();
  w.key("joints").begin_array();
  for (int j = 0; j < model.skeleton->num_joints(); ++j) {
    const Transform& t = model.skeleton->bind_model()[size_t(j)];
    w.begin_object()
        .field("name", model.skeleton->names()[size_t(j)])
        .field("parent", model.skeleton->parents()[size_t(j)])
        .field("position", t.translation)
        .field("orientation", t.rotation)
        .end_object();
  }
  w.end_array();
  w.key("meshes").begin_array();
  const Mesh& mesh = *model.mesh;
  for (size_t s = 0; s < mesh.sections().size(); ++s) {
    const MeshSection& sec = mesh.sections()[s];
    w.begin_object().field("shader", sec.shader);
    if (!file.meshes[s].name.empty()) w.field("name", file.meshes[s].name);
    w.key("vertices").begin_array();
    for (int v = 0; v < sec.num_vertices; ++v) w.value(mesh.bind_positions()[size_t(sec.first_vertex + v)]);
    w.end_array();
    w.key("uvs").begin_array();
    for (int v = 0; v < sec.num_vertices; ++v) w.value(mesh.uvs()[size_t(sec.first_vertex + v)]);
    w.end_array();
    w.key("triangles").begin_array();
    for (const auto& tri : file.meshes[s].triangles)
      w.begin_array().value(tri[0]).value(tri[1]).value(tri[2]).end_array();
    w.end_array();
    w.end_object();
  }
  w.end_array();
  w.end_object();  // mesh
  if (clip != nullptr) {
    w.key("anim").begin_object();
    w.field("frame_rate", clip->frame_rate())
        .field("num_frames", clip->num_frames())
        .field("num_joints", clip->num_joints())
        .field("num_animated_components", anim_file->num_animated_components)
        .field("duration_seconds", clip->duration());
    w.key("frames").begin_array();
    FramePose pose;
    for (const int f : frames) {
      pose_keyframe(model, *clip, f, pose);
      w.begin_object().field("frame", f);
      const Aabb& b = clip->frame_bounds(f);
      w.key("bounds").begin_object().field("min", b.min).field("max", b.max).end_object();
      const Aabb ob = clip->origin_bounds_at(static_cast<float>(f));
      w.key("origin_bounds").begin_object().field("min", ob.min).field("max", ob.max).end_object();
      w.key("joints").begin_array();
      for (const Transform& t : pose.model)
        w.begin_object().field("position", t.translation).field("orientation", t.rotation).end_object();
      w.end_array();
      w.key("vertices");
      write_vertices_by_section(w, mesh, pose.positions);
      w.end_object();
    }
    w.end_array();
    w.end_object();
  }
  w.end_object();
  out += '\n';
  return out;
}

void print_vec(const char* label, const Vec3& v) {
  std::printf("%s(%.4g, %.4g, %.4g)", label, double(v.x), double(v.y), double(v.z));
}

void print_summary(const std::string& mesh_path, const md5::MeshFile& file, const Model& model,
                   const std::string& anim_path, const md5::AnimFile* anim_file, const Clip* clip,
                   const std::vector<int>& frames) {
  const Mesh& mesh = *model.mesh;
  size_t weights = 0;
  for (const auto& m : file.meshes) weights += m.weights.size();
  std::printf("%s\n", mesh_path.c_str());
  std::printf(
      "  %d joints, %zu meshes, %d vertices, %d triangles, %zu weights (%d influences, at most %d per vertex)\n",
      model.skeleton->num_joints(), file.meshes.size(), mesh.num_vertices(), mesh.num_triangles(), weights,
      mesh.num_influences(), mesh.max_influences_per_vertex());
  const Aabb& b = mesh.bind_bounds();
  if (!b.empty()) {
    print_vec("  bind-pose bounds ", b.min);
    print_vec(" .. ", b.max);
    print_vec("  size ", b.size());
    std::printf("\n");
  }
  for (size_t s = 0; s < file.meshes.size(); ++s) {
    const md5::MeshPart& p = file.meshes[s];
    std::printf("  mesh %zu  %-28s %6zu vertices %6zu triangles %6zu weights\n", s, ("\"" + p.shader + "\"").c_str(),
                p.vertices.size(), p.triangles.size(), p.weights.size());
  }
  std::printf("  joints:");
  for (int j = 0; j < model.skeleton->num_joints(); ++j) {
    const int parent = model.skeleton->parents()[size_t(j)];
    std::printf("%s %s", j % 8 == 0 ? "\n   " : "", model.skeleton->names()[size_t(j)].c_str());
    if (parent >= 0) std::printf("<%s", model.skeleton->names()[size_t(parent)].c_str());
  }
  std::printf("\n");
  if (clip == nullptr) return;
  std::printf("%s\n", anim_path.c_str());
  std::printf("  %d frames at %d fps: %.3f s per pass, %d animated components\n", clip->num_frames(),
              clip->frame_rate(), double(clip->duration()), anim_file->num_animated_components);
  print_vec("  root motion per pass ", clip->total_delta());
  std::printf("\n");
  for (const int f : frames) {
    const Aabb& fb = clip->frame_bounds(f);
    const Aabb ob = clip->origin_bounds_at(static_cast<float>(f));
    std::printf("  frame %4d bounds", f);
    print_vec(" ", fb.min);
    print_vec(" .. ", fb.max);
    print_vec("  about the origin ", ob.min);
    print_vec(" .. ", ob.max);
    std::printf("\n");
  }
}

struct InspectFlags {
  std::string mesh, anim, frames;
  bool frames_given = false, json = false;
};

int inspect(const InspectFlags& o) {
  const std::string& mesh_path = o.mesh;
  auto file = md5::load_mesh(mesh_path);
  if (!file) return fail("guff inspect", file.error().to_string());
  auto model = build_model(*file, mesh_path);
  if (!model) return fail("guff inspect", model.error().to_string());
  const std::string& anim_path = o.anim;
  std::optional<md5::AnimFile> anim_file;
  std::shared_ptr<const Clip> clip;
  std::vector<int> frames;
  if (!anim_path.empty()) {
    auto a = md5::load_anim(anim_path);
    if (!a) return fail("guff inspect", a.error().to_string());
    anim_file = std::move(*a);
    auto c = Clip::build(*anim_file, *model->skeleton, "", anim_path);
    if (!c) return fail("guff inspect", does_not_fit(c.error(), mesh_path));
    clip = *c;
    if (o.frames_given) {
      std::string error;
      if (!parse_frames(o.frames, clip->num_frames(), frames, error)) return fail("guff inspect", error);
    } else if (o.json) {
      for (int f = 0; f < clip->num_frames(); ++f) frames.push_back(f);
    } else {
      frames = {0, clip->num_frames() - 1};
      if (frames[1] == 0) frames.pop_back();
    }
  } else if (o.frames_given) {
    std::fprintf(stderr, "guff inspect: --frames needs --anim\n");
    return 1;
  }
  // Warnings go to stderr (so that stdout stays the summary or the JSON) and into the JSON.
  std::vector<Warning> warnings = file->warnings;
  if (clip) {
    const auto more = keyframe_bounds_warnings(*model, *clip, *anim_file, anim_path);
    warnings.insert(warnings.end(), more.begin(), more.end());
  }
  for (const Warning& x : warnings) std::fprintf(stderr, "guff inspect: warning: %s\n", x.to_string().c_str());
  if (o.json) {
    const std::string json = to_json(*file, *model, anim_file ? &*anim_file : nullptr, clip.get(), frames, warnings);
    std::fwrite(json.data(), 1, json.size(), stdout);
  } else {
    print_summary(mesh_path, *file, *model, anim_path, anim_file ? &*anim_file : nullptr, clip.get(), frames);
  }
  return 0;
}

}  // namespace

void add_inspect(CLI::App& app, Command& chosen) {
  auto o = std::make_shared<InspectFlags>();
  CLI::App* cmd = add_command(app,
                              {"inspect", "summary of a model (and an animation); --json: the guff.inspect.v1 document",
                               "offline commands (no server needed)"},
                              chosen, o, inspect);
  when_missing(cmd->add_option("MESH", o->mesh, "the .md5mesh")->required(), "expected one md5mesh file");
  add_text(*cmd, "--anim", o->anim, "an .md5anim of the mesh", "ANIM");
  add_text(*cmd, "--frames", o->frames, "frames to show (default: first and last; with --json every frame)", "0,1,139")
      ->each([o](const std::string&) { o->frames_given = true; });
  add_json(*cmd, o->json, "the guff.inspect.v1 document");
}

}  // namespace guff::cli
