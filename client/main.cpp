// guff: the Guff command-line client.
#include "commands.h"

int main(int argc, char** argv) {
  CLI::App app("guff — networked character animation, command-line client", "guff");
  guff::cli::setup_root(app);
  app.footer(
      "'guff COMMAND --help' (or 'guff help COMMAND') lists a command's flags.\n"
      "Exit codes: 0 success, 1 error (the message is on stderr); tune check: 2 for warnings.");
  guff::cli::Command chosen;
  guff::cli::add_inspect(app, chosen);
  guff::cli::add_sample(app, chosen);
  guff::cli::add_tune(app, chosen);
  guff::cli::add_online(app, chosen);
  guff::cli::add_record(app, chosen);
  guff::cli::add_replay(app, chosen);
  return guff::cli::run(app, argc, argv, chosen);
}
