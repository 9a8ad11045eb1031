// SPDX-License-Identifier: MIT
// SPEC section 8 as an attacker or an unlucky user meets it: output files that are not regular
// files, the input as output, long names, signals, full disks and closed pipes, text from a file
// that tries to forge diagnostics, lenient numbers, non-finite results.
#include "cli.hpp"

#include <fcntl.h>
#include <signal.h>
#include <sys/stat.h>
#include <sys/sysmacros.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstring>
#include <thread>

using namespace vkskin::cli_test;
namespace fs = std::filesystem;

namespace {

// `args` and the redirections are shell words; stderr is captured.
CliRun run_shell(const std::string& command) {
  const fs::path err = scratch_root() / ("_shell_" + std::to_string(::getpid()) + ".err");
  fs::create_directories(scratch_root());
  const int raw = std::system(("{ " + command + "; } 2> '" + err.string() + "'").c_str());
  CliRun run;
  run.status = WIFEXITED(raw) ? WEXITSTATUS(raw) : 128 + WTERMSIG(raw);
  run.err = read_text(err);
  fs::remove(err);
  return run;
}

std::string exe() { return std::string("'") + VKSKIN_EXE + "'"; }

size_t entries(const fs::path& dir) {
  return size_t(std::distance(fs::directory_iterator(dir), fs::directory_iterator{}));
}

// Every line of stderr is a diagnostic of at most 1000 characters after its prefix.
void expect_only_diagnostic_lines(const std::string& err) {
  EXPECT_EQ(err.find('\x1b'), std::string::npos);
  std::istringstream s(err);
  for (std::string line; std::getline(s, line);) {
    const bool warning = line.rfind("warning: ", 0) == 0, error = line.rfind("error: ", 0) == 0;
    EXPECT_TRUE(warning || error) << line.substr(0, 200);
    EXPECT_LE(line.size(), (warning ? 9u : 7u) + 1000u) << line.substr(0, 200);
    for (unsigned char c : line) EXPECT_TRUE(c >= 0x20 && c != 0x7f) << int(c);
  }
}

// SimpleSkin.gltf with NORMALs (0, 0, 1) and the given scale on joint node 2, or on the root joint
// node 1 when `root`.
fs::path write_scaled_model(const fs::path& dir, const std::string& name, double scale, bool root = false) {
  nlohmann::json d = nlohmann::json::parse(read_text(fs::path(VKSKIN_MODELS_DIR) / "SimpleSkin.gltf"));
  d["nodes"][root ? 1 : 2]["scale"] = {scale, scale, scale};
  // 10 normals (0, 0, 1): base64 of "\0\0\0\0 \0\0\0\0 \0\0\x80\x3f" repeated.
  std::string b64;
  for (int k = 0; k < 10; ++k) b64 += "AAAAAAAAAAAAAIA/";
  d["buffers"].push_back({{"uri", "data:application/gltf-buffer;base64," + b64}, {"byteLength", 120}});
  d["bufferViews"].push_back({{"buffer", d["buffers"].size() - 1}, {"byteLength", 120}});
  d["accessors"].push_back(
      {{"bufferView", d["bufferViews"].size() - 1}, {"componentType", 5126}, {"count", 10}, {"type", "VEC3"}});
  d["meshes"][0]["primitives"][0]["attributes"]["NORMAL"] = d["accessors"].size() - 1;
  const fs::path path = dir / name;
  std::ofstream(path) << d.dump();
  return path;
}

// A zero-scale joint (glTF's way to hide a part) used to give NaN normals; SPEC 3 now defines them,
// so both backends give finite, unit normals and agree.
TEST(Safety, ZeroScaleJointsGiveFiniteNormalsThatConform) {
  const fs::path dir = scratch_dir();
  const fs::path model = write_scaled_model(dir, "zero_scale.gltf", 0.0);
  const CliRun conform = run_vkskin("conform " + quote(model));
  EXPECT_EQ(conform.status, 0) << conform.out << conform.err;
  EXPECT_NE(conform.out.find("result: PASS"), std::string::npos) << conform.out;
  for (const char* backend : {"cpu", "gpu"}) {
    const CliRun eval = run_vkskin("eval " + quote(model) + " --time 0.5 --backend " + backend);
    ASSERT_EQ(eval.status, 0) << eval.err;
    const nlohmann::json normals = nlohmann::json::parse(eval.out)["primitives"][0]["normals"];
    ASSERT_EQ(normals.size(), 30u);
    for (size_t v = 0; v < 10; ++v) {
      const double x = normals[3 * v], y = normals[3 * v + 1], z = normals[3 * v + 2];
      EXPECT_NEAR(x * x + y * y + z * z, 1.0, 1e-6) << backend << " vertex " << v;
    }
  }
}

// Results float32 cannot hold are an error on every command and backend, never a printed result or
// a PASS (the NaN/Inf checker itself is unit-tested in checker_test.cpp).
TEST(Safety, OverflowingResultsAreAnErrorNeverAResult) {
  const fs::path dir = scratch_dir();
  const fs::path model = write_scaled_model(dir, "huge.gltf", 3e38, true);
  const CliRun conform = run_vkskin("conform " + quote(model));
  EXPECT_EQ(conform.out.find("PASS"), std::string::npos) << conform.out;
  expect_one_error(conform, "huge.gltf");
  const CliRun crowd = run_vkskin("crowd " + quote(model) + " --instances 4 --frames 1 --out " + quote(dir / "c.bin"));
  EXPECT_EQ(crowd.out.find("PASS"), std::string::npos) << crowd.out;
  expect_one_error(crowd, "huge.gltf");
  EXPECT_FALSE(fs::exists(dir / "c.bin"));
  for (const char* backend : {"cpu", "gpu"}) {
    const CliRun eval = run_vkskin("eval " + quote(model) + " --time 0.5 --backend " + backend + " --out " +
                                   quote(dir / "pose.json"));
    expect_one_error(eval, "huge.gltf");
    EXPECT_FALSE(fs::exists(dir / "pose.json"));
  }
}

// eval streams its JSON, so every number is checked before the first byte: a result that cannot be
// printed is one error line with nothing on stdout, and --out leaves neither the file nor its
// temporary file, on both backends.
TEST(Safety, NonFiniteEvalResultsPrintNothing) {
  const fs::path dir = scratch_dir();
  const fs::path model = write_scaled_model(dir, "huge.gltf", 3e38, true);
  for (const char* backend : {"cpu", "gpu"}) {
    SCOPED_TRACE(backend);
    const CliRun to_stdout = run_vkskin("eval " + quote(model) + " --time 0.5 --backend " + backend);
    expect_one_error(to_stdout, "huge.gltf");
    EXPECT_TRUE(to_stdout.out.empty()) << to_stdout.out.substr(0, 200);
    const CliRun to_file =
        run_vkskin("eval " + quote(model) + " --time 0.5 --backend " + backend + " --out " + quote(dir / "pose.json"));
    expect_one_error(to_file, "huge.gltf");
    EXPECT_TRUE(to_file.out.empty());
    EXPECT_FALSE(fs::exists(dir / "pose.json"));
    EXPECT_EQ(entries(dir), 1u);  // the model only: no temporary file left
  }
}

TEST(Safety, StdoutWriteFailuresAreErrors) {
  const std::string cesium = model("CesiumMan.glb");
  for (const std::string& command : {exe() + " info " + cesium + " > /dev/full",
                                     exe() + " eval " + cesium + " --time 0 --backend cpu > /dev/full",
                                     exe() + " info " + cesium + " >&-",
                                     exe() + " eval " + cesium + " --time 0 --backend cpu >&-",
                                     exe() + " --help > /dev/full"}) {
    SCOPED_TRACE(command);
    const CliRun run = run_shell(command);
    expect_one_error(run, "stdout");
    EXPECT_EQ(run.status, 1);
  }
  // A reader that goes away: EPIPE, not death by SIGPIPE. The JSON is far larger than a pipe.
  const fs::path status = scratch_dir() / "status";
  const CliRun run = run_shell("{ " + exe() + " eval " + cesium + " --time 0 --backend cpu; echo $? > " +
                               quote(status) + "; } | head -c 1 > /dev/null");
  EXPECT_EQ(read_text(status), "1\n");
  EXPECT_EQ(run.err.rfind("error: stdout: ", 0), 0u) << run.err;
  EXPECT_EQ(std::count(run.err.begin(), run.err.end(), '\n'), 1);
}

TEST(Safety, OutRefusesTheInputFile) {
  const fs::path dir = scratch_dir();
  const fs::path input = dir / "m.glb";
  fs::copy_file(fs::path(VKSKIN_MODELS_DIR) / "CesiumMan.glb", input);
  const std::string original = read_text(input);
  fs::create_hard_link(input, dir / "hard.glb");
  fs::create_symlink(input, dir / "link.glb");
  for (const char* out : {"m.glb", "hard.glb", "link.glb", "./m.glb"}) {
    SCOPED_TRACE(out);
    expect_one_error(run_vkskin("eval " + quote(input) + " --time 0 --backend cpu --out " + quote(dir / out)),
                     "is the input file");
    expect_one_error(run_vkskin("crowd " + quote(input) + " --instances 1 --frames 1 --backend cpu --out " +
                                quote(dir / out)),
                     "is the input file");
  }
  EXPECT_EQ(read_text(input), original);
  EXPECT_EQ(entries(dir), 3u);
}

TEST(Safety, OutWritesOnlyRegularFiles) {
  const fs::path dir = scratch_dir();
  ASSERT_EQ(mkfifo((dir / "fifo").c_str(), 0644), 0);
  fs::create_directory(dir / "folder");
  fs::create_symlink("/dev/null", dir / "to_null");
  fs::create_symlink("/proc/self/fd/1", dir / "to_stdout");
  fs::create_symlink("/proc/self/fd/2", dir / "to_stderr");
  fs::create_symlink(dir / "folder", dir / "to_folder");
  fs::create_symlink(dir / "fifo", dir / "to_fifo");
  // A device node of our own (as root): the null device, never the real /dev/null.
  const bool have_device = mknod((dir / "device").c_str(), S_IFCHR | 0666, makedev(1, 3)) == 0;
  std::vector<std::string> outs = {"fifo", "folder", "folder/", "to_null", "to_stdout", "to_stderr", "to_folder",
                                   "to_fifo"};
  if (have_device) outs.push_back("device");
  const size_t before = entries(dir);
  for (const std::string& out : outs) {
    SCOPED_TRACE(out);
    const std::string path = quote(dir / out);
    // stdout of the command is a regular file here: /proc/self/fd/1 is refused as stdout itself.
    const CliRun eval = run_vkskin("eval " + model("RiggedSimple.glb") + " --time 0 --backend cpu --out " + path);
    expect_one_error(eval, out.substr(0, out.find('/')));
    // The output names itself (docs/formats.md "Output files"): `error: PATH: --out: PROBLEM`.
    EXPECT_EQ(eval.err.rfind("error: " + (dir / out).string() + ": --out: ", 0), 0u) << eval.err;
    expect_one_error(run_vkskin("crowd --instances 1 --frames 1 --backend cpu --out " + path),
                     out.substr(0, out.find('/')));
    // Through a pipe as well (a FIFO there).
    const CliRun piped = run_shell(exe() + " eval " + model("RiggedSimple.glb") + " --time 0 --backend cpu --out " +
                                   path + " | cat > /dev/null");
    EXPECT_NE(piped.err.find("error: "), std::string::npos) << piped.err;
  }
  EXPECT_EQ(entries(dir), before);
  for (const char* link : {"to_null", "to_stdout", "to_stderr", "to_folder", "to_fifo"}) {
    EXPECT_TRUE(fs::is_symlink(dir / link)) << link;
  }
  EXPECT_TRUE(fs::is_fifo(dir / "fifo"));
  if (have_device) {
    EXPECT_TRUE(fs::is_character_file(dir / "device"));
  }
}

TEST(Safety, SymlinkToARegularFileIsReplacedNotFollowed) {
  const fs::path dir = scratch_dir();
  std::ofstream(dir / "target.json") << "keep";
  fs::create_symlink(dir / "target.json", dir / "link.json");
  const CliRun run =
      run_vkskin("eval " + model("RiggedSimple.glb") + " --time 0 --backend cpu --out " + quote(dir / "link.json"));
  ASSERT_EQ(run.status, 0) << run.err;
  EXPECT_EQ(read_text(dir / "target.json"), "keep");
  EXPECT_FALSE(fs::is_symlink(dir / "link.json"));
  EXPECT_EQ(nlohmann::json::parse(read_text(dir / "link.json"))["nodes"].size(), 5u);
  EXPECT_EQ(entries(dir), 2u);
}

TEST(Safety, LongestLegalOutNameWorks) {
  const fs::path dir = scratch_dir();
  const std::string name(255, 'n');
  for (const std::string& command :
       {"eval " + model("RiggedSimple.glb") + " --time 0 --backend cpu --out " + quote(dir / name),
        "crowd --instances 1 --frames 1 --backend cpu --out " + quote(dir / name)}) {
    const CliRun run = run_vkskin(command);
    ASSERT_EQ(run.status, 0) << run.err;
    EXPECT_TRUE(fs::is_regular_file(dir / name));
    EXPECT_EQ(entries(dir), 1u);  // no temporary file left
  }
}

TEST(Safety, FileSizeLimitIsAnErrorAndLeavesNothing) {
  const fs::path dir = scratch_dir();
  // ulimit -f counts 512-byte blocks: the pose JSON is far larger.
  const CliRun run = run_shell("ulimit -f 1; exec " + exe() + " eval " + model("CesiumMan.glb") +
                               " --time 0 --backend cpu --out " + quote(dir / "pose.json"));
  EXPECT_EQ(run.status, 1);
  expect_one_error(run, "pose.json");
  EXPECT_EQ(entries(dir), 0u);
}

// Spawns `vkskin crowd ... --out`, waits until its temporary file exists, sends `sig`.
void signal_during_crowd(int sig) {
  const fs::path dir = scratch_dir() / ("sig" + std::to_string(sig));
  fs::create_directories(dir);
  const std::string out = (dir / "crowd.bin").string();
  const pid_t pid = fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    const int null = open("/dev/null", O_RDWR);
    dup2(null, 1);
    dup2(null, 2);
    // Long enough (CPU backend, many frames) to be running when the signal comes.
    execl(VKSKIN_EXE, "vkskin", "crowd", "--backend", "cpu", "--instances", "16", "--frames", "100000", "--out",
          out.c_str(), static_cast<char*>(nullptr));
    _exit(127);
  }
  bool saw_temp = false;
  for (int k = 0; k < 3000 && !saw_temp; ++k) {
    saw_temp = entries(dir) > 0;
    if (!saw_temp) std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(50));
  kill(pid, sig);
  int status = 0;
  ASSERT_EQ(waitpid(pid, &status, 0), pid);
  EXPECT_TRUE(saw_temp);
  ASSERT_TRUE(WIFSIGNALED(status)) << status;
  EXPECT_EQ(WTERMSIG(status), sig);
  EXPECT_EQ(entries(dir), 0u) << (entries(dir) ? fs::directory_iterator(dir)->path().string() : "");
}

