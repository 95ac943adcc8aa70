// Hostile and unlucky use of the command line (issue 12): inputs that used to crash or never end,
// names and paths that broke files or escaped their folder, and faults during a run — a file that
// cannot grow, a second run on the same folder, SIGINT, SIGTERM and SIGKILL. Each case checks what
// the user is left with: one error line and the exit code, and a folder whose files are whole.
#include <gtest/gtest.h>

#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>
#include <regex>
#include <sstream>
#include <thread>

#include "common/text.hpp"
#include "io/csv_outputs.hpp"
#include "io/files.hpp"
#include "parse/resource_path.hpp"
#include "parse/scene_yaml.hpp"
#include "test_util.hpp"

namespace loopsim {
namespace {

namespace fs = std::filesystem;
using test::CliRun;
using test::run_cli;

std::string read(const fs::path& p) { return test::read_text(p); }

size_t count_lines(const std::string& s) { return static_cast<size_t>(std::count(s.begin(), s.end(), '\n')); }

// The shape every error has: one line FILE:LINE: error: MESSAGE, nothing else on stderr.
void expect_one_error_line(const CliRun& r, const std::string& prefix, const std::string& needle) {
  EXPECT_EQ(count_lines(r.err), 1u) << r.err;
  EXPECT_EQ(r.err.rfind(prefix, 0), 0u) << r.err;
  EXPECT_TRUE(std::regex_search(r.err, std::regex("^[^\n]*:[0-9]+: error: "))) << r.err;
  EXPECT_NE(r.err.find(needle), std::string::npos) << r.err;
}

// A scene file in `dir` around `model` (absolute), with `more` appended.
fs::path write_scene(const fs::path& dir, const std::string& name, const std::string& model, const std::string& more = "") {
  fs::create_directories(dir);
  const fs::path p = dir / name;
  std::ofstream(p) << "model: " << model << "\nduration: 1\n" << more;
  return p;
}

const std::string kArm =
    "<inertial><mass value=\"1\"/><inertia ixx=\"0.1\" ixy=\"0\" ixz=\"0\" iyy=\"0.1\" iyz=\"0\" izz=\"0.1\"/></inertial>";

// A pendulum whose arm link and joint carry the given name text and axis, as XML attribute text.
std::string pendulum_urdf(const std::string& link, const std::string& joint, const std::string& axis = "0 1 0",
                          const std::string& visual = "") {
  return "<?xml version=\"1.0\"?>\n<robot name=\"p\">\n  <link name=\"base\"/>\n  <link name=\"" + link + "\">" + kArm + visual +
         "</link>\n  <joint name=\"" + joint + "\" type=\"continuous\"><parent link=\"base\"/><child link=\"" + link +
         "\"/><origin xyz=\"0 0 0\"/><axis xyz=\"" + axis + "\"/></joint>\n</robot>\n";
}

// run_cli under `timeout 20`: a regression that blocks (a FIFO in open) fails instead of hanging.
CliRun run_with_timeout(const std::string& args) {
  const fs::path err = fs::temp_directory_path() / ("loopsim_timeout_" + std::to_string(::getpid()) + ".err");
  CliRun r;
  FILE* p = ::popen(("timeout 20 " + std::string(LOOPSIM_EXE) + " " + args + " 2>" + err.string()).c_str(), "r");
  char buf[4096];
  for (size_t n; (n = std::fread(buf, 1, sizeof buf, p)) > 0;) r.out.append(buf, n);
  const int st = ::pclose(p);
  r.status = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
  r.err = read(err);
  fs::remove(err);
  return r;
}

// ---------------------------------------------------------------------------------------------
// A process of the loopsim executable in the background, for the fault tests.

struct Child {
  pid_t pid = -1;
  fs::path out, err;
};

// Starts loopsim with `args`; stdout and stderr to files. `file_size_limit` > 0: RLIMIT_FSIZE in the
// child with SIGXFSZ ignored, so that a write past it fails with EFBIG as on a full disk.
Child start(const std::vector<std::string>& args, const fs::path& logs, long file_size_limit = 0) {
  Child c;
  c.out = logs / "stdout.txt";
  c.err = logs / "stderr.txt";
  fs::create_directories(logs);
  std::vector<std::string> all{LOOPSIM_EXE};
  all.insert(all.end(), args.begin(), args.end());
  c.pid = ::fork();
  if (c.pid == 0) {
    const int o = ::open(c.out.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    const int e = ::open(c.err.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    ::dup2(o, 1);
    ::dup2(e, 2);
    if (file_size_limit > 0) {
      ::signal(SIGXFSZ, SIG_IGN);
      const rlimit lim{static_cast<rlim_t>(file_size_limit), static_cast<rlim_t>(file_size_limit)};
      ::setrlimit(RLIMIT_FSIZE, &lim);
    }
    std::vector<char*> argv;
    for (auto& a : all) argv.push_back(a.data());
    argv.push_back(nullptr);
    ::execv(argv[0], argv.data());
    ::_exit(127);
  }
  return c;
}

// The exit code, or 128 + the signal that ended it (as a shell reports it).
int wait_for(const Child& c) {
  int st = 0;
  ::waitpid(c.pid, &st, 0);
  return WIFEXITED(st) ? WEXITSTATUS(st) : WIFSIGNALED(st) ? 128 + WTERMSIG(st) : -1;
}

// Waits (up to 60 s) until `file` holds at least `lines` lines.
bool wait_for_lines(const fs::path& file, size_t lines) {
  for (int i = 0; i < 6000; ++i) {
    if (count_lines(read(file)) >= lines) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  return false;
}

// Every line of a CSV whole: a header and rows with as many fields, each a finite number.
void expect_whole_csv(const fs::path& file) {
  std::ifstream in(file);
  std::string line;
  ASSERT_TRUE(std::getline(in, line)) << file;
  const size_t columns = csv_split(line).size();
  const std::string text = read(file);
  ASSERT_FALSE(text.empty());
  EXPECT_EQ(text.back(), '\n') << file << ": the last row is cut";
  long rows = 0;
  while (std::getline(in, line)) {
    const auto fields = csv_split(line);
    ASSERT_EQ(fields.size(), columns) << file << " row " << rows + 1 << ": " << line;
    for (const auto& f : fields) {
      char* end = nullptr;
      const double x = std::strtod(f.c_str(), &end);
      ASSERT_TRUE(end != f.c_str() && *end == '\0' && std::isfinite(x)) << file << ": '" << f << "'";
    }
    ++rows;
  }
  EXPECT_GT(rows, 0) << file;
}

// A PNG file that was written to its end (the IEND chunk and its CRC).
bool whole_png(const fs::path& p) {
  const std::string s = read(p);
  static const std::string iend("\0\0\0\0IEND\xae\x42\x60\x82", 12);
  return s.size() > 20 && s.compare(0, 4, "\x89PNG") == 0 && s.compare(s.size() - 12, 12, iend) == 0;
}

// ---------------------------------------------------------------------------------------------
// Crashes and hangs

TEST(Hostile, ModelWithNoMovingBodyIsOneErrorLineForCheckAndRun) {
  // Every link welded to the ground: `check` exited 0 and `run` crashed (SIGSEGV) in initial_state.
  const fs::path dir = test::fresh_dir("welded");
  fs::create_directories(dir);
  std::ofstream(dir / "welded.urdf") << "<?xml version=\"1.0\"?>\n<robot name=\"w\">\n  <link name=\"base\"/>\n  <link name=\"arm\">"
                                     << kArm << "</link>\n  <joint name=\"weld\" type=\"fixed\"><parent link=\"base\"/>"
                                     << "<child link=\"arm\"/></joint>\n</robot>\n";
  // check: a well-defined result (no bodies, no rows, DOF 0) that says so.
  const CliRun c = run_cli("check " + (dir / "welded.urdf").string());
  EXPECT_EQ(c.status, 0) << c.err;
  EXPECT_NE(c.out.find("0 bodies"), std::string::npos) << c.out;
  EXPECT_NE(c.out.find("D.O.F. (rank of Phi_q) = 0 - 0 = 0"), std::string::npos) << c.out;
  EXPECT_NE(c.out.find("no moving body"), std::string::npos) << c.out;
  // run: nothing to simulate, one error line at the scene's model key.
  const fs::path scene = write_scene(dir, "welded.yaml", (dir / "welded.urdf").string());
  const CliRun r = run_cli("run " + scene.string() + " --out " + (dir / "out").string());
  EXPECT_EQ(r.status, 2);
  EXPECT_EQ(r.out, "");
  expect_one_error_line(r, scene.string() + ":1: error: ", "has no moving body");
  fs::remove_all(dir);
}

TEST(Hostile, ValuesThatCanNeverFinishAreRefusedUpFrontNamingTheLimit) {
  // Each of these ran forever (or wrote ~10 MB/s forever); now each is refused before the run, in
  // well under a second, and the limit can be raised.
  const fs::path dir = test::fresh_dir("limits");
  const std::string pendulum = test::models("examples/pendulum.yaml"), out = " --out " + (dir / "out").string();
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"--set solver.integrator=rk4 --set solver.step=1e-300", "above limits.max_steps"},
      {"--set solver.integrator=implicit --set solver.step=1e-300", "above limits.max_steps"},
      {"--set solver.max_step=1e-300", "above limits.max_steps"},
      {"--set outputs.every=1e-300", "above limits.max_rows"},
      // Without the renderer, refused as well: render.enabled is bad input there.
      {"--set render.enabled=true --set render.fps=1e9", test::kRenderBuilt ? "above limits.max_frames" : "rendering is not built"},
  };
  for (const auto& [sets, needle] : cases) {
    const auto t0 = std::chrono::steady_clock::now();
    const CliRun r = run_cli("run " + pendulum + out + " " + sets);
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    EXPECT_EQ(r.status, 2) << sets;
    EXPECT_EQ(r.out, "") << sets;
    expect_one_error_line(r, "--set:0: error: ", needle);
    EXPECT_LT(seconds, 10.0) << sets;  // refused, not run: a generous bound for a loaded CI machine
    EXPECT_FALSE(fs::exists(dir / "out")) << sets;
  }
  // In the file, the error is at the key's line.
  const fs::path scene = write_scene(dir, "tiny.yaml", test::models("examples/pendulum.urdf"), "solver:\n  integrator: rk4\n  step: 1.0e-300\n");
  const CliRun f = run_cli("run " + scene.string() + out);
  EXPECT_EQ(f.status, 2);
  expect_one_error_line(f, scene.string() + ":5: error: ", "limits.max_steps");
  // Overridable: 1001 rows at every = 1 ms over 1 s are refused below 1001 and run at 1001.
  const CliRun low = run_cli("run " + pendulum + out + " --quiet --set duration=1 --set outputs.every=1e-3 --set limits.max_rows=1000");
  EXPECT_EQ(low.status, 2) << low.err;
  const CliRun ok = run_cli("run " + pendulum + out + " --quiet --set duration=1 --set outputs.every=1e-3 --set limits.max_rows=1001");
  EXPECT_EQ(ok.status, 0) << ok.err;
  EXPECT_EQ(count_lines(read(dir / "out" / "joints.csv")), 1002u);
  // Re-rendering the run's folder is bounded the same way.
  const CliRun render = run_cli("render " + (dir / "out").string() + " --fps 1e9");
  EXPECT_EQ(render.status, 2);
  EXPECT_EQ(render.out, "");
  if (test::kRenderBuilt)
    expect_one_error_line(render, "--fps:0: error: ", "above limits.max_frames");
  else
    expect_one_error_line(render, (dir / "out").string() + ":0: error: ", "rendering is not built");
  EXPECT_FALSE(fs::exists(dir / "out" / "frames"));
  fs::remove_all(dir);
}

TEST(Hostile, YamlAliasBombIsRefusedWithoutExpanding) {
  // 11 levels of ten aliases each: 10^11 nodes when expanded (it grew by ~50 MB/s under render:).
  const fs::path dir = test::fresh_dir("laughs");
  fs::create_directories(dir);
  std::ostringstream y;
  y << "model: " << test::models("examples/pendulum.urdf") << "\nduration: 1\nrender:\n  enabled: false\n  a0: &a0 [x, x, x, x, x, x, x, x, x, x]\n";
  for (int i = 1; i <= 11; ++i) {
    y << "  a" << i << ": &a" << i << " [";
    for (int k = 0; k < 10; ++k) y << (k ? ", " : "") << "*a" << i - 1;
    y << "]\n";
  }
  std::ofstream(dir / "laughs.yaml") << y.str();
  const CliRun r = run_cli("run " + (dir / "laughs.yaml").string() + " --out " + (dir / "out").string());
  EXPECT_EQ(r.status, 2);
  EXPECT_EQ(r.out, "");
  expect_one_error_line(r, (dir / "laughs.yaml").string() + ":", "expands to more than");
  fs::remove_all(dir);
}

TEST(Hostile, OnlyRegularFilesAreOpened) {
  // A FIFO blocked in open(); a symlink loop read as "no such file", a symlink to a folder as
  // malformed XML.
  const fs::path dir = test::fresh_dir("special");
  fs::create_directories(dir);
  ASSERT_EQ(::mkfifo((dir / "fifo.urdf").c_str(), 0644), 0);
  ASSERT_EQ(::mkfifo((dir / "fifo.yaml").c_str(), 0644), 0);
  fs::create_symlink(dir / "loop_b.urdf", dir / "loop_a.urdf");
  fs::create_symlink(dir / "loop_a.urdf", dir / "loop_b.urdf");
  fs::create_directories(dir / "folder");
  fs::create_symlink(dir / "folder", dir / "folder.urdf");
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"check " + (dir / "fifo.urdf").string(), "not a regular file"},
      {"run " + (dir / "fifo.yaml").string(), "not a regular file"},
      {"run " + write_scene(dir, "fifo_model.yaml", (dir / "fifo.urdf").string()).string(), "not a regular file"},
      {"check /dev/zero", "not a regular file"},
      {"check " + (dir / "loop_a.urdf").string(), "symlink loop"},
      {"check " + (dir / "folder.urdf").string(), "is a directory"},
  };
  for (const auto& [args, needle] : cases) {
    const CliRun r = run_with_timeout(args);
    EXPECT_EQ(r.status, 2) << args;
    EXPECT_EQ(r.out.find("loopsim"), std::string::npos) << args;
    EXPECT_EQ(count_lines(r.err), 1u) << args << ": " << r.err;
    EXPECT_NE(r.err.find(":0: error: "), std::string::npos) << r.err;
    EXPECT_NE(r.err.find(needle), std::string::npos) << args << ": " << r.err;
  }
  fs::remove_all(dir);
}

TEST(Hostile, HugeAxisIsNormalisedWithoutOverflowAndNothingNonFiniteIsWritten) {
  // |(-1e308, 0, 1e308)| overflows to inf: the axis became 0, passed the zero-axis check and -nan
  // was written to joints.csv. It is the direction (-1, 0, 1)/sqrt(2).
  Diagnostics d;
  const Model m = test::build(pendulum_urdf("arm", "pivot", "-1e308 0 1e308"), d);
  const Joint& j = m.joints[m.find_joint("pivot")];
  EXPECT_NEAR(j.axis.x(), -std::sqrt(0.5), 1e-15);  // a unit vector to rounding
  EXPECT_NEAR(j.axis.z(), std::sqrt(0.5), 1e-15);
  const fs::path dir = test::fresh_dir("axis");
  fs::create_directories(dir);
  std::ofstream(dir / "p.urdf") << pendulum_urdf("arm", "pivot", "-1e308 0 1e308");
  const fs::path scene = write_scene(dir, "p.yaml", (dir / "p.urdf").string(),
                                     "initial: {joints: {pivot: {velocity: 1.0}}}\noutputs: {bodies: all, joints: all}\n");
  const CliRun r = run_cli("run " + scene.string() + " --quiet --out " + (dir / "out").string());
  EXPECT_EQ(r.status, 0) << r.err;
  expect_whole_csv(dir / "out" / "joints.csv");
  expect_whole_csv(dir / "out" / "bodies.csv");
  fs::remove_all(dir);
}

TEST(Hostile, ANonFiniteValueIsNeverWrittenTheRowStopsTheRun) {
  const fs::path dir = test::fresh_dir("nan_row");
  fs::create_directories(dir);
  {
    CsvFile f((dir / "x.csv").string());
    f.header({"t", "a.q"});
    f.row({0.0, 1.0});
    try {
      f.row({0.5, std::nan("")});
      ADD_FAILURE() << "a NaN was written";
    } catch (const OutputError& e) {
      EXPECT_NE(std::string(e.what()).find("t = 0.5 s: a.q is not finite"), std::string::npos) << e.what();
    }
  }
  EXPECT_EQ(read(dir / "x.csv"), "t,a.q\n0,1\n");
  fs::remove_all(dir);
}

// Rows are written in whole batches: the header at once; rows when 64 kB have gathered (or 0.1 s
// has passed), on flush() and when the file goes (destructor or close) — every byte on disk is in
// whole rows at each of those points.
TEST(Files, CsvRowsGoOutInWholeBatches) {
  const fs::path dir = test::fresh_dir("batches");
  fs::create_directories(dir);
  const fs::path file = dir / "x.csv";
  const auto whole = [&] {
    const std::string text = read(file);
    return !text.empty() && text.back() == '\n';
  };
  {
    CsvFile f(file.string());
    f.header({"t", "a.q"});
    EXPECT_EQ(read(file), "t,a.q\n");
    // 4 000 rows of ~27 bytes pass 64 kB: at least one batch is out before the end, in whole rows.
    for (int k = 0; k < 4000; ++k) f.row({0.001 * k, 1.0 / 3.0 + k});
    EXPECT_GT(fs::file_size(file), 65536u);
    EXPECT_TRUE(whole());
    f.flush();
    const std::string flushed = read(file);
    EXPECT_EQ(std::count(flushed.begin(), flushed.end(), '\n'), 4001);
    f.row({4.0, 2.0});
  }  // the destructor writes the last row
  const std::string text = read(file);
  EXPECT_EQ(std::count(text.begin(), text.end(), '\n'), 4002);
  EXPECT_EQ(text.substr(text.size() - 4), "4,2\n");
  fs::remove_all(dir);
}

// ---------------------------------------------------------------------------------------------
// Names and messages

// A J-turn of 0.01 s (--set duration=0.01: two channel rows at outputs.every 0.01) used to end in
// "loopsim:0: error: step_response_metrics: needs at least 3 samples" with exit 1. A short run is
// a valid run: its ISO 7401 figures are null with the reason.
TEST(Hostile, RunTooShortForItsMetricsSucceedsWithTheReason) {
  const fs::path dir = test::fresh_dir("short_jturn");
  // (The scene renders; without the renderer the run goes without its frames.)
  const CliRun r = run_cli("run " + test::models("scenes/jturn.yaml") + " --quiet --out " + (dir / "out").string() + " --set duration=0.01" +
                           (test::kRenderBuilt ? "" : " --set render.enabled=false"));
  ASSERT_EQ(r.status, 0) << r.err;
  const auto j = nlohmann::json::parse(read(dir / "out" / "summary.json"));
  EXPECT_EQ(j["status"], "ok");
  EXPECT_TRUE(j["iso7401"]["yaw_rate_deg_s"]["steady_state"].is_null());
  EXPECT_EQ(j["iso7401"]["yaw_rate_deg_s"]["note"], "the record has 2 samples; the metrics need at least 3");
  fs::remove_all(dir);
}

// A loopsim built without the renderer (LOOPSIM_WITH_RENDER=OFF): a scene that renders is one
// bad-input line at its render block, exit 2, before any output; the same scene without its frames
// runs; `loopsim render` is one such line too.
TEST(Hostile, WithoutTheRendererFramesAreBadInputAtTheRenderBlock) {
  if (test::kRenderBuilt) GTEST_SKIP() << "this loopsim has the renderer (the message of a build without it is not reachable)";
  const fs::path dir = test::fresh_dir("no_render");
  const std::string scene = test::models("scenes/jturn.yaml");
  const int render_line = test::line_of(read(scene), "\nrender:") + 1;
  const CliRun r = run_cli("run " + scene + " --out " + (dir / "out").string() + " --set duration=0.01");
  EXPECT_EQ(r.status, 2) << r.err;
  EXPECT_EQ(r.out, "");
  expect_one_error_line(r, scene + ":" + std::to_string(render_line) + ": error: ",
                        "rendering is not built into this loopsim (configure with LOOPSIM_WITH_RENDER=ON; needs libosmesa6-dev, "
                        "libassimp-dev, libmeshoptimizer-dev)");
  EXPECT_FALSE(fs::exists(dir / "out"));
  const CliRun ok = run_cli("run " + scene + " --quiet --out " + (dir / "out").string() + " --set duration=0.01 --set render.enabled=false");
  ASSERT_EQ(ok.status, 0) << ok.err;
  const CliRun again = run_cli("render " + (dir / "out").string());
  EXPECT_EQ(again.status, 2);
  EXPECT_EQ(again.out, "");
  expect_one_error_line(again, (dir / "out").string() + ":0: error: ", "rendering is not built into this loopsim");
  fs::remove_all(dir);
}

// Mesh files assimp cannot read (a face naming vertices the file does not have, an empty file:
// cases of assimp's own invalid test models) are bad input at the link that names them: exit 2,
// one line with the URDF's line and the file, before the run and before any frame.
TEST(Hostile, AnUnreadableMeshIsBadInputAtItsLink) {
  if (!test::kRenderBuilt) GTEST_SKIP() << "this loopsim has no renderer (a mesh is not read without frames)";
  const fs::path dir = test::fresh_dir("bad_mesh");
  fs::create_directories(dir);
  const std::vector<std::pair<std::string, std::string>> meshes = {
      {"face.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n"}, {"empty.obj", ""}};
  for (const auto& [file, text] : meshes) {
    std::ofstream(dir / file) << text;
    std::ofstream(dir / "m.urdf") << pendulum_urdf("arm", "pivot", "0 1 0",
                                                   "<visual><geometry><mesh filename=\"" + file + "\"/></geometry></visual>");
    const fs::path scene = write_scene(dir, "m.yaml", (dir / "m.urdf").string(),
                                       "render: {enabled: true, fps: 10, width: 64, height: 48}\n");
    const fs::path out = dir / ("out_" + file);
    const CliRun r = run_cli("run " + scene.string() + " --quiet --out " + out.string() + " --set duration=0.1");
    EXPECT_EQ(r.status, 2) << file << ": " << r.err;
    expect_one_error_line(r, (dir / "m.urdf").string() + ":4: error: ", "link 'arm': its visual mesh (" + file + ") cannot be read: ");
    EXPECT_FALSE(fs::exists(out / "frames" / "frame_000000.png")) << file;
  }
  fs::remove_all(dir);
}

TEST(Hostile, NamesWithCommasAndQuotesAreQuotedInCsvHeaders) {
  const fs::path dir = test::fresh_dir("comma");
  fs::create_directories(dir);
  std::ofstream(dir / "p.urdf") << pendulum_urdf("arm,&quot;left&quot;", "pivot,1");
  const fs::path scene = write_scene(dir, "p.yaml", (dir / "p.urdf").string(), "outputs: {bodies: all, joints: all}\n");
  const CliRun r = run_cli("run " + scene.string() + " --quiet --out " + (dir / "out").string() + " --set duration=0.1");
  ASSERT_EQ(r.status, 0) << r.err;
  const std::string joints = read(dir / "out" / "joints.csv");
  EXPECT_EQ(joints.substr(0, joints.find('\n')), "t,\"pivot,1.q\",\"pivot,1.qd\"");
  EXPECT_EQ(csv_split("t,\"pivot,1.q\",\"a \"\"b\"\"\""), (std::vector<std::string>{"t", "pivot,1.q", "a \"b\""}));
  expect_whole_csv(dir / "out" / "joints.csv");  // as many fields in the header as in every row
  expect_whole_csv(dir / "out" / "bodies.csv");
  fs::remove_all(dir);
}

TEST(Hostile, ControlCharactersAndInvalidUtf8InNamesAreRefusedAtTheirLine) {
  const fs::path dir = test::fresh_dir("names");
  fs::create_directories(dir);
  const std::vector<std::pair<std::string, std::string>> cases = {
      {pendulum_urdf("arm&#10;x", "pivot"), "control character \\x0a"},
      {pendulum_urdf("arm", "piv&#9;ot"), "control character \\x09"},
      {pendulum_urdf("arm\xff", "pivot"), "not valid UTF-8"},
      {pendulum_urdf("arm\xc0\xaf", "pivot"), "not valid UTF-8"},  // an overlong '/'
  };
  for (const auto& [xml, needle] : cases) {
    std::ofstream(dir / "n.urdf") << xml;
    const CliRun r = run_cli("check " + (dir / "n.urdf").string());
    EXPECT_EQ(r.status, 2) << needle;
    EXPECT_EQ(r.out, "");
    expect_one_error_line(r, (dir / "n.urdf").string() + ":", needle);
    // The arm link is on line 4 of the document, the joint on line 5.
    EXPECT_TRUE(r.err.find("n.urdf:4: error: ") != std::string::npos || r.err.find("n.urdf:5: error: ") != std::string::npos) << r.err;
  }
  EXPECT_EQ(text_problem("crank_pivot"), "");
  EXPECT_EQ(text_problem("Gelenk_\xc3\xa4"), "");  // UTF-8 is fine
  // In a scene: a point name with a newline, a model path with a NUL (it cut the message).
  std::ofstream(dir / "ok.urdf") << pendulum_urdf("arm", "pivot");
  const fs::path s1 = write_scene(dir, "s1.yaml", (dir / "ok.urdf").string(), "outputs:\n  points:\n    \"a\\nb\": {link: arm}\n");
  const CliRun r1 = run_cli("run " + s1.string() + " --out " + (dir / "out").string());
  EXPECT_EQ(r1.status, 2);
  expect_one_error_line(r1, s1.string() + ":5: error: ", "control character \\x0a");
  fs::create_directories(dir / "s2");
  std::ofstream(dir / "s2" / "s2.yaml") << "model: \"ok\\0.urdf\"\nduration: 1\n";
  const CliRun r2 = run_cli("run " + (dir / "s2" / "s2.yaml").string() + " --out " + (dir / "out").string());
  EXPECT_EQ(r2.status, 2);
  expect_one_error_line(r2, (dir / "s2" / "s2.yaml").string() + ":1: error: ", "control character \\x00");
  fs::remove_all(dir);
}

TEST(Hostile, EveryErrorIsOneLineWithALineNumberAndNothingOnStdout) {
  const std::string pendulum = test::models("examples/pendulum.yaml");
  // --set errors and missing files had no line; command-line parse errors took two lines.
  const CliRun set = run_cli("run " + pendulum + " --set solver.tolerence=1");
  EXPECT_EQ(set.status, 2);
  EXPECT_EQ(set.out, "");
  expect_one_error_line(set, "--set:0: error: ", "unknown key 'solver.tolerence'");
  const CliRun missing = run_cli("run /nonexistent/scene.yaml");
  EXPECT_EQ(missing.status, 2);
  expect_one_error_line(missing, "/nonexistent/scene.yaml:0: error: ", "no such file");
  for (const std::string args : {"run", "run a.yaml --bogus", "frobnicate", "check a b c"}) {
    const CliRun r = run_cli(args);
    EXPECT_EQ(r.status, 2) << args;
    EXPECT_EQ(r.out, "") << args;
    expect_one_error_line(r, "loopsim:0: error: ", "");
  }
  // Messages echoing text keep it on one line.
  EXPECT_EQ(InputError({"a\nb.yaml", 3}, "name 'x\ny'").what(), std::string("a\\nb.yaml:3: error: name 'x\\ny'"));
}

// ---------------------------------------------------------------------------------------------
// Paths and commands

TEST(Hostile, PackagePathsStayInsideTheirPackage) {
  // package://NAME/../../../etc/passwd resolved whenever a folder NAME was among the model's
  // ancestors, and `check` told whether the file existed.
  const std::string pkg = test::data("packages");
  EXPECT_THROW(resolve_resource("package://testpkg/../../../../../etc/passwd", pkg, {pkg}), std::invalid_argument);
  EXPECT_THROW(resolve_resource("package://testpkg/meshes/../../x", pkg, {pkg}), std::invalid_argument);
  EXPECT_THROW(resolve_resource("package://../etc/passwd", pkg, {pkg}), std::invalid_argument);
  const fs::path dir = test::fresh_dir("pkg");
  fs::create_directories(dir / "robot" / "urdf");
  const std::string visual = "<visual><geometry><mesh filename=\"package://robot/../../../../../../etc/passwd\"/></geometry></visual>";
  std::ofstream(dir / "robot" / "urdf" / "r.urdf") << pendulum_urdf("arm", "pivot", "0 1 0", visual);
  const CliRun r = run_cli("check " + (dir / "robot" / "urdf" / "r.urdf").string());
  EXPECT_EQ(r.status, 2);
  EXPECT_EQ(r.out, "");
  expect_one_error_line(r, (dir / "robot" / "urdf" / "r.urdf").string() + ":4: error: ", "leaves its package");
  fs::remove_all(dir);
}

TEST(Hostile, AbsoluteAndFileMeshPathsAreAllowedAndListedByCheck) {
  const fs::path dir = test::fresh_dir("abs_mesh");
  fs::create_directories(dir);
  const std::string mesh = test::data("meshes/tetra.stl");
  const std::string visual = "<visual><geometry><mesh filename=\"" + mesh + "\"/></geometry></visual><visual><geometry><mesh filename=\"file://" +
                             mesh + "\"/></geometry></visual>";
  std::ofstream(dir / "r.urdf") << pendulum_urdf("arm", "pivot", "0 1 0", visual);
  const CliRun r = run_cli("check " + (dir / "r.urdf").string());
  EXPECT_EQ(r.status, 0) << r.err;
  EXPECT_NE(r.out.find("Meshes by absolute path"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("link 'arm': " + mesh), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("link 'arm': file://" + mesh), std::string::npos) << r.out;
  const CliRun j = run_cli("check --json " + (dir / "r.urdf").string());
  ASSERT_EQ(j.status, 0);
  EXPECT_EQ(nlohmann::json::parse(j.out)["absolute_meshes"].size(), 2u);
  fs::remove_all(dir);
}

TEST(Hostile, SweepPlanRefusesLineBreaksAndQuotesEveryArgument) {
  // A newline in a --set value split a line of jobs.txt, and the middle piece ran as a command.
  const fs::path dir = test::fresh_dir("plan_nl");
  const std::string scene = test::models("examples/pendulum.yaml");
  // (A --set value with a line break is refused by the scene reader already; --out is not read.)
  const CliRun bad = run_cli("sweep " + scene + " --plan-only --out \"$(printf '" + dir.string() + "/x\\ntouch " +
                             (dir / "pwned").string() + "')\" --grid solver.tolerance=1e-4,1e-6");
  EXPECT_EQ(bad.status, 2) << bad.err;
  EXPECT_EQ(count_lines(bad.err), 1u) << bad.err;
  EXPECT_NE(bad.err.find("line break"), std::string::npos) << bad.err;
  EXPECT_FALSE(fs::exists(dir / ("x\ntouch " + (dir / "pwned").string()) / "jobs.txt"));
  EXPECT_FALSE(fs::exists(dir / "pwned"));
  const CliRun ok = run_cli("sweep " + scene + " --plan-only --out " + dir.string() + " --grid solver.tolerance=1e-4,1e-6 --set \"duration=0.1\"");
  ASSERT_EQ(ok.status, 0) << ok.err;
  std::ifstream jobs(dir / "jobs.txt");
  int lines = 0;
  for (std::string line; std::getline(jobs, line); ++lines) {
    // After "rm -rf 'D' && mkdir -p 'D' && ", every word of the command is in single quotes.
    const std::string cmd = line.substr(line.rfind("&& ") + 3, line.rfind(" > ") - line.rfind("&& ") - 3);
    std::istringstream words(cmd);
    for (std::string w; words >> w;) EXPECT_TRUE(w.size() >= 2 && w.front() == '\'' && w.back() == '\'') << w << " in " << line;
  }
  EXPECT_GT(lines, 0);
  fs::remove_all(dir);
}

// ---------------------------------------------------------------------------------------------
// Faults during a run

TEST(Faults, AFileThatCannotGrowIsExitOneNamingItWithWholeRows) {
  // RLIMIT_FSIZE makes writes fail with EFBIG past 20 kB, as a full disk does with ENOSPC: the run
  // said "finished" with exit 0 and CSVs cut mid-line. bodies.csv and joints.csv of the four-bar
  // both pass 20 kB in 2 s; which write fails first depends on when the batches go out (rows are
  // written in batches), so the error names one of them, and the summary names the same.
  const fs::path dir = test::fresh_dir("fsize");
  const Child c = start({"run", test::models("examples/four_bar.yaml"), "--out", (dir / "out").string(), "--set", "duration=2"}, dir / "logs", 20000);
  EXPECT_EQ(wait_for(c), 1);
  const std::string err = read(c.err), out = read(c.out);
  EXPECT_EQ(count_lines(err), 1u) << err;
  const std::string file = err.find("bodies.csv: File too large") != std::string::npos ? "bodies.csv" : "joints.csv";
  EXPECT_NE(err.find(file + ": File too large"), std::string::npos) << err;
  EXPECT_EQ(out.find("finished"), std::string::npos) << out;
  EXPECT_NE(out.find("FAILED"), std::string::npos) << out;
  expect_whole_csv(dir / "out" / "bodies.csv");
  expect_whole_csv(dir / "out" / "joints.csv");
  const auto j = nlohmann::json::parse(read(dir / "out" / "summary.json"));
  EXPECT_EQ(j["status"], "failed");
  EXPECT_NE(j["failure"].get<std::string>().find(file), std::string::npos);
  fs::remove_all(dir);
}

TEST(Faults, FullDiskAndAnUnwritableSummaryAreExitOne) {
  const fs::path dir = test::fresh_dir("full");
  const std::string pendulum = test::models("examples/pendulum.yaml");
  // /dev/full: every write fails with ENOSPC.
  fs::create_directories(dir / "a");
  fs::create_symlink("/dev/full", dir / "a" / "bodies.csv");
  const CliRun a = run_cli("run " + pendulum + " --out " + (dir / "a").string() + " --set duration=0.2");
  EXPECT_EQ(a.status, 1);
  EXPECT_EQ(count_lines(a.err), 1u) << a.err;
  EXPECT_NE(a.err.find("bodies.csv: No space left on device"), std::string::npos) << a.err;
  EXPECT_EQ(a.out.find("finished"), std::string::npos);
  // summary.json cannot replace a folder of that name: the rename fails, the run is not a success.
  fs::create_directories(dir / "b" / "summary.json");
  const CliRun b = run_cli("run " + pendulum + " --out " + (dir / "b").string() + " --set duration=0.2");
  EXPECT_EQ(b.status, 1);
  EXPECT_EQ(count_lines(b.err), 1u) << b.err;
  EXPECT_NE(b.err.find("summary.json"), std::string::npos) << b.err;
  for (const auto& e : fs::directory_iterator(dir / "b")) EXPECT_EQ(e.path().string().find(".tmp"), std::string::npos) << e.path();
  fs::remove_all(dir);
}

TEST(Faults, SecondRunOnAFolderIsRefusedAndSigintStopsTheFirstCleanly) {
  const fs::path dir = test::fresh_dir("lock");
  const fs::path out = dir / "out";
  const Child first = start({"run", test::models("examples/four_bar.yaml"), "--out", out.string(), "--set", "duration=10000", "--quiet"}, dir / "logs");
  ASSERT_TRUE(wait_for_lines(out / "joints.csv", 20));
  const CliRun second = run_cli("run " + test::models("examples/four_bar.yaml") + " --out " + out.string() + " --set duration=1");
  EXPECT_EQ(second.status, 2);
  EXPECT_EQ(second.out, "");
  expect_one_error_line(second, out.string() + ":0: error: ", "in use by another loopsim run");
  ::kill(first.pid, SIGINT);
  EXPECT_EQ(wait_for(first), 130);
  const std::string err = read(first.err);
  EXPECT_EQ(count_lines(err), 1u) << err;
  EXPECT_NE(err.find("interrupted by SIGINT at t = "), std::string::npos) << err;
  const auto j = nlohmann::json::parse(read(out / "summary.json"));
  EXPECT_EQ(j["status"], "interrupted");
  EXPECT_EQ(j["interrupted_by"], "SIGINT");
  EXPECT_GT(j["t_end"].get<double>(), 0.0);
  EXPECT_LT(j["t_end"].get<double>(), 10000.0);
  expect_whole_csv(out / "joints.csv");
  expect_whole_csv(out / "bodies.csv");
  // The lock went with the process: the folder can be used again.
  const CliRun again = run_cli("run " + test::models("examples/four_bar.yaml") + " --out " + out.string() + " --set duration=0.1 --quiet");
  EXPECT_EQ(again.status, 0) << again.err;
  fs::remove_all(dir);
}

TEST(Faults, SigtermWithFramesFlushesThemAndTheIndex) {
  LOOPSIM_REQUIRE_RENDER();
  const fs::path dir = test::fresh_dir("term");
  const fs::path out = dir / "out";
  const Child c = start({"run", test::models("examples/pendulum.yaml"), "--out", out.string(), "--quiet", "--set", "duration=10000",
                         "--set", "render.enabled=true", "--set", "render.width=64", "--set", "render.height=48", "--set",
                         "render.fps=50", "--set", "render.samples=1", "--set", "limits.max_frames=1e7"},
                        dir / "logs");
  ASSERT_TRUE(wait_for_lines(out / "frames" / "index.csv", 4));
  ::kill(c.pid, SIGTERM);
  EXPECT_EQ(wait_for(c), 143);
  EXPECT_NE(read(c.err).find("interrupted by SIGTERM"), std::string::npos) << read(c.err);
  EXPECT_EQ(nlohmann::json::parse(read(out / "summary.json"))["status"], "interrupted");
  // Every frame written is whole and listed, in order.
  long pngs = 0;
  for (const auto& e : fs::directory_iterator(out / "frames"))
    if (e.path().extension() == ".png") {
      ++pngs;
      EXPECT_TRUE(whole_png(e.path())) << e.path();
    }
  const std::string index = read(out / "frames" / "index.csv");
  EXPECT_EQ(static_cast<long>(count_lines(index)), pngs + 1) << "index.csv lists every frame once";
  fs::remove_all(dir);
}

// `loopsim render` stopped by the default action (no message, a possibly truncated index): now it
// stops after the frame in progress, with every frame written whole and listed, and exit 130.
TEST(Faults, SigintStopsARenderAfterAWholeFrame) {
  LOOPSIM_REQUIRE_RENDER();
  const fs::path dir = test::fresh_dir("render_int");
  const fs::path out = dir / "out";
  ASSERT_EQ(run_cli("run " + test::models("examples/pendulum.yaml") + " --quiet --out " + out.string() +
                    " --set duration=20 --set outputs.bodies=all")
                .status,
            0);
  const Child c = start({"render", out.string(), "--width", "64", "--height", "48", "--fps", "500"}, dir / "logs");
  ASSERT_TRUE(wait_for_lines(out / "frames" / "index.csv", 4));
  ::kill(c.pid, SIGINT);
  EXPECT_EQ(wait_for(c), 130);
  const std::string err = read(c.err);
  EXPECT_NE(err.find(": error: interrupted by SIGINT after "), std::string::npos) << err;
  EXPECT_EQ(count_lines(err), 1u) << err;
  long pngs = 0;
  for (const auto& e : fs::directory_iterator(out / "frames"))
    if (e.path().extension() == ".png") {
      ++pngs;
      EXPECT_TRUE(whole_png(e.path())) << e.path();
    }
  EXPECT_LT(pngs, 10001) << "stopped before the end";
  EXPECT_EQ(static_cast<long>(count_lines(read(out / "frames" / "index.csv"))), pngs + 1) << "index.csv lists every frame once";
  fs::remove_all(dir);
}

// `loopsim sweep` died by the default action on SIGTERM, leaving its runs going on alone. Now it
// starts no new run, passes SIGTERM to the running ones (which stop as runs do), writes the table
// of what finished, says how to resume, and exits 143.
TEST(Faults, SigtermStopsASweepAndItsRunsCleanly) {
  const fs::path dir = test::fresh_dir("sweep_term");
  const fs::path out = dir / "out";
  const Child c = start({"sweep", test::models("examples/pendulum.yaml"), "--out", out.string(), "--jobs", "2", "--grid",
                         "solver.tolerance=1e-4,1e-5,1e-6,1e-7", "--set", "duration=10000", "--set", "outputs.every=0.5"},
                        dir / "logs");
  // Two runs under way: their summary.json says "running" (written when a run starts).
  std::vector<fs::path> started;
  for (int i = 0; i < 6000 && started.size() < 2; ++i) {
    started.clear();
    if (fs::exists(out / "runs"))
      for (const auto& e : fs::directory_iterator(out / "runs"))
        if (read(e.path() / "summary.json").find("\"running\"") != std::string::npos) started.push_back(e.path());
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  ASSERT_EQ(started.size(), 2u) << read(c.err);
  ::kill(c.pid, SIGTERM);  // the sweep alone, as a batch system or `kill` would
  EXPECT_EQ(wait_for(c), 143);
  const std::string err = read(c.err);
  EXPECT_NE(err.find(": error: interrupted by SIGTERM; the finished runs are in sweep.csv, `loopsim sweep --resume`"), std::string::npos) << err;
  for (const fs::path& run : started)
    EXPECT_EQ(nlohmann::json::parse(read(run / "summary.json"))["status"], "interrupted") << run;
  EXPECT_TRUE(fs::exists(out / "sweep.csv"));
  size_t folders = 0;
  for (const auto& e : fs::directory_iterator(out / "runs")) folders += e.is_directory();
  EXPECT_EQ(folders, 2u) << "no run started after the signal";
  fs::remove_all(dir);
}

TEST(Faults, SigkillLeavesWholeRowsWholeFramesAndAnIndexOfThem) {
  LOOPSIM_REQUIRE_RENDER();
  // SIGKILL cannot be caught: what is on disk must already be whole. summary.json was missing
  // (expected: it is written at the end) and frames/index.csv empty.
  const fs::path dir = test::fresh_dir("kill");
  const fs::path out = dir / "out";
  for (int round = 0; round < 3; ++round) {
    fs::remove_all(out);  // no file of the round before
    const Child c = start({"run", test::models("examples/pendulum.yaml"), "--out", out.string(), "--quiet", "--set", "duration=10000",
                           "--set", "render.enabled=true", "--set", "render.width=64", "--set", "render.height=48", "--set",
                           "render.fps=50", "--set", "render.samples=1", "--set", "limits.max_frames=1e7", "--set", "outputs.bodies=all"},
                          dir / "logs");
    ASSERT_TRUE(wait_for_lines(out / "frames" / "index.csv", 2 + 3 * round));
    std::this_thread::sleep_for(std::chrono::milliseconds(37 * round));  // a few different moments
    ::kill(c.pid, SIGKILL);
    EXPECT_EQ(wait_for(c), 128 + SIGKILL);
    expect_whole_csv(out / "bodies.csv");
    // summary.json is written at the end; until then it says the run has not finished.
    EXPECT_EQ(nlohmann::json::parse(read(out / "summary.json"))["status"], "running");
    std::ifstream index(out / "frames" / "index.csv");
    std::string line;
    ASSERT_TRUE(std::getline(index, line));
    EXPECT_EQ(line, "frame,time");
    long listed = 0;
    for (; std::getline(index, line); ++listed) {
      char name[32];
      std::snprintf(name, sizeof name, "frame_%06ld.png", listed);
      EXPECT_EQ(line.rfind(std::to_string(listed) + ",", 0), 0u) << line;
      EXPECT_TRUE(whole_png(out / "frames" / name)) << name << " is listed but not whole";
    }
    EXPECT_GE(listed, 1);
    for (const auto& e : fs::directory_iterator(out / "frames"))
      if (e.path().extension() == ".png") {
        EXPECT_TRUE(whole_png(e.path())) << e.path();
      }
  }
  fs::remove_all(dir);
}

TEST(Faults, ARunKilledInAFolderOfAnEarlierRunLeavesNoStaleSummaryOrCsv) {
  // One run's summary with another run's CSVs made a mixed folder.
  const fs::path dir = test::fresh_dir("stale");
  const fs::path out = dir / "out";
  const std::string four_bar = test::models("examples/four_bar.yaml");
  ASSERT_EQ(run_cli("run " + four_bar + " --quiet --out " + out.string() + " --set duration=0.1").status, 0);
  ASSERT_TRUE(fs::exists(out / "points.csv"));
  const Child c = start({"run", four_bar, "--out", out.string(), "--quiet", "--set", "duration=10000", "--set", "outputs.points={}"},
                        dir / "logs");
  ASSERT_TRUE(wait_for_lines(out / "joints.csv", 20));
  ::kill(c.pid, SIGKILL);
  EXPECT_EQ(wait_for(c), 128 + SIGKILL);
  EXPECT_EQ(nlohmann::json::parse(read(out / "summary.json"))["status"], "running");
  EXPECT_FALSE(fs::exists(out / "points.csv")) << "the earlier run's points.csv is not this run's";
  expect_whole_csv(out / "joints.csv");
  fs::remove_all(dir);
}

TEST(Files, TextChecksAndCsvQuotingFollowTheirStandards) {
  // UTF-8 (RFC 3629): overlong forms, surrogates, code points above U+10FFFF and cut sequences are
  // invalid; 2-, 3- and 4-byte sequences are fine.
  EXPECT_EQ(text_problem("\xc3\xa4\xe2\x82\xac\xf0\x9f\x98\x80"), "");
  for (const char* bad : {"\xc1\xbf", "\xe0\x80\xaf", "\xed\xa0\x80", "\xf4\x90\x80\x80", "\xe2\x82", "\x80", "a\x7f"})
    EXPECT_NE(text_problem(bad), "") << bad;
  EXPECT_NE(text_problem(std::string("a\0b", 3)).find("\\x00"), std::string::npos);
  // RFC 4180: only fields with a comma, a quote or a line break are quoted; quotes are doubled.
  EXPECT_EQ(csv_field("arm.x"), "arm.x");
  EXPECT_EQ(csv_field("a,b"), "\"a,b\"");
  EXPECT_EQ(csv_field("say \"hi\""), "\"say \"\"hi\"\"\"");
  for (const std::string f : {"plain", "a,b", "q\"q", ",\"\","})
    EXPECT_EQ(csv_split("t," + csv_field(f)), (std::vector<std::string>{"t", f})) << f;
}

TEST(Files, AtomicWriteReplacesWholeAndLocksExclude) {
  const fs::path dir = test::fresh_dir("atomic");
  fs::create_directories(dir);
  write_file_atomic((dir / "a.json").string(), "{\"x\": 1}\n");
  write_file_atomic((dir / "a.json").string(), "{\"x\": 2}\n");
  EXPECT_EQ(read(dir / "a.json"), "{\"x\": 2}\n");
  EXPECT_THROW(write_file_atomic((dir / "missing" / "a.json").string(), "x"), OutputError);
  FolderLock a, b;
  EXPECT_TRUE(a.lock((dir / "out").string()));
  EXPECT_FALSE(b.lock((dir / "out").string()));  // flock locks conflict between open files, also in one process
  fs::remove_all(dir);
}

}  // namespace
}  // namespace loopsim
