// Parsing speed: the md5 tokenizer and parsers on real and generated files (bytes/s).
#include <benchmark/benchmark.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <string_view>

#include "guff/md5/md5.h"
#include "guff/sample/soldier.h"

namespace guff::bench {
namespace {

std::string slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

// Parses `text` with parse (md5::parse_mesh or md5::parse_anim) once per iteration.
template <auto parse>
void parse_text(benchmark::State& state, const std::string& text, std::string_view file_name) {
  for (auto _ : state) {
    auto r = parse(text, file_name);
    if (!r) state.SkipWithError(r.error().to_string().c_str());
    benchmark::DoNotOptimize(r);
  }
  state.SetBytesProcessed(static_cast<int64_t>(state.iterations()) * static_cast<int64_t>(text.size()));
}

void parse_mesh_text(benchmark::State& state, std::string text) {
  parse_text<&md5::parse_mesh>(state, text, "bench.md5mesh");
}
void parse_anim_text(benchmark::State& state, std::string text) {
  parse_text<&md5::parse_anim>(state, text, "bench.md5anim");
}

}  // namespace

void register_parse_benchmarks() {
  const std::string dir = std::string(GUFF_SHARED_DIR) + "/data/md5/";
  if (std::filesystem::exists(dir + "Bob.md5anim")) {
    benchmark::RegisterBenchmark("Parse/md5anim/Bob", parse_anim_text, slurp(dir + "Bob.md5anim"));
    benchmark::RegisterBenchmark("Parse/md5mesh/Bob", parse_mesh_text, slurp(dir + "Bob.md5mesh"));
    benchmark::RegisterBenchmark("Parse/md5mesh/BoarMan", parse_mesh_text, slurp(dir + "BoarMan.md5mesh"));
  }
  const sample::SampleCharacter soldier = sample::make_soldier();
  benchmark::RegisterBenchmark("Parse/md5mesh/Soldier", parse_mesh_text, md5::write_mesh(soldier.mesh));
  for (const auto& c : soldier.clips)
    if (c.name == "walk")
      benchmark::RegisterBenchmark("Parse/md5anim/Soldier_walk", parse_anim_text, md5::write_anim(c.anim));
}

}  // namespace guff::bench