TEST(Safety, SignalsLeaveNoTemporaryFile) {
  for (int sig : {SIGTERM, SIGINT, SIGHUP}) {
    SCOPED_TRACE(sig);
    signal_during_crowd(sig);
  }
}

TEST(Safety, SignalsIgnoredByTheParentStayIgnored) {
  // nohup: SIGHUP ignored; the command runs to its end and writes its file.
  const fs::path dir = scratch_dir();
  const CliRun run = run_shell("trap '' HUP; " + exe() + " crowd --backend cpu --instances 4 --frames 1000 --out " +
                               quote(dir / "c.bin") + " > /dev/null & pid=$!; sleep 0.3; kill -HUP $pid; wait $pid");
  EXPECT_EQ(run.status, 0) << run.err;
  EXPECT_TRUE(fs::is_regular_file(dir / "c.bin"));
}

// A .gltf whose extension names and channel path carry a newline with a forged error line, ESC
// sequences and 10 MB of text.
fs::path write_injected_model(const fs::path& dir, bool required) {
  nlohmann::json d = nlohmann::json::parse(read_text(fs::path(VKSKIN_MODELS_DIR) / "SimpleSkin.gltf"));
  const std::string forged = "X\nerror: injected.glb: forged line\r\x1b[2J\x1b]0;title\x07";
  const std::string huge = "EXT_" + std::string(10u << 20, 'A') + "\n" + std::string(1000, '\x1b');
  if (required) d["extensionsRequired"] = {forged, huge};
  d["extensionsUsed"] = {forged, huge};
  d["nodes"][2]["name"] = "bone\nerror: injected.glb: node\x1b[31m";
  d["animations"][0]["channels"].push_back({{"sampler", 0}, {"target", {{"node", 1}, {"path", forged}}}});
  d["animations"][0]["channels"].push_back({{"sampler", 0}, {"target", {{"node", 1}, {"path", huge}}}});
  const fs::path path = dir / (required ? "injected_required.gltf" : "injected.gltf");
  std::ofstream(path) << d.dump();
  return path;
}

