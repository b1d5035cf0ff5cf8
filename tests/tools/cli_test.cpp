// The `arap` executable: help, usage errors (exit 2), input errors (exit 1), info and convert.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <array>
#include <cstdio>
#include <nlohmann/json.hpp>
#include <sstream>

#include "test_support.h"

namespace {

struct Result {
  int code;
  std::string out;  // standard output and standard error together
};

Result run(const std::string& args) {
  const std::string command = std::string(ARAP_EXECUTABLE) + " " + args + " 2>&1";
  FILE* pipe = ::popen(command.c_str(), "r");
  Result r{-1, {}};
  if (pipe == nullptr) return r;
  std::array<char, 4096> buf;
  std::size_t n;
  while ((n = std::fread(buf.data(), 1, buf.size(), pipe)) > 0) r.out.append(buf.data(), n);
  const int status = ::pclose(pipe);
  r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return r;
}

std::string quoted(const std::filesystem::path& p) {
  std::string s(1, '\'');
  s += p.string();
  s += '\'';
  return s;
}

TEST(Cli, HelpForEverySubcommand) {
  for (const char* sub : {"", "info ", "convert ", "generate "}) {
    const Result r = run(std::string(sub) + "--help");
    EXPECT_EQ(r.code, 0) << sub << r.out;
    EXPECT_NE(r.out.find("Usage"), std::string::npos) << r.out;
  }
}

TEST(Cli, UsageErrorsExitWithTwo) {
  EXPECT_EQ(run("").code, 2);
  EXPECT_EQ(run("frobnicate").code, 2);
  EXPECT_EQ(run("info --no-such-flag x.off").code, 2);
  EXPECT_EQ(run("info").code, 2);
  const Result bad = run("generate teapot --out x.obj");
  EXPECT_EQ(bad.code, 2);
  EXPECT_NE(bad.out.find("teapot"), std::string::npos) << bad.out;
}

TEST(Cli, InputErrorsExitWithOneAndNameTheFile) {
  const Result missing = run("info /nonexistent/mesh.off");
  EXPECT_EQ(missing.code, 1);
  EXPECT_NE(missing.out.find("arap: error: /nonexistent/mesh.off: cannot open"), std::string::npos) << missing.out;
  const auto bad = arap::test::write_file("bad.off", "OFF\n3 1 0\n0 0 0\n1 0 0\n");
  const Result truncated = run("info " + quoted(bad));
  EXPECT_EQ(truncated.code, 1);
  EXPECT_NE(truncated.out.find("bad.off: line 2: the header announces 3 vertices"), std::string::npos) << truncated.out;
}

TEST(Cli, InfoJsonHasTheDocumentedKeys) {
  const Result r = run("info --json " + quoted(arap::test::source_dir() / "assets/grid.obj"));
  ASSERT_EQ(r.code, 0) << r.out;
  const auto j = nlohmann::json::parse(r.out);
  for (const char* key : {"vertices", "triangles", "components", "boundary_loops", "non_manifold_edges",
                          "non_manifold_vertices", "degenerate_dropped", "bbox_min", "bbox_max", "mean_edge_length"})
    EXPECT_TRUE(j.contains(key)) << key;
  EXPECT_EQ(j["vertices"], 441);
  EXPECT_EQ(j["triangles"], 800);
  EXPECT_EQ(j["boundary_loops"], 1);
  EXPECT_EQ(j["bbox_min"][0], -1.0);
}

TEST(Cli, InfoWarnsAboutDroppedFaces) {
  const auto path = arap::test::write_file("warn.off", "OFF\n4 2 0\n0 0 0\n1 0 0\n0 1 0\n2 0 0\n3 0 1 2\n3 0 1 3\n");
  const Result r = run("info " + quoted(path));
  EXPECT_EQ(r.code, 0) << r.out;
  EXPECT_NE(r.out.find("arap: warning: "), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("dropped 1 degenerate triangle"), std::string::npos) << r.out;
}

TEST(Cli, ConvertRoundTrip) {
  const auto out = arap::test::scratch_dir() / "cactus.ply";
  const Result r = run("convert " + quoted(arap::test::source_dir() / "assets/cactus.obj") + " " + quoted(out));
  ASSERT_EQ(r.code, 0) << r.out;
  const Result info = run("info --json " + quoted(out));
  ASSERT_EQ(info.code, 0) << info.out;
  EXPECT_EQ(nlohmann::json::parse(info.out)["closed"], true);
  const Result bad = run("convert " + quoted(arap::test::source_dir() / "assets/grid.obj") + " out.xyz");
  EXPECT_EQ(bad.code, 1);
  EXPECT_NE(bad.out.find("unknown mesh format '.xyz'"), std::string::npos) << bad.out;
}

}  // namespace

