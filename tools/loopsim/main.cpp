#include <iostream>

#include "commands.hpp"
#include "common/error.hpp"

int main(int argc, char** argv) {
  CLI::App app{"loopsim: dynamics of mechanisms with kinematic loops, from URDF with loop-closing joints"};
  app.require_subcommand(1);
  app.set_version_flag("--version", std::string("loopsim ") + LOOPSIM_VERSION);
  auto check = loopsim::cli::add_check(app);
  auto run = loopsim::cli::add_run(app);
  auto render = loopsim::cli::add_render(app);
  auto sweep = loopsim::cli::add_sweep(app);
  auto kc = loopsim::cli::add_kc(app);
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    // One line, in the shape of every other error (the command line has no file: "loopsim:0").
    if (e.get_exit_code() == 0) return app.exit(e);
    std::cerr << "loopsim:0: error: " << loopsim::SourceLocation::one_line(e.what()) << " (loopsim --help lists the options)\n";
    return loopsim::cli::kExitBadInput;
  }
  try {
    if (app.got_subcommand("check")) return check();
    if (app.got_subcommand("run")) return run();
    if (app.got_subcommand("render")) return render();
    if (app.got_subcommand("sweep")) return sweep();
    if (app.got_subcommand("kc")) return kc();
  } catch (const std::exception& e) {
    std::cerr << "loopsim:0: error: " << loopsim::SourceLocation::one_line(e.what()) << "\n";
    return loopsim::cli::kExitFailed;
  }
  return loopsim::cli::kExitOk;
}