TEST(Safety, FileTextCannotForgeOrFloodDiagnostics) {
  const fs::path dir = scratch_dir();
  // Unknown required extensions are refused (glTF 2.0): the refusal quotes the forged name escaped.
  const CliRun refused = run_vkskin("info " + quote(write_injected_model(dir, true)));
  expect_one_error(refused, "extensionsRequired");
  expect_only_diagnostic_lines(refused.err);

  const fs::path model = write_injected_model(dir, false);
  const CliRun info = run_vkskin("info " + quote(model));
  ASSERT_EQ(info.status, 0) << info.err.substr(0, 300);
  EXPECT_TRUE(error_lines(info.err).empty()) << info.err.substr(0, 300);
  EXPECT_NE(info.err.find("warning: "), std::string::npos);
  expect_only_diagnostic_lines(info.err);
  const CliRun eval = run_vkskin("eval " + quote(model) + " --time 0.5 --backend cpu");
  ASSERT_EQ(eval.status, 0) << eval.err.substr(0, 300);
  expect_only_diagnostic_lines(eval.err);
  EXPECT_TRUE(error_lines(eval.err).empty());
  EXPECT_EQ(nlohmann::json::parse(eval.out)["nodes"][2]["name"], "bone\nerror: injected.glb: node\x1b[31m");
  // A failing command with such text: still one line.
  const CliRun fail = run_vkskin("eval " + quote(model) + " --clip 'x\x1b[2J\nerror: forged' --time 0 --backend cpu");
  expect_one_error(fail, "--clip");
  expect_only_diagnostic_lines(fail.err);
}

