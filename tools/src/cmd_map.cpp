// `viso map`: placeholder until its issue lands; says so clearly and fails.
#include <iostream>

#include "viso/tools/commands.h"

namespace viso::cli {

void register_map(CLI::App& app, ExitCode& rc) {
  auto* cmd = app.add_subcommand("map", "(not yet implemented)");
  cmd->allow_extras();
  cmd->callback([&rc]() {
    std::cerr << "viso map: not yet implemented in this version of VISO-F\n";
    rc.value = 2;
  });
}

}  // namespace viso::cli
