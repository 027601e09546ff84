// The -c/--set options of every command that reads the configuration, in one place.
#pragma once

#include "aero/app/config.hpp"

#include <CLI/CLI.hpp>

#include <string>
#include <vector>

namespace aero::app {

/// `-c FILE` (repeatable: later files override earlier ones key by key) and `--set KEY=VALUE`
/// (repeatable, applied after the files).
struct ConfigOptions {
  std::vector<std::string> files;
  std::vector<std::string> assignments;

  /// `scope` prefixes the help texts (e.g. "with --loop: "), empty for commands that always read a config.
  void add_to(CLI::App* sub, const std::string& scope = "") {
    sub->add_option("-c,--config", files,
                    scope + "TOML configuration file over the embedded default (repeatable: later files override "
                            "earlier ones key by key)")
        ->allow_extra_args(false);
    sub->add_option("--set", assignments, scope + "override one key, e.g. --set controller.gain=0.004 (repeatable)")
        ->type_name("SECTION.KEY=VALUE")
        ->take_all();
  }
  [[nodiscard]] bool empty() const { return files.empty() && assignments.empty(); }
  [[nodiscard]] Config load() const { return load_config(files, assignments); }
};

/// What every subcommand that reads the configuration has: its CLI11 node and -c/--set. The
/// derived command adds its own options in add_to and acts in run().
class ConfiguredCommand {
 public:
  [[nodiscard]] bool selected() const { return cmd_ != nullptr && *cmd_; }

 protected:
  ConfigOptions config_;
  CLI::App* cmd_{nullptr};
};

}  // namespace aero::app