TEST(Safety, NumbersAreParsedStrictly) {
  const std::string eval = "eval " + model("CesiumMan.glb") + " --backend cpu";
  const std::vector<std::pair<std::string, std::string>> bad = {
      {eval + " --time ''", "--time"},
      {eval + " --time 0x10", "--time"},
      {eval + " --time 0X1p3", "--time"},
      {eval + " --time nan", "--time"},
      {eval + " --time inf", "--time"},
      {eval + " --time -infinity", "--time"},
      {eval + " --time 1e999", "--time"},
      {eval + " --time 1e39", "--time"},
      {eval + " --time '1 '", "--time"},
      {eval + " --time ' 1'", "--time"},
      {eval + " --time 1s", "--time"},
      {eval + " --time 0,5", "--time"},
      {eval + " --time 0 --clip 00", "--clip"},
      {eval + " --time 0 --clip ''", "--clip"},
      {eval + " --time 0 --clip 01", "--clip"},
      {eval + " --time 0 --clip 99999999999999999999999", "--clip"},
      {eval + " --time 0 --clip 4294967296", "--clip"},
      {eval + " --time 0 --device 00", "--device"},
      {eval + " --time 0 --device 99999999999", "--device"},
      {"crowd --instances ''", "--instances"},
      {"crowd --instances 0x10", "--instances"},
      {"crowd --instances 010", "--instances"},
      {"crowd --instances 1x", "--instances"},
      {"crowd --instances 1.5", "--instances"},
      {"crowd --instances 4194305", "--instances"},
      {"crowd --instances 99999999999999999999999", "--instances"},
      {"crowd --frames 0", "--frames"},
      {"crowd --frames ' 3'", "--frames"},
      {"crowd --check -1", "--check"},
      {"crowd --check 1e3", "--check"},
      {"bench --frames 0", "--frames"},
      {"bench --frames 10001", "--frames"},
      {"bench --warmup nan", "--warmup"},
      {"bench --warmup 0x1", "--warmup"},
  };
  for (const auto& [args, option] : bad) {
    SCOPED_TRACE(args);
    const CliRun run = run_vkskin(args);
    expect_one_error(run, option);
    EXPECT_TRUE(run.out.empty());
    EXPECT_EQ(run.err.find("stoul"), std::string::npos);
  }
  expect_one_error(run_vkskin(eval + " --time 0", "VKSKIN_DEVICE=007"), "VKSKIN_DEVICE");
  for (const char* time : {"-0.2", "1e-3", "0.5", "-0", "3"}) {
    const CliRun run = run_vkskin(eval + " --time " + time + " --clip 0");
    ASSERT_EQ(run.status, 0) << time << run.err;
    EXPECT_EQ(nlohmann::json::parse(run.out)["time"].get<double>(), std::stod(time));
  }
}

