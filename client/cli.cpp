// client/cli.h.
#include "cli.h"

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <memory>

#include "guff/base/atomic_file.h"

namespace guff::cli {
namespace {

std::string format_bound(double v) {
  char buf[64];
  if (v == std::floor(v) && std::fabs(v) < 1e15) std::snprintf(buf, sizeof buf, "%.0f", v);
  else std::snprintf(buf, sizeof buf, "%g", v);
  return buf;
}

// "-o FILE", "--fps N", "--json", "MESH", "ANIM..." as a synopsis shows it.
std::string option_usage(const CLI::Option& opt) {
  if (opt.get_positional()) {
    std::string s = opt.get_name(true);
    if (opt.get_items_expected_max() > 1) s += "...";
    return s;
  }
  std::string s = opt.get_snames().empty() ? "--" + opt.get_lnames().front() : "-" + opt.get_snames().front();
  if (opt.get_type_size() > 0 && !opt.get_type_name().empty()) s += " " + opt.get_type_name();
  return s;
}

std::string command_path(const CLI::App& app) {
  std::string path;
  for (const CLI::App* a = &app; a != nullptr; a = a->get_parent())
    path = a->get_name() + (path.empty() ? "" : " " + path);
  return path;
}

std::vector<const CLI::App*> subcommands_of(const CLI::App& app) {
  std::vector<const CLI::App*> out;
  for (const CLI::App* s : app.get_subcommands([](const CLI::App* s) { return !s->get_name().empty(); }))
    out.push_back(s);
  return out;
}

// Appends `word` to `out`, wrapping at 100 columns with `indent` spaces on continuation lines.
void append_wrapped(std::string& out, size_t& column, const std::string& word, size_t indent) {
  if (column + 1 + word.size() > 100 && column > indent) {
    out += "\n" + std::string(indent, ' ');
    column = indent;
  } else if (column > 0 && out.back() != ' ') {
    out += ' ';
    ++column;
  }
  out += word;
  column += word.size();
}

std::string wrapped_synopsis(const std::string& lead, const CLI::App& app, size_t indent) {
  std::string out = lead;
  size_t column = lead.size();
  const std::string s = synopsis(app);
  // Keep "[--flag VALUE]" groups together when wrapping.
  size_t at = s.find(' ');
  append_wrapped(out, column, s.substr(0, at), indent);
  while (at != std::string::npos) {
    size_t next = s.find(' ', at + 1);
    std::string word = s.substr(at + 1, next == std::string::npos ? std::string::npos : next - at - 1);
    while (next != std::string::npos &&
           std::count(word.begin(), word.end(), '[') > std::count(word.begin(), word.end(), ']')) {
      const size_t after = s.find(' ', next + 1);
      word = s.substr(at + 1, after == std::string::npos ? std::string::npos : after - at - 1);
      next = after;
    }
    append_wrapped(out, column, word, indent);
    at = next;
  }
  return out;
}

// CLI11's layout, with our usage line (the synopsis) and our list of subcommands (each with its
// synopsis and description, under its group).
class Formatter : public CLI::Formatter {
 public:
  std::string make_usage(const CLI::App* app, std::string name) const override {
    if (app->get_parent() == nullptr && !subcommands_of(*app).empty()) return "usage: " + name + " COMMAND [ARGS...]\n";
    const std::string prefix = name.substr(0, name.size() - app->get_name().size());
    return wrapped_synopsis("usage: " + prefix, *app, 8) + "\n";
  }

