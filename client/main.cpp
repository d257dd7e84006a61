// guff: the Guff command-line client.
#include <cstdio>
#include <cstring>
#include <string>

#include "commands.h"

namespace {

constexpr const char* kUsage = R"(guff — networked character animation, command-line client

usage: guff COMMAND [ARGS...]

offline commands (no server needed):
  inspect MESH.md5mesh [--anim ANIM.md5anim] [--frames 0,1,139] [--json]
                      summary of a model (and an animation); --json: the guff.inspect.v1 document
  sample [DIR]        write the built-in sample soldier (md5mesh + md5anims) into DIR
                      (default: ./guff-sample) and its configuration soldier.character.json
  tune analyze MESH ANIM [--json]        the segment table (distances, intermediate frames)
  tune plan MESH ANIM... [--uniformity] [--evolution cubic] [--timing T] -o CHARACTER.json
  tune reduce ANIM [--tolerance X] -o OUT.md5anim   keyframe reduction (+ OUT.plan.json)
  tune check CHARACTER.json [--json]     validate + transition warnings (exit 0 clean, 2 warnings)
  tune plot MESH ANIM -o PLOT.svg        the paper's figures 9 and 10
                      ('guff tune help' lists every flag)

online commands (a running guffd; --server HOST:PORT, default 127.0.0.1:7777; --token T;
                 TLS: --tls-ca PEM [--tls-server-name NAME]; --timeout S for unary calls):
  spawn [--type soldier] [--x X --y Y --z Z] [--heading RAD] [--state S] [--json]   prints the id
  despawn ID
  event ID EVENT | event ID --state STATE | event ID --damage HITS
  snapshot [--json]   every character's state, sequence, frame, life, position
  watch [--fps N] [--format none|local|model|quantized|vertices|vertices16] [--ids 1,2]
        [--seconds S] [--json]   live view (or one JSON line per frame)
  load --clients C --characters N --fps F --seconds S [--watch K] [--format F] [--json]
                      load generator: frames/s, drops, errors, bytes/s, latency p50/p90/p99/max;
                      --watch K: each client watches K characters (spawned, or the server's)
  record [--fps N] [--format F] [--ids 1,2] [--seconds S] [--frames N] [--json] -o FILE
                      write one stream's frames (with the server's types) to a recording;
                      without --seconds/--frames it records until Ctrl-C
  replay FILE [--summary] [--json] [--realtime] [--strict]
                      read a recording back (offline): summary, or one JSON line per frame as
                      watch --json prints it; every pose is decoded

  help                this text

Exit codes: 0 success, 1 error (the message is on stderr).
)";

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2 || std::strcmp(argv[1], "help") == 0 || std::strcmp(argv[1], "--help") == 0 ||
      std::strcmp(argv[1], "-h") == 0) {
    std::fputs(kUsage, argc < 2 ? stderr : stdout);
    return argc < 2 ? 1 : 0;
  }
  const std::string command = argv[1];
  if (command == "inspect") return guff::cli::inspect_main(argc, argv, 2);
  if (command == "sample") return guff::cli::sample_main(argc, argv, 2);
  if (command == "tune") return guff::cli::tune_main(argc, argv, 2);
  if (command == "spawn") return guff::cli::spawn_main(argc, argv, 2);
  if (command == "despawn") return guff::cli::despawn_main(argc, argv, 2);
  if (command == "event") return guff::cli::event_main(argc, argv, 2);
  if (command == "snapshot") return guff::cli::snapshot_main(argc, argv, 2);
  if (command == "watch") return guff::cli::watch_main(argc, argv, 2);
  if (command == "load") return guff::cli::load_main(argc, argv, 2);
  if (command == "record") return guff::cli::record_main(argc, argv, 2);
  if (command == "replay") return guff::cli::replay_main(argc, argv, 2);
  std::fprintf(stderr, "guff: unknown command '%s' (try 'guff help')\n", command.c_str());
  return 1;
}