TEST(Safety, EmptyFileNameIsNamed) {
  for (const char* command : {"info ''", "eval '' --time 0 --backend cpu", "crowd '' --backend cpu", "conform ''"}) {
    SCOPED_TRACE(command);
    const CliRun run = run_vkskin(command);
    expect_one_error(run, "error: \"\": ");
  }
}

TEST(Safety, BvhLatin1NamesAreValidUtf8Json) {
  const fs::path dir = scratch_dir();
  const fs::path bvh = dir / "latin1.bvh";
  std::ofstream(bvh, std::ios::binary) << "HIERARCHY\nROOT H\xe9ros\n{\n  OFFSET 0 0 0\n"
                                          "  CHANNELS 3 Xposition Yposition Zposition\n"
                                          "  JOINT Bra\xe7o\xff\xc3\n  {\n    OFFSET 0 1 0\n"
                                          "    CHANNELS 3 Zrotation Xrotation Yrotation\n"
                                          "    End Site\n    {\n      OFFSET 0 1 0\n    }\n  }\n}\n"
                                          "MOTION\nFrames: 2\nFrame Time: 0.5\n0 0 0 0 0 0\n1 0 0 10 0 0\n";
  ASSERT_EQ(run_vkskin("info " + quote(bvh)).status, 0);
  const CliRun run = run_vkskin("eval " + quote(bvh) + " --time 0.25 --backend cpu");
  ASSERT_EQ(run.status, 0) << run.err;
  const nlohmann::json j = nlohmann::json::parse(run.out);  // throws on invalid UTF-8
  EXPECT_EQ(j["nodes"][0]["name"], "H\xc3\xa9ros");                  // Latin-1 e-acute as U+00E9
  EXPECT_EQ(j["nodes"][1]["name"], "Bra\xc3\xa7o\xc3\xbf\xc3\x83");  // every invalid byte as U+00XX
  const CliRun gpu = run_vkskin("eval " + quote(bvh) + " --time 0.25 --backend gpu");
  ASSERT_EQ(gpu.status, 0) << gpu.err;
  EXPECT_EQ(nlohmann::json::parse(gpu.out)["nodes"][1]["name"], j["nodes"][1]["name"]);
}

}  // namespace

namespace {

TEST(Safety, OutOfMemoryIsOneErrorLineNamingTheFile) {
  const fs::path dir = scratch_dir();
  // The CPU crowd keeps the last frame for --out: ~120 KB per character, far over 200 MB.
  const CliRun run = run_shell("ulimit -v 200000; exec " + exe() +
                               " crowd --backend cpu --instances 100000 --frames 1 --out " + quote(dir / "c.bin"));
  EXPECT_EQ(run.status, 1);
  expect_one_error(run, "error: W1: out of memory");
  EXPECT_EQ(entries(dir), 0u);
}

}  // namespace