  std::string make_subcommands(const CLI::App* app, CLI::AppFormatMode) const override {
    std::string out;
    std::vector<std::string> groups;
    for (const CLI::App* s : subcommands_of(*app))
      if (std::find(groups.begin(), groups.end(), s->get_group()) == groups.end()) groups.push_back(s->get_group());
    for (const std::string& g : groups) {
      out += "\n" + g + ":\n";
      for (const CLI::App* s : subcommands_of(*app)) {
        if (s->get_group() != g) continue;
        out += wrapped_synopsis("  ", *s, 6) + "\n";
        std::string d = s->get_description();
        size_t from = 0;
        while (from < d.size()) {
          const size_t eol = std::min(d.find('\n', from), d.size());
          const size_t text = std::min(d.find_first_not_of(' ', from), eol);  // our own indent, not the text's
          out += "      " + d.substr(text, eol - text) + "\n";
          from = eol + 1;
        }
      }
    }
    return out;
  }
};

// "ID" (a positional) rather than "fps" (--fps).
bool positional_name(const std::string& name) { return !name.empty() && name[0] >= 'A' && name[0] <= 'Z'; }

const CLI::App* deepest_parsed(const CLI::App& app) {
  const CLI::App* at = &app;
  while (!at->get_subcommands().empty()) at = at->get_subcommands().front();
  return at;
}

int report(const CLI::App& where, const std::string& message) {
  const std::string path = command_path(where);
  std::fprintf(stderr, "%s: %s\n(see '%s --help')\n", path.c_str(), message.c_str(), path.c_str());
  return 1;
}

// The first thing on the command line nobody took, as an error ("" when there is none).
std::string extras_error(const CLI::App& app, const CLI::App*& where) {
  for (const CLI::App* a = &app; a != nullptr;
       a = a->get_subcommands().empty() ? nullptr : a->get_subcommands().front()) {
    const auto extras = a->remaining(false);
    if (extras.empty()) continue;
    where = a;
    const std::string& x = extras.front();
    if (x.size() > 1 && x[0] == '-') return "unknown option " + x.substr(0, x.find('='));
    if (!subcommands_of(*a).empty()) return "unknown command '" + x + "'";
    return "unexpected argument '" + x + "'";
  }
  return {};
}

std::map<const CLI::Option*, std::string>& missing_messages() {
  static std::map<const CLI::Option*, std::string> messages;
  return messages;
}

// "-o FILE is required": the first required option of `app` not given.
std::string required_error(const CLI::App& app) {
  for (const CLI::Option* opt : app.get_options()) {
    if (!opt->get_required() || opt->count() > 0) continue;
    const auto it = missing_messages().find(opt);
    return it != missing_messages().end() ? it->second : option_usage(*opt) + " is required";
  }
  return {};
}

}  // namespace

std::optional<double> parse_number(const std::string& text, bool integer) {
  const char* first = text.data();
  const char* last = first + text.size();
  if (text.empty()) return std::nullopt;
  if (integer) {
    long long v = 0;
    const auto [end, ec] = std::from_chars(first, last, v);
    if (ec != std::errc() || end != last || std::llabs(v) > (1LL << 53)) return std::nullopt;
    return static_cast<double>(v);
  }
  double v = 0.0;
  const auto [end, ec] = std::from_chars(first, last, v);
  if (ec != std::errc() || end != last || !std::isfinite(v)) return std::nullopt;
  return v;
}

std::string range_text(const NumberSpec& spec) {
  return std::string("in ") + (spec.lo_open ? "(" : "[") + format_bound(spec.lo) + ", " + format_bound(spec.hi) +
         (spec.hi_open ? ")" : "]");
}

std::string check_number(const std::string& flag, const std::string& text, const NumberSpec& spec, double& out) {
  const auto v = parse_number(text, spec.integer);
  if (!v)
    return flag + " needs " +
           (!spec.needs.empty() ? spec.needs
            : spec.integer      ? "an integer"
                                : "a number") +
           ", got '" + text + "'";
  const bool low_ok = spec.lo_open ? *v > spec.lo : *v >= spec.lo;
  const bool high_ok = spec.hi_open ? *v < spec.hi : *v <= spec.hi;
  if (!low_ok || !high_ok)
    return flag + " must be " + (spec.must.empty() ? range_text(spec) : spec.must) + ", got " + text;
  out = *v;
  return {};
}

namespace {

// The option behind add_number and add_integer: checks the text against `spec` as it is read and
// hands the accepted value to `store`.
CLI::Option* add_checked(CLI::App& app, const std::string& name, const NumberSpec& spec, const std::string& help,
                         const std::string& type_name, std::function<void(double)> store) {
  const std::string flag = positional_name(name) ? name : "--" + name;
  return app
      .add_option_function<std::string>(
          flag,
          [flag, spec, store = std::move(store)](const std::string& text) {
            double v = 0.0;
            const std::string error = check_number(flag, text, spec, v);
            if (!error.empty()) throw CLI::ValidationError(error);
            store(v);
          },
          help + ", " + range_text(spec))
      ->type_name(type_name)
      ->take_last();
}

}  // namespace

CLI::Option* add_number(CLI::App& app, const std::string& name, double& out, const NumberSpec& spec,
                        const std::string& help, const std::string& type_name) {
  return add_checked(app, name, spec, help, type_name, [&out](double v) { out = v; });
}

CLI::Option* add_integer(CLI::App& app, const std::string& name, long long& out, NumberSpec spec,
                         const std::string& help, const std::string& type_name) {
  spec.integer = true;
  return add_checked(app, name, spec, help, type_name, [&out](double v) { out = static_cast<long long>(v); });
}

CLI::Option* add_text(CLI::App& app, const std::string& name, std::string& out, const std::string& help,
                      const std::string& type_name, std::function<std::string(const std::string&)> check) {
  return app
      .add_option_function<std::string>(
          name,
          [check, &out](const std::string& text) {
            if (check) {
              const std::string error = check(text);
              if (!error.empty()) throw CLI::ValidationError(error);
            }
            out = text;
          },
          help)
      ->type_name(type_name)
      ->take_last();
}

CLI::Option* add_json(CLI::App& app, bool& json, const std::string& help) { return app.add_flag("--json", json, help); }

CLI::Option* add_output(CLI::App& app, std::string& path, const std::string& help, const std::string& type_name,
                        bool required) {
  CLI::Option* o = add_text(app, "-o,--output", path, help, type_name);
  if (required) o->required();
  return o;
}

CLI::Option* add_fps(CLI::App& app, double& fps, const std::string& help) {
  return add_number(app, "fps", fps, {.lo = 0, .hi = 1000, .lo_open = true}, help);
}

CLI::Option* add_seconds(CLI::App& app, double& seconds, const std::string& help) {
  return add_number(app, "seconds", seconds,
                    {.lo = 0, .hi = 1e7, .lo_open = true, .must = "a positive number of seconds"}, help, "S");
}

CLI::Option* when_missing(CLI::Option* opt, std::string message) {
  missing_messages()[opt] = std::move(message);
  return opt;
}

CLI::App* add_command(CLI::App& parent, const std::string& name, const std::string& description,
                      const std::string& group) {
  CLI::App* sub = parent.add_subcommand(name, description);
  sub->group(group);
  return sub;
}

CLI::App* add_command(CLI::App& parent, const std::string& name, const std::string& description,
                      const std::string& group, Command& chosen, Command run) {
  CLI::App* sub = add_command(parent, name, description, group);
  sub->callback([&chosen, run = std::move(run)] { chosen = run; });
  return sub;
}

std::string synopsis(const CLI::App& app) {
  std::string s = app.get_name();
  const auto subs = subcommands_of(app);
  if (!subs.empty()) {
    std::string names;
    for (const CLI::App* sub : subs) names += (names.empty() ? "" : "|") + sub->get_name();
    return s + " " + names + " ...";
  }
  for (const CLI::Option* opt : app.get_options([](const CLI::Option* o) { return o->get_positional(); })) {
    const std::string u = option_usage(*opt);
    s += " " + (opt->get_required() ? u : "[" + u + "]");
  }
  // Options of their own help group (but "Connection", which the online commands' group names)
  // show as "[PLAN FLAGS]", once.
  std::vector<std::string> groups;
  for (const CLI::Option* opt : app.get_options([](const CLI::Option* o) { return o->nonpositional(); })) {
    const std::string& g = opt->get_group();
    if (opt == app.get_help_ptr() || g == "Connection" || g.empty()) continue;
    if (g != "Options") {
      if (std::find(groups.begin(), groups.end(), g) != groups.end()) continue;
      groups.push_back(g);
      std::string upper = g;
      for (char& c : upper) c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
      s += " [" + upper + "]";
      continue;
    }
    const std::string u = option_usage(*opt);
    s += " " + (opt->get_required() ? u : "[" + u + "]");
  }
  return s;
}

void setup_root(CLI::App& app) {
  app.formatter(std::make_shared<Formatter>());
  app.allow_extras();
  app.set_help_flag("-h,--help", "this help");
}

int fail(const std::string& command, const std::string& message) {
  std::fprintf(stderr, "%s: %s\n", command.c_str(), message.c_str());
  return 1;
}

std::string does_not_fit(const Error& clip_error, const std::string& mesh_path) {
  Error e = clip_error;
  e.message = "does not fit " + mesh_path + ": " + e.message;
  return e.to_string();
}

bool write_file(const std::string& command, const std::string& path, const std::string& text) {
  // Replaced whole or not at all: a crash never leaves a cut file (guff/base/atomic_file.h).
  if (auto written = write_file_atomic(path, text); !written.ok()) {
    std::fprintf(stderr, "%s: %s\n", command.c_str(), written.error().to_string().c_str());
    return false;
  }
  return true;
}

int run(CLI::App& app, int argc, char** argv, Command& chosen) {
  std::vector<std::string> args(argv + 1, argv + argc);
  if (args.empty()) {
    std::fputs(app.help().c_str(), stderr);
    return 1;
  }
  // "guff help [COMMAND...]" and "guff tune help" are spelt "guff [COMMAND...] --help".
  const CLI::App* at = &app;
  for (size_t i = 0; i < args.size(); ++i) {
    if (args[i] == "help" && !subcommands_of(*at).empty()) {
      args.erase(args.begin() + static_cast<std::ptrdiff_t>(i));
      args.emplace_back("--help");
      break;
    }
    const auto subs = subcommands_of(*at);
    const auto it = std::find_if(subs.begin(), subs.end(), [&](const CLI::App* s) { return s->get_name() == args[i]; });
    if (it == subs.end()) break;
    at = *it;
  }
  std::reverse(args.begin(), args.end());  // CLI11 reads the vector from the back
  try {
    app.parse(args);
  } catch (const CLI::CallForHelp&) {
    const CLI::App* leaf = deepest_parsed(app);
    const CLI::App* parent = leaf->get_parent();
    std::fputs(leaf->help(parent ? command_path(*parent) : "").c_str(), stdout);
    return 0;
  } catch (const CLI::RequiredError& e) {
    const CLI::App* leaf = deepest_parsed(app);
    const std::string message = required_error(*leaf);
    return report(*leaf, message.empty() ? e.what() : message);
  } catch (const CLI::ParseError& e) {
    return report(*deepest_parsed(app), e.what());
  }
  const CLI::App* where = nullptr;
  if (const std::string extra = extras_error(app, where); !extra.empty()) return report(*where, extra);
  const CLI::App* leaf = deepest_parsed(app);
  if (!subcommands_of(*leaf).empty() || !chosen) {
    const CLI::App* parent = leaf->get_parent();
    std::fputs(leaf->help(parent ? command_path(*parent) : "").c_str(), stderr);
    return 1;
  }
  return chosen();
}

}  // namespace guff::cli
