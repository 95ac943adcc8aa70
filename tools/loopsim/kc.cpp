// loopsim kc MODEL.urdf --axle front|rear [--events parallel,roll,steer] [--out DIR] ...
// The kinematics-and-compliance rig (vehicle/kc_rig.hpp) on one axle: prints the figures at the
// design position; with --out writes kc_AXLE_EVENT.csv per event, kc_AXLE.png (the channels
// against travel, roll and rack, in the layout of a K&C report) and kc_AXLE.json.
#include <algorithm>
#include <charconv>
#include <cmath>
#include <filesystem>
#include <iomanip>
#include <iostream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "commands.hpp"
#include "io/files.hpp"
#include "render/plot.hpp"
#include "render/png_io.hpp"
#include "vehicle/kc_rig.hpp"

namespace loopsim::cli {

namespace {

namespace fs = std::filesystem;

struct Options {
  std::string model, loops, out;
  std::vector<std::string> package_path;
  std::string events = "parallel,roll,steer";
  KcOptions kc;
};

std::string number(double x) {
  if (!std::isfinite(x)) return "";
  char buf[32];
  const auto r = std::to_chars(buf, buf + sizeof buf, x);
  return std::string(buf, r.ptr);
}

std::string table_csv(const KcTable& t) {
  std::string s;
  for (size_t c = 0; c < t.columns.size(); ++c) s += (c ? "," : "") + t.columns[c];
  s += "\n";
  for (const auto& row : t.rows) {
    for (size_t c = 0; c < row.size(); ++c) s += (c ? "," : "") + number(row[c]);
    s += "\n";
  }
  return s;
}

// The layout K&C reports use: a column per event (parallel, roll, steer), a row per channel, the
// left and right wheels as two series against the event's parameter (shared within a column).
void plot(const KcReport& rep, const std::string& model_name, const fs::path& path) {
  const std::vector<std::pair<std::string, std::string>> channels = {
      {"toe_deg", "toe [deg] (+ toe-in)"}, {"camber_deg", "camber [deg]"}, {"wheel_force_N", "pad force [N]"},
      {"half_track_change_m", "half-track change [m]"}};
  std::vector<render::Image> columns;
  for (const KcTable& t : rep.tables) {
    render::Figure f;
    f.title = model_name + ", " + rep.axle + " axle: " + t.event;
    f.width = 640;
    f.shared_x = true;
    const std::string x_label = t.event == "parallel" ? "wheel travel [m] (+ jounce)" : t.event == "roll" ? "roll angle [deg] (+ right side down)"
                                                                                                           : "rack travel [m]";
    for (const auto& [ch, label] : channels) {
      if (t.event == "steer" && ch != "toe_deg" && ch != "camber_deg") continue;
      render::Panel p;
      const bool steer_angle = t.event == "steer" && ch == "toe_deg";
      p.x.label = x_label;
      p.y.label = steer_angle ? "steer angle [deg] (+ left)" : label;
      const std::string col = steer_angle ? "steer_deg" : ch;
      p.series.push_back({"left", t.column(t.columns[0]), t.column("left_" + col)});
      p.series.push_back({"right", t.column(t.columns[0]), t.column("right_" + col)});
      f.panels.push_back(p);
    }
    columns.push_back(render::draw_figure(f));
  }
  if (columns.empty()) return;
  render::Image sheet;
  for (const render::Image& c : columns) {
    sheet.width += c.width;
    sheet.height = std::max(sheet.height, c.height);
  }
  sheet.rgba.assign(static_cast<size_t>(sheet.width) * sheet.height * 4, 255);
  int x0 = 0;
  for (const render::Image& c : columns) {
    for (int y = 0; y < c.height; ++y)
      std::copy_n(c.rgba.begin() + static_cast<std::ptrdiff_t>(y) * c.width * 4, c.width * 4,
                  sheet.rgba.begin() + (static_cast<std::ptrdiff_t>(y) * sheet.width + x0) * 4);
    x0 += c.width;
  }
  render::write_png(path.string(), sheet, 6);
}

int run(Options o) {
  Diagnostics diag;
  UrdfOptions uo;
  uo.package_path = o.package_path;
  uo.loops_file = o.loops;
  std::stringstream events(o.events);
  o.kc.events.clear();
  for (std::string e; std::getline(events, e, ',');) o.kc.events.push_back(e);
  KcReport rep;
  Model model;
  try {
    model = load_model(o.model, uo, diag);
    for (const auto& w : diag.warnings) std::cerr << w.str() << "\n";
    rep = run_kc(model, o.kc);
  } catch (const InputError& e) {
    std::cerr << e.what() << "\n";
    return kExitBadInput;
  } catch (const std::exception& e) {
    std::cerr << SourceLocation{o.model, 0}.prefix() << ": error: " << SourceLocation::one_line(e.what()) << "\n";
    return kExitFailed;
  }
  std::cout << "loopsim kc " << o.model << " --axle " << rep.axle << ": track " << rep.track << " m, wheelbase " << rep.wheelbase
            << " m\n";
  for (const KcFigure& f : rep.figures)
    std::cout << "  " << std::left << std::setw(44) << f.key << std::right << std::setw(14) << std::setprecision(5) << f.value << " "
              << std::left << std::setw(8) << f.unit << "  " << f.what << "\n";
  if (!o.out.empty()) {
    try {
      const fs::path dir(o.out);
      fs::create_directories(dir);
      nlohmann::ordered_json j;
      j["model"] = fs::absolute(o.model).lexically_normal().string();
      j["axle"] = rep.axle;
      j["track_m"] = rep.track;
      j["wheelbase_m"] = rep.wheelbase;
      for (const KcFigure& f : rep.figures) {
        j["figures"][f.key]["value"] = std::isfinite(f.value) ? nlohmann::ordered_json(f.value) : nlohmann::ordered_json();
        j["figures"][f.key]["unit"] = f.unit;
        j["figures"][f.key]["what"] = f.what;
      }
      for (const KcTable& t : rep.tables) {
        const fs::path csv = dir / ("kc_" + rep.axle + "_" + t.event + ".csv");
        write_file_atomic(csv.string(), table_csv(t));
        j["events"][t.event] = csv.filename().string();
      }
      plot(rep, model.name, dir / ("kc_" + rep.axle + ".png"));
      write_file_atomic((dir / ("kc_" + rep.axle + ".json")).string(), j.dump(2) + "\n");
      std::cout << "  written: " << (dir / ("kc_" + rep.axle + "_*.csv")).string() << ", kc_" << rep.axle << ".png, kc_" << rep.axle
                << ".json\n";
    } catch (const std::exception& e) {
      std::cerr << SourceLocation{o.out, 0}.prefix() << ": error: " << SourceLocation::one_line(e.what()) << "\n";
      return kExitFailed;
    }
  }
  return kExitOk;
}

}  // namespace

std::function<int()> add_kc(CLI::App& app) {
  auto o = std::make_shared<Options>();
  CLI::App* cmd = app.add_subcommand("kc", "Kinematics-and-compliance rig on one axle of a vehicle model (quasi-static)");
  cmd->add_option("model", o->model, "URDF file of the vehicle")->required();
  cmd->add_option("--axle", o->kc.axle, "front or rear")->required();
  cmd->add_option("--events", o->events, "Comma-separated: parallel, roll, steer (steer only where a driver steers the axle)");
  cmd->add_option("--out", o->out, "Folder for the CSV per event, the plot and kc_AXLE.json");
  cmd->add_option("--chassis", o->kc.chassis, "The link clamped to the rig (default: chassis)");
  cmd->add_option("--travel", o->kc.travel, "± parallel wheel travel, m (default 0.05)");
  cmd->add_option("--roll", o->kc.roll_deg, "± roll angle, degrees (default 3)");
  cmd->add_option("--rack", o->kc.rack, "± steering driver travel, m or rad (default 90 % of its joint limit)");
  cmd->add_option("--points", o->kc.points, "Points per event, odd (default 21)");
  cmd->add_option("--loops", o->loops, "Extended URDF loop sidecar");
  cmd->add_option("--package-path", o->package_path, "Folder searched for package:// URIs (repeatable)");
  return [o] { return run(*o); };
}

}  // namespace loopsim::cli