namespace {

TEST(Cli, DeformWritesThePoseAndTheReport) {
  const auto constraints = arap::test::write_file(
      "bar.json", R"({"fixed": [0, 1, 2, 3, 4, 5, 6], "handles": [{"vertex": 649, "position": [1.0, 4.0, 0.5]}]})");
  const auto out = arap::test::scratch_dir() / "posed.off";
  const auto report = arap::test::scratch_dir() / "report.json";
  const Result r = run("deform " + quoted(arap::test::source_dir() / "assets/bar.obj") + " --constraints " + quoted(constraints) +
                       " --iterations 50 --tolerance 1e-4 --energy spokes --weights uniform --threads 2 --out " + quoted(out) +
                       " --report " + quoted(report));
  ASSERT_EQ(r.code, 0) << r.out;
  const auto j = nlohmann::json::parse(arap::test::read_file(report));
  for (const char* key : {"vertices", "faces", "energy_type", "weights", "iterations", "converged", "energy",
                          "precompute_ms", "solve_ms", "ms_per_iteration"})
    EXPECT_TRUE(j.contains(key)) << key;
  EXPECT_EQ(j["energy_type"], "spokes");
  EXPECT_EQ(j["weights"], "uniform");
  EXPECT_EQ(j["vertices"], 650);
  EXPECT_EQ(j["energy"].size(), j["iterations"].get<std::size_t>() + 1);
  const Result info = run("info --json " + quoted(out));
  ASSERT_EQ(info.code, 0) << info.out;
  EXPECT_EQ(nlohmann::json::parse(info.out)["vertices"], 650);
}

TEST(Cli, DeformErrors) {
  const std::string bar = quoted(arap::test::source_dir() / "assets/bar.obj");
  const auto bad = arap::test::write_file("bad.json", R"({"fixed": [0, 650]})");
  const Result range = run("deform " + bar + " --constraints " + quoted(bad));
  EXPECT_EQ(range.code, 1);
  EXPECT_NE(range.out.find("bad.json: fixed[1]: vertex 650 is out of range (the mesh has 650 vertices)"), std::string::npos) << range.out;
  EXPECT_EQ(run("deform " + bar).code, 2);  // --constraints is required
  EXPECT_EQ(run("deform " + bar + " --constraints " + quoted(bad) + " --energy springs").code, 2);
  EXPECT_EQ(run("deform " + bar + " --constraints " + quoted(bad) + " --iterations -3").code, 2);
  EXPECT_EQ(run("deform " + bar + " --constraints " + quoted(bad) + " --threads many").code, 2);
}

}  // namespace

namespace {

TEST(Cli, BenchJsonRowsCarryTheDocumentedKeys) {
  const Result r = run("bench " + quoted(arap::test::source_dir() / "assets/bar.obj") + " --iterations 3 --repeat 1 --threads 1 2 --json");
  ASSERT_EQ(r.code, 0) << r.out;
  const auto j = nlohmann::json::parse(r.out);
  ASSERT_EQ(j["rows"].size(), 2u);
  for (const auto& row : j["rows"]) {
    for (const char* key : {"mesh", "vertices", "threads", "iterations", "precompute_ms", "ms_per_iteration", "local_ms",
                            "rhs_ms", "backsubstitution_ms", "final_energy", "peak_rss_mb"})
      EXPECT_TRUE(row.contains(key)) << key;
    EXPECT_EQ(row["vertices"], 650);
    EXPECT_EQ(row["iterations"], 3);
    EXPECT_GT(row["peak_rss_mb"].get<double>(), 0.0);
  }
  EXPECT_EQ(j["rows"][1]["threads"], 2);
  EXPECT_EQ(j["rows"][0]["final_energy"], j["rows"][1]["final_energy"]);  // threads do not change the result
  const Result missing = run("bench no-such-mesh --repeat 1");
  EXPECT_EQ(missing.code, 1);
  EXPECT_NE(missing.out.find("no-such-mesh: no such file"), std::string::npos) << missing.out;
}

}  // namespace

namespace {

TEST(Cli, RenderWritesAPngAndPicks) {
  const auto out = arap::test::scratch_dir() / "cactus.png";
  const Result r = run("render " + quoted(arap::test::source_dir() / "assets/cactus.obj") +
                       " --width 120 --height 90 --background 10,20,30 --validation --out " + quoted(out) +
                       " --pick 60,45 --pick 0.5,0.5");
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_TRUE(std::filesystem::exists(out));
  std::istringstream lines(r.out);
  std::string line;
  std::vector<nlohmann::json> picks;
  while (std::getline(lines, line))
    if (!line.empty() && line[0] == '{') picks.push_back(nlohmann::json::parse(line));
  ASSERT_EQ(picks.size(), 2u) << r.out;
  EXPECT_EQ(picks[0]["hit"], true);  // the image centre is the trunk
  for (const char* key : {"triangle", "vertex", "barycentric", "position", "depth"}) EXPECT_TRUE(picks[0].contains(key)) << key;
  EXPECT_EQ(picks[1], nlohmann::json({{"hit", false}}));  // a corner is empty
}

TEST(Cli, RenderErrors) {
  const std::string cactus = quoted(arap::test::source_dir() / "assets/cactus.obj");
  EXPECT_EQ(run("render " + cactus).code, 2);  // nothing to do
  EXPECT_EQ(run("render " + cactus + " --out x.png --camera \"eye=1,2\"").code, 2);
  EXPECT_EQ(run("render " + cactus + " --out x.png --background 300,0,0").code, 2);
  EXPECT_EQ(run("render " + cactus + " --pick 1").code, 2);
  const Result mismatch = run("render " + cactus + " --positions " + quoted(arap::test::source_dir() / "assets/bar.obj") +
                              " --out " + quoted(arap::test::scratch_dir() / "m.png"));
  EXPECT_EQ(mismatch.code, 1);
  EXPECT_NE(mismatch.out.find("bar.obj: has 650 vertices but"), std::string::npos) << mismatch.out;
}

}  // namespace
