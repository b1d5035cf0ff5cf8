// The `arap` executable: help, usage errors (exit 2), input errors (exit 1), info and convert.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <stb_image.h>

#include <fmt/format.h>

#include <array>
#include <cstdio>
#include <nlohmann/json.hpp>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <tuple>

#include "arap/constraints.h"
#include "arap/dense_arap.h"
#include "arap/mesh_io.h"
#include "engine/render/heat_map.h"
#include "engine/pinhole.h"
#include "test_support.h"

namespace {

struct Result {
  int code;
  std::string out;  // standard output and standard error together
};

// `prefix` goes before the executable (a cd, an env).
Result run(const std::string& args, const std::string& prefix = "") {
  const std::string command = prefix + std::string(ARAP_EXECUTABLE) + " " + args + " 2>&1";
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
  for (const char* sub : {"", "info ", "convert ", "generate ", "deform ", "bench ", "render ", "edit ", "profile "}) {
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
  for (const char* key : {"vertices", "triangles", "components", "boundary_loops", "non_manifold_edges", "non_manifold_vertices",
                          "degenerate_dropped", "bbox_min", "bbox_max", "mean_edge_length"})
    EXPECT_TRUE(j.contains(key)) << key;
  EXPECT_EQ(j["vertices"], 441);
  EXPECT_EQ(j["triangles"], 800);
  EXPECT_EQ(j["boundary_loops"], 1);
  EXPECT_EQ(j["bbox_min"][0], -1.0);
}

TEST(Cli, InfoMeasuresHowAPoseBendsTheMesh) {
  // assets/grid.obj (20 x 20 cells over [-1, 1]^2) folded 90 degrees along x = 0: the 20 edges of that line,
  // of length 0.1 each, are bent by every threshold.
  const auto grid = arap::test::source_dir() / "assets/grid.obj";
  arap::Mesh posed = arap::load_mesh(grid).mesh;
  for (Eigen::Index v = 0; v < posed.positions.rows(); ++v)
    if (posed.positions(v, 0) > 1e-9) posed.positions.row(v) = Eigen::RowVector3d(0, posed.positions(v, 1), posed.positions(v, 0));
  const auto pose = arap::test::scratch_dir() / "grid-folded.obj";
  arap::save_mesh(pose, posed);
  const Result r = run("info --json " + quoted(grid) + " --pose " + quoted(pose));
  ASSERT_EQ(r.code, 0) << r.out;
  const auto bend = nlohmann::json::parse(r.out)["bend"];
  ASSERT_EQ(bend["bent_edges"].size(), 4u) << r.out;
  for (const auto& e : bend["bent_edges"]) {
    EXPECT_EQ(e["edges"], 20) << e;
    EXPECT_NEAR(e["length"].get<double>(), 2.0, 1e-9) << e;
  }
  const Result text = run("info " + quoted(grid) + " --pose " + quoted(pose));
  EXPECT_NE(text.out.find("bent > 40  degrees   20 edges"), std::string::npos) << text.out;
  const Result other = run("info " + quoted(grid) + " --pose " + quoted(arap::test::source_dir() / "assets/bar.obj"));
  EXPECT_EQ(other.code, 1);
  EXPECT_NE(other.out.find("bar.obj: has "), std::string::npos) << other.out;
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
  // --subdivide: each level splits every triangle in four (the grid: 800 triangles, 441 vertices).
  const auto finer = arap::test::scratch_dir() / "grid2.off";
  ASSERT_EQ(run("convert " + quoted(arap::test::source_dir() / "assets/grid.obj") + " " + quoted(finer) + " --subdivide 2").code,
            0);
  const auto j = nlohmann::json::parse(run("info --json " + quoted(finer)).out);
  EXPECT_EQ(j["triangles"], 16 * 800);
  EXPECT_EQ(j["vertices"], 81 * 81);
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
  for (const char* key : {"vertices", "faces", "energy_type", "weights", "iterations", "converged", "energy", "precompute_ms",
                          "solve_ms", "ms_per_iteration"})
    EXPECT_TRUE(j.contains(key)) << key;
  EXPECT_EQ(j["energy_type"], "spokes");
  EXPECT_EQ(j["weights"], "uniform");
  EXPECT_EQ(j["vertices"], 650);
  EXPECT_EQ(j["energy"].size(), j["iterations"].get<std::size_t>() + 1);
  // An iteration's time is all of its parts, the acceleration's (L-BFGS's recursion, the default) included.
  EXPECT_GT(j["accelerate_ms"].get<double>(), 0.0);
  EXPECT_NEAR(j["ms_per_iteration"].get<double>() * j["iterations"].get<double>(),
              j["local_ms"].get<double>() + j["rhs_ms"].get<double>() + j["backsubstitution_ms"].get<double>() +
                  j["accelerate_ms"].get<double>(),
              1e-9);
  const Result info = run("info --json " + quoted(out));
  ASSERT_EQ(info.code, 0) << info.out;
  EXPECT_EQ(nlohmann::json::parse(info.out)["vertices"], 650);
}

// `--out` in the mesh's own format keeps what the file holds besides the vertices; another format cannot.
TEST(Cli, DeformOutKeepsTheSourceFileTextureCoordinatesAndMaterials) {
  std::string obj = "# a strip of quads with texture coordinates\nmtllib strip.mtl\n";
  for (int k = 0; k <= 8; ++k) obj += fmt::format("v 0 {} 0\nv 1 {} 0\nvt 0 {}\nvt 1 {}\n", k, k, k / 8.0, k / 8.0);
  obj += "usemtl cloth\n";
  for (int k = 0; k < 8; ++k)
    obj += fmt::format("f {0}/{0} {1}/{1} {2}/{2} {3}/{3}\n", 2 * k + 1, 2 * k + 2, 2 * k + 4, 2 * k + 3);
  const auto strip = arap::test::write_file("strip.obj", obj);
  arap::test::write_file("strip.mtl", "newmtl cloth\nKd 0.2 0.4 0.6\nmap_Kd cloth.png\n");
  std::filesystem::copy_file(arap::test::source_dir() / "tests/data/quirks/texture.png", arap::test::scratch_dir() / "cloth.png",
                             std::filesystem::copy_options::overwrite_existing);
  const auto constraints = arap::test::write_file(
      "strip.json", R"({"fixed": [0, 1, 2, 3], "handles": [{"vertex": 16, "position": [0, 7, 2]}, {"vertex": 17, "position": [1, 7, 2]}]})");
  const auto out = arap::test::scratch_dir() / "strip-posed.obj";
  const Result r = run("deform " + quoted(strip) + " --constraints " + quoted(constraints) + " --out " + quoted(out));
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_NE(r.out.find("strip-posed.obj: " + strip.string() + " with the vertices moved"), std::string::npos) << r.out;
  std::istringstream was(obj), is(arap::test::read_file(out));
  int moved = 0, lines = 0;
  for (std::string a, b; std::getline(was, a) && std::getline(is, b); ++lines) {
    if (a.rfind("v ", 0) == 0) moved += a != b;
    else EXPECT_EQ(b, a);
  }
  EXPECT_EQ(lines, 2 + 4 * 9 + 1 + 8);
  EXPECT_GT(moved, 8) << "the free half of the strip bent";
  const auto other = arap::test::scratch_dir() / "strip-posed.off";
  const Result off = run("deform " + quoted(strip) + " --constraints " + quoted(constraints) + " --out " + quoted(other));
  ASSERT_EQ(off.code, 0) << off.out;
  EXPECT_EQ(off.out.find("with the vertices moved"), std::string::npos) << off.out;
  // ... and says what it left out, and how to keep it.
  EXPECT_NE(off.out.find("strip-posed.off (positions, triangles and face colours: " + strip.string() +
                         "'s material libraries, texture coordinates, material assignments and polygons of 4 or more "
                         "corners are not in it; export as .obj to keep them)"),
            std::string::npos)
      << off.out;
  // info lists them with their counts, and convert says what it did not write.
  const Result info = run("info " + quoted(strip));
  EXPECT_NE(info.out.find("also holds          material libraries 1, texture coordinates 18, material assignments 1, "
                          "polygons of 4 or more corners 8\n"),
            std::string::npos)
      << info.out;
  EXPECT_NE(info.out.find("texture             cloth.png (2x2), on 16 of the triangles\n"), std::string::npos) << info.out;
  const nlohmann::json info_json = nlohmann::json::parse(run("info --json " + quoted(strip)).out);
  EXPECT_EQ(info_json["texture"], nlohmann::json({{"path", "cloth.png"}, {"width", 2}, {"height", 2}, {"textured_triangles", 16}}));
  const auto extras = info_json["extras"];
  ASSERT_EQ(extras.size(), 4u) << extras;
  EXPECT_EQ(extras[1]["what"], "texture coordinates");
  EXPECT_EQ(extras[1]["count"], 18);
  const Result converted = run("convert " + quoted(strip) + " " + quoted(arap::test::scratch_dir() / "strip.ply"));
  EXPECT_NE(converted.out.find("(18 vertices, 16 triangles, face colours; not " + strip.string() + "'s material libraries, texture "
                               "coordinates, material assignments and polygons of 4 or more corners)"),
            std::string::npos)
      << converted.out;
  const Result plain = run("info " + quoted(arap::test::scratch_dir() / "strip.ply"));
  EXPECT_NE(plain.out.find("also holds          nothing else\n"), std::string::npos) << plain.out;
  EXPECT_NE(plain.out.find("texture             none\n"), std::string::npos) << plain.out;
  EXPECT_TRUE(nlohmann::json::parse(run("info --json " + quoted(arap::test::scratch_dir() / "strip.ply")).out)["texture"].is_null());
  EXPECT_NE(plain.out.find("face colours        1 distinct\n"), std::string::npos) << "the cloth's Kd: " << plain.out;
}

TEST(Cli, DeformWritesTheSolvedPose) {
  // The written pose meets the constraints and has the energy the report ends with, measured by the
  // test's own reference (its cotangents, JacobiSVD rotations), so a rest pose or a stale iterate shows.
  const auto bar_path = arap::test::source_dir() / "assets/bar.obj";
  const arap::Mesh bar = arap::load_mesh(bar_path).mesh;
  const auto constraints = arap::test::write_file(
      "bend.json",
      R"({"fixed": [0, 1, 2, 3, 4, 5, 6], "handles": [{"vertex": 649, "position": [1.0, 4.0, 0.5]}, {"vertex": 640, "position": [1.2, 3.6, 0.4]}]})");
  for (const char* format : {"obj", "off", "ply"}) {
    const auto out = arap::test::scratch_dir() / (std::string("bent.") + format);
    const auto report = arap::test::scratch_dir() / "bent.json";
    const Result r = run("deform " + quoted(bar_path) + " --constraints " + quoted(constraints) +
                         " --iterations 40 --tolerance 0 --out " + quoted(out) + " --report " + quoted(report));
    ASSERT_EQ(r.code, 0) << r.out;
    const arap::Mesh posed = arap::load_mesh(out).mesh;
    ASSERT_EQ(posed.vertex_count(), bar.vertex_count());
    EXPECT_TRUE((posed.triangles.array() == bar.triangles.array()).all()) << format;
    for (int v = 0; v <= 6; ++v) EXPECT_EQ(posed.positions.row(v), bar.positions.row(v)) << format << ": fixed vertex " << v;
    EXPECT_LT((posed.positions.row(649) - Eigen::RowVector3d(1.0, 4.0, 0.5)).norm(), 1e-12) << format;
    EXPECT_LT((posed.positions.row(640) - Eigen::RowVector3d(1.2, 3.6, 0.4)).norm(), 1e-12) << format;
    const auto j = nlohmann::json::parse(arap::test::read_file(report));
    ASSERT_EQ(j["iterations"], 40);
    const double last = j["energy"].back().get<double>(), first = j["energy"].front().get<double>();
    arap::test::DenseArap reference(bar, arap::Energy::spokes_and_rims);
    reference.fit_rotations(posed.positions);
    EXPECT_NEAR(reference.energy(posed.positions), last, 1e-8 * last)
        << format << ": the written pose has the report's last energy";
    EXPECT_LT(last, 0.5 * first);
  }
}

// A half turn of the bar's top about its axis, in ten frames from rest, each solved from the one before:
// frame k's top is the closed-form turn by 18 k degrees, and the bar twists evenly, so that its middle ring
// turns by half as much and stays at its height.
TEST(Cli, DeformFramesTwistABarInEqualSteps) {
  const auto bar_path = arap::test::source_dir() / "assets/bar.obj";
  const arap::Mesh bar = arap::load_mesh(bar_path).mesh;
  nlohmann::json fixed = nlohmann::json::array(), top = nlohmann::json::array();
  std::vector<int> middle;
  for (int v = 0; v < bar.vertex_count(); ++v) {
    if (bar.positions(v, 1) < 0.01) fixed.push_back(v);
    if (bar.positions(v, 1) > 3.99) top.push_back(v);
    if (std::abs(bar.positions(v, 1) - 2) < 0.05) middle.push_back(v);
  }
  ASSERT_FALSE(middle.empty());
  const nlohmann::json doc = {{"fixed", fixed},
                              {"handles", {{{"vertices", top}, {"rotate", {{"axis", {0, 1, 0}}, {"degrees", 180}}}}}}};
  const auto constraints = arap::test::write_file("twist.json", doc.dump());
  const auto dir = arap::test::scratch_dir() / "twist";
  std::filesystem::create_directories(dir);
  const Result r = run("deform " + quoted(bar_path) + " --constraints " + quoted(constraints) + " --frames 10 --out " +
                       quoted(dir / "bar-#.obj") + " --report " + quoted(dir / "report.json"));
  ASSERT_EQ(r.code, 0) << r.out;
  const auto turn = [](const Eigen::RowVector3d& from, const Eigen::RowVector3d& to) {
    const double d = std::remainder(std::atan2(from.z(), from.x()) - std::atan2(to.z(), to.x()), 2 * M_PI);
    return d * 180 / M_PI;
  };
  for (int k = 1; k <= 10; ++k) {
    const auto path = dir / fmt::format("bar-{:02}.obj", k);  // ten frames: two digits
    ASSERT_TRUE(std::filesystem::exists(path)) << path;
    const arap::Positions p = arap::load_mesh(path).mesh.positions;
    const double a = 18.0 * k * M_PI / 180;
    for (const auto& v : top) {
      const Eigen::RowVector3d q = bar.positions.row(v.get<int>());
      const Eigen::RowVector3d expected(std::cos(a) * q.x() + std::sin(a) * q.z(), q.y(), -std::sin(a) * q.x() + std::cos(a) * q.z());
      EXPECT_LT((p.row(v.get<int>()) - expected).norm(), 1e-12) << "frame " << k << ", top vertex " << v;
    }
    double mean = 0;
    for (int v : middle) {
      mean += turn(bar.positions.row(v), p.row(v)) / static_cast<double>(middle.size());
      EXPECT_LT(std::abs(p(v, 1) - 2), 0.05) << "frame " << k << ": middle vertex " << v << " left its height";
    }
    EXPECT_NEAR(mean, 9.0 * k, 1.0) << "frame " << k << ": the middle turns by half the top's turn";
  }
  const auto report = nlohmann::json::parse(arap::test::read_file(dir / "report.json"));
  ASSERT_EQ(report["frames"].size(), 10u);
  for (int k = 0; k < 10; ++k) {
    EXPECT_EQ(report["frames"][k]["frame"], k + 1);
    EXPECT_TRUE(report["frames"][k]["converged"].get<bool>());
  }
  const Result unnumbered = run("deform " + quoted(bar_path) + " --constraints " + quoted(constraints) + " --frames 3 --out " +
                                quoted(dir / "bar.obj"));
  EXPECT_EQ(unnumbered.code, 2);
  EXPECT_NE(unnumbered.out.find("--out: with --frames, the name needs a run of '#'"), std::string::npos) << unnumbered.out;
  EXPECT_FALSE(std::filesystem::exists(dir / "bar.obj"));
}

TEST(Cli, DeformErrors) {
  const std::string bar = quoted(arap::test::source_dir() / "assets/bar.obj");
  const auto bad = arap::test::write_file("bad.json", R"({"fixed": [0, 650]})");
  const Result range = run("deform " + bar + " --constraints " + quoted(bad));
  EXPECT_EQ(range.code, 1);
  EXPECT_NE(range.out.find("bad.json: fixed[1]: vertex 650 is out of range (the mesh has 650 vertices)"), std::string::npos)
      << range.out;
  EXPECT_EQ(run("deform " + bar).code, 2);  // --constraints is required
  EXPECT_EQ(run("deform " + bar + " --constraints " + quoted(bad) + " --energy springs").code, 2);
  EXPECT_EQ(run("deform " + bar + " --constraints " + quoted(bad) + " --iterations -3").code, 2);
  EXPECT_EQ(run("deform " + bar + " --constraints " + quoted(bad) + " --threads many").code, 2);
}

}  // namespace

namespace {

TEST(Cli, BenchJsonRowsCarryTheDocumentedKeys) {
  const Result r =
      run("bench " + quoted(arap::test::source_dir() / "assets/bar.obj") + " --iterations 3 --repeat 1 --threads 1 2 --json");
  ASSERT_EQ(r.code, 0) << r.out;
  const auto j = nlohmann::json::parse(r.out);
  ASSERT_EQ(j["rows"].size(), 2u);
  for (const auto& row : j["rows"]) {
    for (const char* key : {"mesh", "vertices", "threads", "iterations", "precompute_ms", "refactor_ms", "ms_per_iteration",
                            "local_ms", "rhs_ms", "backsubstitution_ms", "accelerate_ms", "final_energy", "peak_rss_mb"})
      EXPECT_TRUE(row.contains(key)) << key;
    EXPECT_GT(row["refactor_ms"].get<double>(), 0.0);
    EXPECT_EQ(row["acceleration"], "none");  // the local-global map itself, by default
    EXPECT_EQ(row["accelerate_ms"].get<double>(), 0.0);
    EXPECT_EQ(row["vertices"], 650);
    EXPECT_EQ(row["iterations"], 3);
    EXPECT_GT(row["peak_rss_mb"].get<double>(), 0.0);
  }
  EXPECT_EQ(j["rows"][1]["threads"], 2);
  EXPECT_EQ(j["rows"][0]["final_energy"], j["rows"][1]["final_energy"]);  // threads do not change the result
  // With an acceleration, an iteration's time includes its own work (one run: the medians are of one value).
  const Result lbfgs = run("bench " + quoted(arap::test::source_dir() / "assets/bar.obj") +
                           " --iterations 20 --repeat 1 --threads 1 --accelerate lbfgs --json");
  ASSERT_EQ(lbfgs.code, 0) << lbfgs.out;
  const auto parsed = nlohmann::json::parse(lbfgs.out);
  const auto& row = parsed["rows"][0];
  EXPECT_GT(row["accelerate_ms"].get<double>(), 0.0);
  EXPECT_NEAR(row["ms_per_iteration"].get<double>(),
              row["local_ms"].get<double>() + row["rhs_ms"].get<double>() + row["backsubstitution_ms"].get<double>() +
                  row["accelerate_ms"].get<double>(),
              1e-9);
  const Result missing = run("bench no-such-mesh --repeat 1");
  EXPECT_EQ(missing.code, 1);
  EXPECT_NE(missing.out.find("no-such-mesh: no such file"), std::string::npos) << missing.out;
}

}  // namespace

namespace {

TEST(Cli, RenderWritesAPngAndPicks) {
  const auto out = arap::test::scratch_dir() / "cactus.png";
  const Result r =
      run("render " + quoted(arap::test::source_dir() / "assets/cactus.obj") +
          " --width 120 --height 90 --background 10,20,30 --validation --out " + quoted(out) + " --pick 60,45 --pick 0.5,0.5");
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
  // From a camera of --camera: the centre pixel's ray is the line from the eye to the target, so the hit
  // lies on it, its depth the eye's distance along it.
  const Result aimed = run("render " + quoted(arap::test::source_dir() / "assets/cactus.obj") +
                           " --width 120 --height 90 --camera 'eye=0.3,1.2,6 target=0.3,1.2,0' --pick 60,45");
  ASSERT_EQ(aimed.code, 0) << aimed.out;
  const auto hit = nlohmann::json::parse(aimed.out.substr(aimed.out.find('{')));
  ASSERT_EQ(hit["hit"], true) << aimed.out;
  EXPECT_NEAR(hit["position"][0].get<double>(), 0.3, 1e-5);
  EXPECT_NEAR(hit["position"][1].get<double>(), 1.2, 1e-5);
  EXPECT_NEAR(hit["depth"].get<double>(), 6.0 - hit["position"][2].get<double>(), 1e-4);
  const Result verbose = run("render " + quoted(arap::test::source_dir() / "assets/cactus.obj") + " --pick 1,1 --verbose");
  ASSERT_EQ(verbose.code, 0) << verbose.out;
  EXPECT_NE(verbose.out.find("(cpu): chosen"), std::string::npos) << "lavapipe is listed as chosen: " << verbose.out;
}

TEST(Cli, RenderColoursRigidityWithALegend) {
  // The cactus scaled by 1.2 has rigidity 6 (1.2 - 1)^2 = 0.24 at every vertex (spokes and rims): with the
  // scale's top at 0.48 the surface is viridis(0.5), with the automatic scale (the 99th percentile, 0.24)
  // viridis(1); shading scales the colour, so the channel ratios of the mesh's pixels tell them apart.
  const auto cactus = arap::test::source_dir() / "assets/cactus.obj";
  arap::Mesh scaled = arap::load_mesh(cactus).mesh;
  scaled.positions *= 1.2;
  const auto scaled_path = arap::test::scratch_dir() / "cactus-scaled.obj";
  arap::save_mesh(scaled_path.string(), scaled);
  for (const char* raster : {"compute", "hardware"})
    for (const auto& [colour_max, expected] : {std::pair{std::string(" --colour-max 0.48"), engine::viridis(0.5)},
                                               std::pair{std::string(), engine::viridis(1.0)}}) {
      const auto png = arap::test::scratch_dir() / "rigidity.png";
      const Result r = run("render " + quoted(cactus) + " --positions " + quoted(scaled_path) + " --colour rigidity" + colour_max +
                           " --raster " + raster + " --width 320 --height 240 --background 0,0,0 --validation --out " + quoted(png));
      ASSERT_EQ(r.code, 0) << r.out;
      EXPECT_NE(r.out.find(colour_max.empty() ? "colour scale 0 .. 0.24" : "colour scale 0 .. 0.48"), std::string::npos) << r.out;
      int iw = 0, ih = 0, channels = 0;
      unsigned char* image = stbi_load(png.string().c_str(), &iw, &ih, &channels, 3);
      ASSERT_NE(image, nullptr);
      std::vector<double> red, blue;  // over green, on the mesh (left of the legend)
      bool legend_top = false;
      for (int y = 0; y < ih; ++y)
        for (int x = 0; x < iw; ++x) {
          const unsigned char* p = image + 3 * (y * iw + x);
          if (x < iw * 2 / 3 && p[1] > 40) red.push_back(p[0] / double(p[1])), blue.push_back(p[2] / double(p[1]));
          legend_top |= x > iw * 2 / 3 && p[0] == 0xfd && p[1] == 0xe7 && p[2] == 0x25;
        }
      stbi_image_free(image);
      ASSERT_GT(red.size(), 500u) << raster;
      std::nth_element(red.begin(), red.begin() + red.size() / 2, red.end());
      std::nth_element(blue.begin(), blue.begin() + blue.size() / 2, blue.end());
      EXPECT_NEAR(red[red.size() / 2], expected[0] / expected[1], 0.08) << raster << colour_max;
      EXPECT_NEAR(blue[blue.size() / 2], expected[2] / expected[1], 0.08) << raster << colour_max;
      EXPECT_TRUE(legend_top) << "the legend's bar tops out at viridis(1)";
    }
  EXPECT_NE(run("render " + quoted(cactus) + " --colour heat --out x.png").code, 0);
}

// `arap render ARGS` at 320x240 on black into `png`: the medians, over the mesh's pixels, of red / blue left
// of the image's middle column and of blue / red right of it.
std::pair<double, double> red_blue_sides(const std::string& args, const std::filesystem::path& png) {
  const Result r = run("render " + args + " --width 320 --height 240 --background 0,0,0 --validation --out " + quoted(png));
  EXPECT_EQ(r.code, 0) << r.out;
  int iw = 0, ih = 0, channels = 0;
  unsigned char* image = stbi_load(png.string().c_str(), &iw, &ih, &channels, 3);
  if (image == nullptr) return std::pair{0.0, 0.0};
  std::vector<double> left, right;
  for (int y = 0; y < ih; ++y)
    for (int x = 0; x < iw; ++x) {
      const unsigned char* p = image + 3 * (y * iw + x);
      if (p[0] + p[1] + p[2] < 60) continue;  // the background
      if (x < iw / 2 - 4) left.push_back((p[0] + 1.0) / (p[2] + 1.0));
      if (x > iw / 2 + 4) right.push_back((p[2] + 1.0) / (p[0] + 1.0));
    }
  stbi_image_free(image);
  EXPECT_GT(left.size(), 300u) << args;
  EXPECT_GT(right.size(), 300u) << args;
  const auto median = [](std::vector<double>& v) {
    if (v.empty()) return 0.0;
    std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2), v.end());
    return v[v.size() / 2];
  };
  return std::pair{median(left), median(right)};
}

TEST(Cli, RenderInfoAndConvertShowAndKeepTheFileVertexColours) {
  // The cactus, red left of its box's centre and blue right of it: the default view (from +Z, framing the
  // box) puts the centre at the image's middle column, so the colours' sides are the image's.
  const auto cactus_path = arap::test::source_dir() / "assets/cactus.obj";
  const arap::Mesh cactus = arap::load_mesh(cactus_path).mesh;
  const double middle = 0.5 * (cactus.positions.col(0).minCoeff() + cactus.positions.col(0).maxCoeff());
  arap::Colours colours(cactus.vertex_count(), 3);
  for (int v = 0; v < cactus.vertex_count(); ++v)
    colours.row(v) = cactus.positions(v, 0) < middle ? Eigen::RowVector3f(1, 0.1f, 0.1f) : Eigen::RowVector3f(0.1f, 0.2f, 1);
  const auto coloured = arap::test::scratch_dir() / "cactus-rgb.obj";
  arap::save_mesh(coloured, cactus, colours);
  const auto png = arap::test::scratch_dir() / "cactus-rgb.png";
  const auto sides = [&](const std::string& args) { return red_blue_sides(args, png); };
  for (const char* raster : {" --raster compute", " --raster hardware"}) {
    for (const char* colour : {"", " --colour file"}) {
      const auto [left, right] = sides(quoted(coloured) + raster + colour);
      EXPECT_GT(left, 3.0) << raster << colour << ": red on the left";
      EXPECT_GT(right, 3.0) << raster << colour << ": blue on the right";
    }
    const auto [left, right] = sides(quoted(coloured) + raster + " --colour state");
    EXPECT_NEAR(left, 1.0, 0.3) << raster << ": one surface colour, a grey";
    EXPECT_NEAR(right, 1.0, 0.3) << raster;
  }
  const Result none = run("render " + quoted(cactus_path) + " --colour file --out " + quoted(png));
  EXPECT_NE(none.code, 0);
  EXPECT_NE(none.out.find("has no vertex colours, face colours or texture: use --colour state"), std::string::npos) << none.out;

  EXPECT_NE(run("info " + quoted(coloured)).out.find("vertex colours      2 distinct\n"), std::string::npos);
  EXPECT_NE(run("info " + quoted(cactus_path)).out.find("vertex colours      none\n"), std::string::npos);
  EXPECT_EQ(nlohmann::json::parse(run("info --json " + quoted(coloured)).out)["distinct_vertex_colours"], 2);
  // convert keeps them, and a subdivision's midpoints on the middle mix the two.
  const auto converted = arap::test::scratch_dir() / "cactus-rgb.ply";
  const Result convert = run("convert " + quoted(coloured) + " " + quoted(converted) + " --subdivide 1");
  ASSERT_EQ(convert.code, 0) << convert.out;
  EXPECT_NE(convert.out.find(", vertex colours)"), std::string::npos) << convert.out;
  const arap::LoadedMesh back = arap::load_mesh(converted);
  ASSERT_EQ(back.colours.rows(), back.mesh.vertex_count());
  EXPECT_TRUE(back.colours.topRows(cactus.vertex_count()).isApprox(colours, 1e-2f));
  EXPECT_EQ(nlohmann::json::parse(run("info --json " + quoted(converted)).out)["distinct_vertex_colours"], 3);
}

// As above with a colour a triangle, red where its centroid is left of the box's centre, blue right of it,
// in an OFF (which holds face colours) and a PLY converted from it.
TEST(Cli, RenderInfoAndConvertShowAndKeepTheFileFaceColours) {
  const auto cactus_path = arap::test::source_dir() / "assets/cactus.obj";
  const arap::Mesh cactus = arap::load_mesh(cactus_path).mesh;
  const auto coloured = arap::test::cactus_red_left_blue_right("cactus-faces.off");
  const auto png = arap::test::scratch_dir() / "cactus-faces.png";
  for (const char* raster : {" --raster compute", " --raster hardware"}) {
    for (const char* colour : {"", " --colour file"}) {
      const auto [left, right] = red_blue_sides(quoted(coloured) + raster + colour, png);
      EXPECT_GT(left, 3.0) << raster << colour << ": red on the left";
      EXPECT_GT(right, 3.0) << raster << colour << ": blue on the right";
    }
    const auto [left, right] = red_blue_sides(quoted(coloured) + raster + " --colour state", png);
    EXPECT_NEAR(left, 1.0, 0.3) << raster << ": one surface colour, a grey";
    EXPECT_NEAR(right, 1.0, 0.3) << raster;
  }
  // With green vertex colours as well: file draws them over the faces', face the faces' alone.
  arap::Colours green(cactus.vertex_count(), 3);
  green.rowwise() = Eigen::RowVector3f(0.1f, 1, 0.1f);
  const auto both = arap::test::cactus_red_left_blue_right("cactus-both.ply", green);
  for (const char* raster : {" --raster compute", " --raster hardware"}) {
    const auto [left, right] = red_blue_sides(quoted(both) + raster + " --colour file", png);
    EXPECT_NEAR(left, 1.0, 0.3) << raster << ": green, neither red nor blue";
    EXPECT_NEAR(right, 1.0, 0.3) << raster;
    const auto [face_left, face_right] = red_blue_sides(quoted(both) + raster + " --colour face", png);
    EXPECT_GT(face_left, 3.0) << raster;
    EXPECT_GT(face_right, 3.0) << raster;
  }
  const Result no_faces = run("render " + quoted(cactus_path) + " --colour face --out " + quoted(png));
  EXPECT_NE(no_faces.code, 0);
  EXPECT_NE(no_faces.out.find("has no face colours: use --colour state"), std::string::npos) << no_faces.out;
  const Result info = run("info " + quoted(coloured));
  EXPECT_NE(info.out.find("vertex colours      none\nface colours        2 distinct\n"), std::string::npos) << info.out;
  EXPECT_NE(run("info " + quoted(cactus_path)).out.find("face colours        none\n"), std::string::npos);
  EXPECT_EQ(nlohmann::json::parse(run("info --json " + quoted(coloured)).out)["distinct_face_colours"], 2);
  // convert keeps them in a PLY, each subdivided triangle with its parent's, and in an OBJ as materials.
  const auto converted = arap::test::scratch_dir() / "cactus-faces.ply";
  const Result convert = run("convert " + quoted(coloured) + " " + quoted(converted) + " --subdivide 1");
  ASSERT_EQ(convert.code, 0) << convert.out;
  EXPECT_NE(convert.out.find(" triangles, face colours)"), std::string::npos) << convert.out;
  const arap::LoadedMesh back = arap::load_mesh(converted);
  ASSERT_EQ(back.face_colours.rows(), 4 * cactus.triangle_count());
  EXPECT_EQ(nlohmann::json::parse(run("info --json " + quoted(converted)).out)["distinct_face_colours"], 2);
  const auto obj = arap::test::scratch_dir() / "cactus-faces.obj";
  const Result to_obj = run("convert " + quoted(coloured) + " " + quoted(obj));
  ASSERT_EQ(to_obj.code, 0) << to_obj.out;
  const auto library = arap::test::scratch_dir() / "cactus-faces.mtl";
  EXPECT_NE(to_obj.out.find(fmt::format(" triangles, face colours as materials in {})", library.string())), std::string::npos)
      << to_obj.out;
  EXPECT_EQ(arap::load_mesh(obj).face_colours, arap::load_mesh(coloured).face_colours);
  EXPECT_NE(run("info " + quoted(obj)).out.find("face colours        2 distinct\n"), std::string::npos);
}

// The cactus textured red left of the middle and blue right of it (its material's Kd green): render draws
// the texture by default, with --colour file or texture, in both rasters; state draws the grey; face the Kd.
TEST(Cli, RenderAndInfoShowTheFileTexture) {
  const auto textured = arap::test::cactus_textured_red_left_blue_right("cactus-textured.obj");
  const auto png = arap::test::scratch_dir() / "cactus-textured.png";
  for (const char* raster : {" --raster compute", " --raster hardware"}) {
    for (const char* colour : {"", " --colour file", " --colour texture"}) {
      const auto [left, right] = red_blue_sides(quoted(textured) + raster + colour, png);
      EXPECT_GT(left, 3.0) << raster << colour << ": red on the left";
      EXPECT_GT(right, 3.0) << raster << colour << ": blue on the right";
    }
    for (const char* colour : {" --colour state", " --colour face"}) {
      const auto [left, right] = red_blue_sides(quoted(textured) + raster + colour, png);
      EXPECT_NEAR(left, 1.0, 0.3) << raster << colour << ": grey or green, neither red nor blue";
      EXPECT_NEAR(right, 1.0, 0.3) << raster << colour;
    }
  }
  const Result none = run("render " + quoted(arap::test::source_dir() / "assets/cactus.obj") + " --colour texture --out " + quoted(png));
  EXPECT_NE(none.code, 0);
  EXPECT_NE(none.out.find("has no texture (an OBJ material's map_Kd): use --colour state"), std::string::npos) << none.out;
  const Result info = run("info " + quoted(textured));
  EXPECT_NE(info.out.find("texture             cactus-texture.ppm (8x1), on 3532 of the triangles\n"), std::string::npos) << info.out;
}

TEST(Cli, RenderDrawsThePoseWithItsConstraintColours) {
  // Deform the bar, then draw the posed mesh with its constraints: the fixed vertices show blue and the
  // handles orange at the pixels where the test's own camera model puts their posed positions.
  const auto bar_path = arap::test::source_dir() / "assets/bar.obj";
  const arap::Mesh bar = arap::load_mesh(bar_path).mesh;
  nlohmann::json c{{"fixed", nlohmann::json::array()}, {"handles", nlohmann::json::array()}};
  for (int v = 0; v < bar.vertex_count(); ++v) {
    if (bar.positions(v, 1) < 0.4) c["fixed"].push_back(v);
    if (bar.positions(v, 1) > 3.6)
      c["handles"].push_back(
          {{"vertex", v}, {"position", {bar.positions(v, 0) + 1.5, bar.positions(v, 1) - 0.5, bar.positions(v, 2)}}});
  }
  const auto constraints = arap::test::write_file("render-bend.json", c.dump());
  const auto posed_path = arap::test::scratch_dir() / "render-bent.obj";
  ASSERT_EQ(run("deform " + quoted(bar_path) + " --constraints " + quoted(constraints) + " --out " + quoted(posed_path)).code, 0);
  const auto png = arap::test::scratch_dir() / "render-bent.png";
  const int w = 240, h = 200;
  const Result r = run("render " + quoted(bar_path) + " --positions " + quoted(posed_path) + " --constraints " +
                       quoted(constraints) + " --width 240 --height 200 --background 0,0,0 --validation --out " + quoted(png));
  ASSERT_EQ(r.code, 0) << r.out;
  int iw = 0, ih = 0, channels = 0;
  unsigned char* image = stbi_load(png.string().c_str(), &iw, &ih, &channels, 3);
  ASSERT_NE(image, nullptr);
  ASSERT_EQ(iw, w);
  ASSERT_EQ(ih, h);
  const arap::Mesh posed = arap::load_mesh(posed_path).mesh;
  const engine::test::Pinhole camera = engine::test::Pinhole::default_for(posed.positions, w, h);
  const arap::Constraints loaded = arap::load_constraints(constraints, bar.positions);
  std::vector<int> role(static_cast<std::size_t>(bar.vertex_count()), 0);
  for (int v : loaded.fixed) role[static_cast<std::size_t>(v)] = 1;
  for (const auto& hv : loaded.handles) role[static_cast<std::size_t>(hv.vertex)] = 2;
  int checked[3] = {0, 0, 0};
  for (int v : engine::test::visible_vertices(posed.positions, posed.triangles, camera, 2.0)) {
    const Eigen::Vector2d px = camera.pixel(posed.positions.row(v).transpose());
    const unsigned char* rgb = image + 3 * (static_cast<int>(px.y()) * w + static_cast<int>(px.x()));
    const int red = rgb[0], blue = rgb[2], top = std::max({rgb[0], rgb[1], rgb[2]});
    const int k = role[static_cast<std::size_t>(v)];
    ++checked[k];
    if (k == 1) {
      EXPECT_GT(blue - red, top / 3) << "fixed vertex " << v << " at " << px.transpose();
    } else if (k == 2) {
      EXPECT_GT(red - blue, top / 3) << "handle vertex " << v << " at " << px.transpose();
    } else {
      EXPECT_LT(std::abs(red - blue), top / 4 + 2) << "free vertex " << v << " at " << px.transpose();
    }
  }
  stbi_image_free(image);
  EXPECT_GT(checked[0], 20);
  EXPECT_GT(checked[1], 5);
  EXPECT_GT(checked[2], 5);
}

// A sequence of poses drawn with one camera: the bar turned 0, 45 and 90 degrees about z and moved 0, 2.5 and 5
// along x. By default the camera frames
// them all (the test's camera model of their joint box puts each frame's bar where it is drawn, and no
// frame touches the image's edge); with a given camera each frame is the image of that pose alone.
TEST(Cli, RenderFramesDrawEveryPoseWithOneCamera) {
  const auto bar_path = arap::test::source_dir() / "assets/bar.obj";
  const arap::Mesh bar = arap::load_mesh(bar_path).mesh;
  const auto dir = arap::test::scratch_dir() / "render-frames";
  std::filesystem::create_directories(dir);
  arap::Positions all(3 * bar.vertex_count(), 3);
  for (int k = 1; k <= 3; ++k) {
    // Turned by 45 degrees a frame about z as well, so that the normals change from frame to frame.
    const double a = M_PI / 4 * (k - 1);
    arap::Positions moved = bar.positions;
    moved.col(0) = std::cos(a) * bar.positions.col(0) - std::sin(a) * bar.positions.col(1);
    moved.col(1) = std::sin(a) * bar.positions.col(0) + std::cos(a) * bar.positions.col(1);
    moved.col(0).array() += 2.5 * (k - 1);
    arap::save_pose(dir / fmt::format("moved-{}.obj", k), bar, moved, nullptr);
    all.middleRows((k - 1) * bar.vertex_count(), bar.vertex_count()) = moved;
  }
  const int w = 320, h = 160;
  const std::string common = "render " + quoted(bar_path) + " --width 320 --height 160 --background 0,0,0 --validation";
  const Result r = run(common + " --frames 3 --positions " + quoted(dir / "moved-#.obj") + " --out " + quoted(dir / "frame-#.png"));
  ASSERT_EQ(r.code, 0) << r.out;
  const engine::test::Pinhole camera = engine::test::Pinhole::default_for(all, w, h);
  const auto load = [&](const std::filesystem::path& png) {
    int iw = 0, ih = 0, channels = 0;
    unsigned char* image = stbi_load(png.string().c_str(), &iw, &ih, &channels, 3);
    EXPECT_NE(image, nullptr) << png;
    EXPECT_EQ(iw, w);
    EXPECT_EQ(ih, h);
    std::vector<unsigned char> pixels(image, image + (image ? 3 * w * h : 0));
    stbi_image_free(image);
    return pixels;
  };
  for (int k = 1; k <= 3; ++k) {
    const std::vector<unsigned char> image = load(dir / fmt::format("frame-{}.png", k));
    ASSERT_EQ(image.size(), static_cast<std::size_t>(3 * w * h));
    double lo = w, hi = 0;
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x) {
        const unsigned char* p = &image[static_cast<std::size_t>(3 * (y * w + x))];
        if (p[0] + p[1] + p[2] == 0) continue;
        EXPECT_TRUE(x > 0 && y > 0 && x < w - 1 && y < h - 1) << "frame " << k << " touches the edge at " << x << ", " << y;
        lo = std::min(lo, x + 0.5), hi = std::max(hi, x + 0.5);
      }
    double expected_lo = w, expected_hi = 0;
    for (int v = 0; v < bar.vertex_count(); ++v) {
      const double x = camera.pixel(all.row((k - 1) * bar.vertex_count() + v).transpose()).x();
      expected_lo = std::min(expected_lo, x), expected_hi = std::max(expected_hi, x);
    }
    EXPECT_NEAR(lo, expected_lo, 1.5) << "frame " << k;
    EXPECT_NEAR(hi, expected_hi, 1.5) << "frame " << k;
  }
  const std::string view = " --camera \"eye=6,2,12 target=2.5,2,0 up=0,1,0 fov=40\"";
  ASSERT_EQ(run(common + view + " --frames 3 --positions " + quoted(dir / "moved-#.obj") + " --out " + quoted(dir / "seen-#.png")).code, 0);
  for (int k = 1; k <= 3; ++k) {
    const auto alone = dir / fmt::format("alone-{}.png", k);
    ASSERT_EQ(run(common + view + " --positions " + quoted(dir / fmt::format("moved-{}.obj", k)) + " --out " + quoted(alone)).code, 0);
    // The clip planes follow the box the camera frames (every frame's, or one's), so a pixel or two may differ.
    const std::vector<unsigned char> seen = load(dir / fmt::format("seen-{}.png", k)), one = load(alone);
    ASSERT_EQ(seen.size(), one.size());
    int differ = 0;
    for (std::size_t i = 0; i < seen.size(); i += 3) differ += !std::equal(&seen[i], &seen[i] + 3, &one[i]);
    EXPECT_LE(differ, 8) << "frame " << k << ": pixels unlike the pose's own image";
  }
  const Result unnumbered = run(common + " --frames 3 --positions " + quoted(dir / "moved-1.obj") + " --out " + quoted(dir / "x-#.png"));
  EXPECT_EQ(unnumbered.code, 2);
  EXPECT_NE(unnumbered.out.find("--positions: with --frames, the name needs a run of '#'"), std::string::npos) << unnumbered.out;
  EXPECT_EQ(run(common + " --frames 3 --positions " + quoted(dir / "moved-#.obj") + " --pick 10,10").code, 2);
}

TEST(Cli, GenerateWritesEveryKind) {
  const auto dir = arap::test::scratch_dir() / "generated";
  const Result r = run("generate all --dir " + quoted(dir));
  ASSERT_EQ(r.code, 0) << r.out;
  for (const char* kind : {"bar", "cactus", "icosphere", "grid"}) {
    // What `generate` writes is what the project bundles.
    const std::string name = std::string(kind) + ".obj";
    EXPECT_EQ(arap::test::read_file(dir / name), arap::test::read_file(arap::test::source_dir() / "assets" / name)) << name;
  }
  const auto one = arap::test::scratch_dir() / "grid.off";
  ASSERT_EQ(run("generate grid --out " + quoted(one)).code, 0);
  EXPECT_EQ(nlohmann::json::parse(run("info --json " + quoted(one)).out)["vertices"], 441);
}

TEST(Cli, BenchSettleComparesTheMethodsAgainstOneEStar) {
  const Result r = run("bench --settle cow --threads 1 --json");
  ASSERT_EQ(r.code, 0) << r.out;
  const auto rows = nlohmann::json::parse(r.out.substr(r.out.find('{')))["rows"];
  ASSERT_EQ(rows.size(), 6u);
  EXPECT_EQ(rows[0]["acceleration"], "none");
  EXPECT_EQ(rows[1]["acceleration"], "anderson");
  EXPECT_EQ(rows[2]["acceleration"], "newton");
  EXPECT_EQ(rows[3]["acceleration"], "two-level");
  EXPECT_EQ(rows[4]["acceleration"], "hybrid");
  EXPECT_EQ(rows[5]["acceleration"], "lbfgs");
  double e_star = rows[0]["final_energy"].get<double>();
  for (const auto& row : rows) e_star = std::min(e_star, row["final_energy"].get<double>());
  for (const auto& row : rows) {
    EXPECT_EQ(row["ms"].size(), row["energy"].size());
    EXPECT_EQ(row["vertices"], 2904);
    EXPECT_DOUBLE_EQ(row["e_star"].get<double>(), e_star);
    EXPECT_TRUE(row["converged"].get<bool>());
    // Looser comes first, and no sooner than the start.
    const int loose = row["settle_iterations"]["1e-2"], tight = row["settle_iterations"]["1e-3"];
    EXPECT_GT(loose, 0);
    EXPECT_GE(tight, loose);
    EXPECT_GE(row["settle_ms"]["1e-3"].get<double>(), row["settle_ms"]["1e-2"].get<double>());
    // Each is the first iteration whose energy is within that fraction of E*, read off the curve.
    const std::vector<double> energy = row["energy"];
    ASSERT_EQ(energy.size(), row["iterations"].get<std::size_t>() + 1);
    for (const auto& [name, eps] : {std::pair{"1e-2", 1e-2}, std::pair{"1e-3", 1e-3}}) {
      const int k = row["settle_iterations"][name];
      EXPECT_LE(energy[static_cast<std::size_t>(k)] - e_star, eps * e_star) << name;
      EXPECT_GT(energy[static_cast<std::size_t>(k - 1)] - e_star, eps * e_star) << name;
    }
  }
  EXPECT_EQ(rows[0]["rejected_steps"], 0);
  EXPECT_LT(rows[1]["settle_iterations"]["1e-3"].get<int>(), rows[0]["settle_iterations"]["1e-3"].get<int>());
  EXPECT_LT(rows[2]["settle_iterations"]["1e-3"].get<int>(), rows[1]["settle_iterations"]["1e-3"].get<int>());
  EXPECT_GT(rows[2]["linear_solves"].get<int>(), rows[2]["iterations"].get<int>());
  EXPECT_EQ(rows[0]["linear_solves"], rows[0]["iterations"]);
  // --methods picks the rows.
  const Result one = run("bench --settle cow --threads 1 --methods newton --json");
  ASSERT_EQ(one.code, 0) << one.out;
  const auto only = nlohmann::json::parse(one.out.substr(one.out.find('{')))["rows"];
  ASSERT_EQ(only.size(), 1u);
  EXPECT_EQ(only[0]["acceleration"], "newton");
  EXPECT_EQ(run("bench --settle cow --methods gauss-seidel").code, 2);
}

TEST(Cli, DeformWithSmoothRotations) {
  const auto constraints = arap::test::write_file(
      "bar-smooth.json", R"({"fixed": [0, 1, 2, 3, 4, 5, 6], "handles": [{"vertex": 649, "position": [1.0, 4.0, 0.5]}]})");
  const auto report = arap::test::scratch_dir() / "smooth.json";
  const std::string base = "deform " + quoted(arap::test::source_dir() / "assets/bar.obj") + " --constraints " + quoted(constraints);
  const Result r = run(base + " --energy smooth-rotations --smoothness 0.05 --iterations 3000 --tolerance 1e-9 --report " + quoted(report));
  ASSERT_EQ(r.code, 0) << r.out;
  const nlohmann::json j = nlohmann::json::parse(arap::test::read_file(report));
  EXPECT_EQ(j["energy_type"], "smooth-rotations");
  EXPECT_EQ(j["smoothness"], 0.05);
  EXPECT_TRUE(j["converged"].get<bool>());
  EXPECT_NE(r.out.find("smooth-rotations / cotangent"), std::string::npos) << r.out;
  const Result bad = run(base + " --energy smooth-rotations --smoothness -1");
  EXPECT_NE(bad.code, 0);
  EXPECT_NE(bad.out.find("--smoothness"), std::string::npos) << bad.out;
}

TEST(Cli, ANumberOutOfItsRangeIsRefusedInOneLine) {
  // A usage error (exit 2) that names the flag and the value, not a range with DBL_MAX written out in full.
  const auto constraints = arap::test::write_file("bar-range.json", R"({"fixed": [0], "handles": [{"vertex": 649, "position": [1, 4, 0.5]}]})");
  const std::string base = "deform " + quoted(arap::test::source_dir() / "assets/bar.obj") + " --constraints " + quoted(constraints);
  for (const std::string flag : {"--tolerance -1", "--tolerance nan", "--tolerance inf", "--tolerance 1e", "--smoothness -0.5"}) {
    const Result r = run(base + " " + flag);
    EXPECT_EQ(r.code, 2) << flag << ": " << r.out;
    EXPECT_NE(r.out.find(flag.substr(0, flag.find(' ')) + ": must be"), std::string::npos) << r.out;
    EXPECT_NE(r.out.find("(got " + flag.substr(flag.find(' ') + 1) + ")"), std::string::npos) << r.out;
    EXPECT_LT(r.out.size(), 200u) << r.out;
  }
  const Result zero = run("render " + quoted(arap::test::source_dir() / "assets/bar.obj") + " --colour rigidity --colour-max 0");
  EXPECT_EQ(zero.code, 2) << zero.out;
  EXPECT_NE(zero.out.find("--colour-max: must be > 0 (got 0)"), std::string::npos) << zero.out;
}

TEST(Cli, DeformStartsFromAnInitialPose) {
  // From its own solution a solve has nothing left to do; a pose of another mesh is refused.
  const auto bar = arap::test::source_dir() / "assets/bar.obj";
  const auto constraints = arap::test::write_file(
      "bar-initial.json", R"({"fixed": [0, 1, 2, 3, 4, 5, 6], "handles": [{"vertex": 649, "position": [1.0, 4.0, 0.5]}]})");
  const auto solved = arap::test::scratch_dir() / "bar-solved.obj";
  const auto first = arap::test::scratch_dir() / "first.json", again = arap::test::scratch_dir() / "again.json";
  const std::string base = "deform " + quoted(bar) + " --constraints " + quoted(constraints) + " --tolerance 1e-9 --iterations 5000";
  ASSERT_EQ(run(base + " --out " + quoted(solved) + " --report " + quoted(first)).code, 0);
  const Result r = run(base + " --initial " + quoted(solved) + " --report " + quoted(again));
  ASSERT_EQ(r.code, 0) << r.out;
  const nlohmann::json a = nlohmann::json::parse(arap::test::read_file(first)), b = nlohmann::json::parse(arap::test::read_file(again));
  EXPECT_GT(a["iterations"].get<int>(), 10);
  EXPECT_LE(b["iterations"].get<int>(), 2);
  EXPECT_NEAR(b["energy"][0].get<double>(), a["energy"].back().get<double>(), 1e-9 * a["energy"].back().get<double>());
  const Result other = run(base + " --initial " + quoted(arap::test::source_dir() / "assets/cactus.obj"));
  EXPECT_EQ(other.code, 1);
  EXPECT_NE(other.out.find("cactus.obj: has 1768 vertices"), std::string::npos) << other.out;
}

TEST(Cli, DeformReportsTheMethod) {
  // The same bend by both methods: one fixed point (the energies agree), the plain one never rejects, and
  // Anderson gets there in fewer iterations.
  const auto constraints = arap::test::write_file(
      "bar-method.json", R"({"fixed": [0, 1, 2, 3, 4, 5, 6], "handles": [{"vertex": 649, "position": [1.0, 4.0, 0.5]}]})");
  nlohmann::json reports[2];
  const char* methods[2] = {"none", "anderson"};
  for (int k = 0; k < 2; ++k) {
    const auto report = arap::test::scratch_dir() / (std::string(methods[k]) + ".json");
    const Result r = run("deform " + quoted(arap::test::source_dir() / "assets/bar.obj") + " --constraints " +
                         quoted(constraints) + " --iterations 5000 --tolerance 1e-12 --history 4 --accelerate " + methods[k] +
                         " --report " + quoted(report));
    ASSERT_EQ(r.code, 0) << r.out;
    reports[k] = nlohmann::json::parse(arap::test::read_file(report));
    EXPECT_EQ(reports[k]["acceleration"], methods[k]);
    EXPECT_EQ(reports[k]["history"], 4);
    for (const char* key : {"rejected_steps", "accelerate_ms"}) EXPECT_TRUE(reports[k].contains(key)) << key;
  }
  EXPECT_EQ(reports[0]["rejected_steps"], 0);
  EXPECT_EQ(reports[0]["accelerate_ms"], 0.0);
  EXPECT_LT(reports[1]["iterations"].get<int>(), reports[0]["iterations"].get<int>());
  const double plain = reports[0]["energy"].back(), fast = reports[1]["energy"].back();
  EXPECT_NEAR(fast, plain, 1e-8 * plain);
  EXPECT_EQ(run("deform " + quoted(arap::test::source_dir() / "assets/bar.obj") + " --constraints " + quoted(constraints) +
                " --accelerate fast")
                .code,
            2);  // a usage error, as for any option value out of its set
}

TEST(Cli, BenchRenderReportsFrameTimes) {
  // Both rasters by default, a row each, in one run.
  const Result r = run("bench --render " + quoted(arap::test::source_dir() / "assets/cactus.obj") +
                       " --width 64 --height 48 --frames 4 --json");
  ASSERT_EQ(r.code, 0) << r.out;
  const auto j = nlohmann::json::parse(r.out.substr(r.out.find('{')));
  ASSERT_EQ(j["rows"].size(), 2u);
  for (const auto& row : j["rows"]) {
    for (const char* key :
         {"mesh", "vertices", "triangles", "width", "height", "raster", "wireframe", "frame_ms", "gpu_ms", "device"})
      EXPECT_TRUE(row.contains(key)) << key;
    EXPECT_EQ(row["vertices"], 1768);
    EXPECT_EQ(row["triangles"], 3532);
    EXPECT_EQ(row["frames"], 4);
    EXPECT_EQ(row["width"], 64);
    EXPECT_GT(row["frame_ms"]["p50"].get<double>(), 0.0);
    EXPECT_GE(row["frame_ms"]["p95"].get<double>(), row["frame_ms"]["p50"].get<double>());
    EXPECT_GE(row["gpu_ms"]["normals"].get<double>(), 0.0);
  }
  EXPECT_EQ(j["rows"][0]["raster"], "hardware");
  EXPECT_GT(j["rows"][0]["gpu_ms"]["mesh"].get<double>(), 0.0);
  EXPECT_EQ(j["rows"][1]["raster"], "compute");
  EXPECT_GT(j["rows"][1]["gpu_ms"]["raster"].get<double>(), 0.0);
  EXPECT_GT(j["rows"][1]["gpu_ms"]["shade"].get<double>(), 0.0);
  // One raster when asked; auto is compute on lavapipe (a CPU device).
  const Result one = run("bench --render cow.sub1 --width 32 --height 32 --frames 2 --raster auto --json");
  ASSERT_EQ(one.code, 0) << one.out;
  const auto rows = nlohmann::json::parse(one.out.substr(one.out.find('{')))["rows"];
  ASSERT_EQ(rows.size(), 1u);
  // Mesh names as in `arap bench`: a real mesh by name, subdivided.
  EXPECT_EQ(rows[0]["triangles"], 4 * 5804);
  EXPECT_EQ(rows[0]["raster"], "compute");
  EXPECT_NE(run("bench --render cow --raster sideways").code, 0);
  // A camera as `arap render --camera`, echoed in the row; a bad one is refused, the option named.
  const Result close = run("bench --render cow --width 32 --height 32 --frames 2 --raster compute --camera 'eye=0,0.2,0.9 fov=30' --json");
  ASSERT_EQ(close.code, 0) << close.out;
  EXPECT_EQ(nlohmann::json::parse(close.out.substr(close.out.find('{')))["rows"][0]["camera"], "eye=0,0.2,0.9 fov=30");
  EXPECT_EQ(rows[0]["camera"], "default");
  const Result bad = run("bench --render cow --frames 2 --camera 'eye=1,2'");
  EXPECT_NE(bad.code, 0);
  EXPECT_NE(bad.out.find("--camera"), std::string::npos) << bad.out;
}

// tests/data/bad/: every reader's failure modes, constraint files and editor scripts. catalogue.json holds
// each file's message; each is refused with exit code 1 and the one line "arap: error: FILE: MESSAGE".
// Meshes go to `arap info`, constraints to `arap deform` on the cactus, scripts to `arap edit` (which
// reads them before it needs a display).
TEST(Cli, EveryFileOfTheBadCatalogueIsRefusedWithItsMessage) {
  const std::filesystem::path dir = arap::test::source_dir() / "tests/data/bad";
  const nlohmann::json catalogue = nlohmann::json::parse(arap::test::read_file(dir / "catalogue.json"));
  std::set<std::string> files;
  for (const auto& entry : std::filesystem::recursive_directory_iterator(dir))
    if (entry.is_regular_file() && entry.path().filename() != "catalogue.json")
      files.insert(std::filesystem::relative(entry.path(), dir).string());
  std::set<std::string> listed;
  for (const auto& [file, message] : catalogue.items()) listed.insert(file);
  EXPECT_EQ(files, listed) << "every file in tests/data/bad/ has its message in catalogue.json, and only those";
  EXPECT_GE(listed.size(), 90u);
  const std::string cactus = quoted(arap::test::source_dir() / "assets/cactus.obj");
  for (const auto& [file, message] : catalogue.items()) {
    const std::string kind = file.substr(0, file.find('/'));
    const std::string args = kind == "constraints" ? "deform " + cactus + " --constraints " + file
                             : kind == "scripts"   ? "edit " + cactus + " --script " + file
                                                   : "info " + file;
    const Result r = run(args, "cd " + quoted(dir) + " && env -u DISPLAY -u WAYLAND_DISPLAY ");
    EXPECT_EQ(r.code, 1) << file << ": " << r.out;
    EXPECT_EQ(r.out, "arap: error: " + file + ": " + message.get<std::string>() + "\n") << file;
  }
}

// A write that fails leaves the old file whole and no temporary file beside it: a full disk (a 64 kB
// tmpfs) and a read-only folder (a read-only bind mount), each in a mount namespace of its own (unshare;
// the test is skipped where the machine allows none), and a missing folder.
TEST(Cli, FailedWritesKeepTheOldFileAndLeaveNothingBehind) {
  const auto dir = arap::test::scratch_dir() / "writes";
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir / "mnt");
  if (std::system("unshare -rm true 2>/dev/null") != 0) GTEST_SKIP() << "no mount namespaces here (unshare -rm)";
  const std::string old_mesh = quoted(arap::test::source_dir() / "assets/grid.obj");
  const std::string cactus = quoted(arap::test::source_dir() / "assets/cactus.obj");
  const std::string mnt = quoted(dir / "mnt");
  for (const std::string& mount : {"mount -t tmpfs -o size=64k tmpfs " + mnt,
                                  "mount --bind " + mnt + " " + mnt + " && cp " + old_mesh + " " + mnt +
                                      "/keep.obj && mount -o remount,bind,ro " + mnt}) {
    // The old file is the 16 kB grid; the new one, the 160 kB cactus, does not fit on the tmpfs.
    const std::string script = mount + " && { [ -f " + mnt + "/keep.obj ] || cp " + old_mesh + " " + mnt + "/keep.obj; } && " +
                               ARAP_EXECUTABLE + " convert " + cactus + " " + mnt + "/keep.obj; echo \"rc=$?\"; cmp -s " +
                               old_mesh + " " + mnt + "/keep.obj && echo same; ls -a " + mnt;
    std::string escaped;  // each ' closes the quoted script, adds a literal ' and reopens it
    for (const char c : script) escaped += c == '\'' ? std::string("'\\''") : std::string(1, c);
    const std::string command = "unshare -rm sh -c '" + escaped + "' 2>&1";
    FILE* pipe = ::popen(command.c_str(), "r");
    ASSERT_NE(pipe, nullptr);
    std::string out;
    std::array<char, 4096> buf;
    for (std::size_t n; (n = std::fread(buf.data(), 1, buf.size(), pipe)) > 0;) out.append(buf.data(), n);
    ::pclose(pipe);
    EXPECT_NE(out.find("rc=1"), std::string::npos) << out;
    EXPECT_NE(out.find("arap: error: " + (dir / "mnt/keep.obj").string() + ": "), std::string::npos) << out;
    EXPECT_TRUE(out.find("No space left on device") != std::string::npos || out.find("Read-only file system") != std::string::npos)
        << out;
    EXPECT_NE(out.find("same"), std::string::npos) << "the old file is whole: " << out;
    EXPECT_EQ(out.find(".tmp-"), std::string::npos) << "no temporary file is left: " << out;
  }
  const Result missing = run("convert " + cactus + " " + quoted(dir / "no/such/folder/x.obj"));
  EXPECT_EQ(missing.code, 1);
  EXPECT_NE(missing.out.find((dir / "no/such/folder/x.obj").string() + ": cannot write: No such file or directory"),
            std::string::npos)
      << missing.out;
}

// An output that cannot be written is refused before the work, not after a long solve or run.
TEST(Cli, OutputsThatCannotBeWrittenAreRefusedBeforeTheWork) {
  const std::string cactus = quoted(arap::test::source_dir() / "assets/cactus.obj");
  const auto constraints = arap::test::write_file("early.json", R"({"fixed": [0], "handles": [{"vertex": 9, "position": [0, 3, 0]}]})");
  const auto missing = arap::test::scratch_dir() / "no/such/folder";
  const auto folder = arap::test::scratch_dir();
  for (const auto& [args, path, message] : std::vector<std::tuple<std::string, std::string, std::string>>{
           {"deform " + cactus + " --constraints " + quoted(constraints) + " --out ", (missing / "p.obj").string(),
            "the folder '" + missing.string() + "' does not exist"},
           {"deform " + cactus + " --constraints " + quoted(constraints) + " --report ", (missing / "r.json").string(),
            "the folder '" + missing.string() + "' does not exist"},
           {"deform " + cactus + " --constraints " + quoted(constraints) + " --report ", folder.string(), "is a folder"},
           {"render " + cactus + " --out ", (missing / "i.png").string(), "the folder '" + missing.string() + "' does not exist"},
           {"profile " + cactus + " --frames 10 --csv ", (missing / "f.csv").string(),
            "the folder '" + missing.string() + "' does not exist"},
           {"render " + cactus + " --out ", (folder / "i.jpg").string(), ""},
           {"edit " + cactus + " --screenshot ", (folder / "cactus.obj").string(), ""}}) {
    const Result r = run(args + quoted(std::filesystem::path(path)));
    EXPECT_EQ(r.code, 1) << args << r.out;
    if (message.empty())  // an image under another extension (a mesh's name, left in the editor's path field)
      EXPECT_NE(r.out.find("arap: error: " + path + ": a screenshot is a PNG: choose a name ending in .png"), std::string::npos)
          << r.out;
    else
      EXPECT_NE(r.out.find("arap: error: " + path + ": cannot write: " + message), std::string::npos) << r.out;
    EXPECT_EQ(r.out.find("iterations"), std::string::npos) << "nothing was solved first: " << r.out;
  }
}

TEST(Cli, EditRefusesBadInputBeforeAnyWindow) {
  // No display is needed to be told what is wrong with the input.
  const Result missing = run("edit /nonexistent/mesh.off");
  EXPECT_EQ(missing.code, 1);
  EXPECT_NE(missing.out.find("/nonexistent/mesh.off"), std::string::npos) << missing.out;
  EXPECT_EQ(run("edit --width 0").code, 2);
}

TEST(Cli, RenderUpZShowsAZUpMeshAsTheYUpOneIsShown) {
  // The cactus turned (x, y, z) -> (x, -z, y), so that it stands along +Z: with --up z the default view looks
  // along +Y with +Z up, which is the untouched cactus' picture. The same pixel picks the same vertex.
  const auto turned_path = arap::test::cactus_standing_on_z("cactus-z-up.obj").second;
  const auto upright_png = arap::test::scratch_dir() / "upright.png", z_up_png = arap::test::scratch_dir() / "z-up.png";
  const std::string size = " --width 160 --height 120 --validation --pick 80,50 --out ";
  const Result upright = run("render " + quoted(arap::test::source_dir() / "assets/cactus.obj") + size + quoted(upright_png));
  const Result z_up = run("render " + quoted(turned_path) + " --up z" + size + quoted(z_up_png));
  ASSERT_EQ(upright.code, 0) << upright.out;
  ASSERT_EQ(z_up.code, 0) << z_up.out;
  const auto a = nlohmann::json::parse(upright.out.substr(upright.out.find('{')));
  const auto b = nlohmann::json::parse(z_up.out.substr(z_up.out.find('{')));
  ASSERT_EQ(a["hit"], true) << upright.out;
  EXPECT_EQ(b["vertex"], a["vertex"]);
  EXPECT_NEAR(b["position"][0].get<double>(), a["position"][0].get<double>(), 1e-5);
  EXPECT_NEAR(b["position"][1].get<double>(), -a["position"][2].get<double>(), 1e-5);
  EXPECT_NEAR(b["position"][2].get<double>(), a["position"][1].get<double>(), 1e-5);
  int w = 0, h = 0, channels = 0, w2 = 0, h2 = 0;
  unsigned char* first = stbi_load(upright_png.string().c_str(), &w, &h, &channels, 3);
  unsigned char* second = stbi_load(z_up_png.string().c_str(), &w2, &h2, &channels, 3);
  ASSERT_TRUE(first && second);
  ASSERT_EQ(w * h, w2 * h2);
  int differ = 0, drawn = 0;
  for (int i = 0; i < 3 * w * h; ++i) {
    differ += std::abs(int(first[i]) - int(second[i])) > 3;
    drawn += first[i] != 255;
  }
  stbi_image_free(first);
  stbi_image_free(second);
  EXPECT_GT(drawn, 3 * w * h / 20);
  EXPECT_LT(differ, 3 * w * h / 200) << "the same picture, lit alike";
  const Result bad = run("render " + quoted(turned_path) + " --up w --out x.png");
  EXPECT_EQ(bad.code, 2);
  EXPECT_NE(bad.out.find("up axis 'w' is not x, y or z"), std::string::npos) << bad.out;
  EXPECT_EQ(run("edit " + quoted(turned_path) + " --up 2").code, 2);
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

namespace {

std::vector<std::vector<std::string>> read_csv(const std::filesystem::path& path) {
  std::ifstream in(path);
  std::vector<std::vector<std::string>> rows;
  for (std::string line; std::getline(in, line);) {
    std::vector<std::string> row;
    std::stringstream s(line);
    for (std::string cell; std::getline(s, cell, ',');) row.push_back(cell);
    rows.push_back(row);
  }
  return rows;
}

}  // namespace

TEST(Cli, ProfileWritesAConsistentReportTraceCsvAndPlot) {
  // The editor's loop, offscreen, on the default circle drag for 60 frames (its first still phase is at
  // frames 64-93, so the drag is a burst of moves and the release at frame 59).
  const auto dir = arap::test::scratch_dir();
  const auto report = dir / "profile.json", trace = dir / "trace.json", csv = dir / "frames.csv", plot = dir / "frames.png";
  const auto cactus = arap::test::source_dir() / "assets/cactus.obj";
  const Result r = run("profile " + quoted(cactus) + " --frames 60 --width 320 --height 240 --threads 1 --validation --out " +
                       quoted(report) + " --trace " + quoted(trace) + " --csv " + quoted(csv) + " --plot " + quoted(plot));
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_NE(r.out.find("60 frames at 320x240"), std::string::npos) << r.out;
  std::ifstream in(report);
  const nlohmann::json j = nlohmann::json::parse(in);
  EXPECT_EQ(j["frames"], 60);
  const auto& f = j["frame_ms"];
  EXPECT_GT(f["p50"].get<double>(), 0.0);
  EXPECT_LE(f["p50"].get<double>(), f["p95"].get<double>());
  EXPECT_LE(f["p95"].get<double>(), f["p99"].get<double>());
  EXPECT_LE(f["p99"].get<double>(), f["max"].get<double>());
  for (const char* part : {"events", "update", "imgui", "record", "submit"}) EXPECT_TRUE(j["cpu_ms"].contains(part)) << part;
  for (const char* pass : {"normals", "raster", "shade", "pick", "panel"}) EXPECT_TRUE(j["gpu_ms"].contains(pass)) << pass;
  EXPECT_GT(j["gpu_ms"]["raster"].get<double>() + j["gpu_ms"]["shade"].get<double>(), 0.0);
  EXPECT_GT(j["solver_iterations_per_second"].get<double>(), 0.0);
  EXPECT_EQ(j["width"], 320);
  EXPECT_EQ(j["height"], 240);
  EXPECT_TRUE(j["device"].contains("name") && j["device"].contains("driver") && j["device"].contains("kind"));
  EXPECT_TRUE(j.contains("cpus") && j.contains("mesh") && j.contains("raster"));

  // The CSV: a row per frame, in order, the parts within the frame, no pose newer than its request.
  const auto rows = read_csv(csv);
  ASSERT_EQ(rows.size(), 61u);
  const auto col = [&](const std::string& name) {
    return static_cast<std::size_t>(std::find(rows[0].begin(), rows[0].end(), name) - rows[0].begin());
  };
  const std::size_t start = col("start_ms"), frame_ms = col("frame_ms"), posted = col("posted"), shown = col("shown");
  ASSERT_LT(shown, rows[0].size());
  for (std::size_t i = 1; i < rows.size(); ++i) {
    EXPECT_EQ(std::stoll(rows[i][0]), static_cast<long long>(i - 1));
    double parts = 0;
    for (const char* p : {"cpu_events_ms", "cpu_update_ms", "cpu_imgui_ms", "cpu_record_ms", "cpu_submit_ms"})
      parts += std::stod(rows[i][col(p)]);
    EXPECT_LE(parts, std::stod(rows[i][frame_ms]) + 0.01) << "frame " << i - 1;
    EXPECT_LE(std::stoull(rows[i][shown]), std::stoull(rows[i][posted]));
  }
  // The solver latency recomputed from the rows: from each frame that posted a new request to the end of
  // the first frame that shows it or a newer one.
  std::vector<double> latencies;
  for (std::size_t i = 2; i < rows.size(); ++i) {
    const auto k = std::stoull(rows[i][posted]);
    if (k == std::stoull(rows[i - 1][posted])) continue;
    for (std::size_t g = i; g < rows.size(); ++g)
      if (std::stoull(rows[g][shown]) >= k) {
        latencies.push_back(std::stod(rows[g][start]) + std::stod(rows[g][frame_ms]) - std::stod(rows[i][start]));
        break;
      }
  }
  ASSERT_GT(latencies.size(), 20u) << "the drag posts a request per frame";
  std::sort(latencies.begin(), latencies.end());
  EXPECT_EQ(j["solver_latency_ms"]["count"].get<std::size_t>(), latencies.size());
  EXPECT_NEAR(j["solver_latency_ms"]["p50"].get<double>(), latencies[(latencies.size() + 1) / 2 - 1], 0.01);
  EXPECT_LE(j["solver_latency_ms"]["p50"].get<double>(), j["solver_latency_ms"]["p95"].get<double>());

  // The trace: three named tracks with slices, and a flow arrow per answered input.
  std::ifstream tin(trace);
  const nlohmann::json t = nlohmann::json::parse(tin);
  std::map<int, std::string> names;
  std::map<int, int> slices;
  int starts = 0, finishes = 0;
  std::set<std::string> solver_names;
  std::map<std::string, double> solver_us;  // the time in each part of the iterations
  for (const auto& e : t["traceEvents"]) {
    const std::string ph = e["ph"];
    if (ph == "M" && e["name"] == "thread_name") names[e["tid"].get<int>()] = e["args"]["name"];
    if (ph == "X") {
      ++slices[e["tid"].get<int>()];
      EXPECT_GE(e["dur"].get<double>(), 0.0);
      if (e["tid"] == 3) solver_names.insert(e["name"].get<std::string>().substr(0, 7));
      if (e["tid"] == 3) solver_us[e["name"].get<std::string>()] += e["dur"].get<double>();
    }
    starts += ph == "s";
    finishes += ph == "f";
  }
  // The GPU passes at their calibrated timestamps (lavapipe has VK_EXT_calibrated_timestamps): each lies
  // within the UI frame that submitted it, so a wrong offset or scale of the device clock shows.
  std::vector<std::pair<double, double>> frame_spans;
  for (const auto& e : t["traceEvents"])
    if (e["ph"] == "X" && e["tid"] == 1 && e["name"].get<std::string>().rfind("frame ", 0) == 0)
      frame_spans.emplace_back(e["ts"].get<double>(), e["ts"].get<double>() + e["dur"].get<double>());
  int calibrated = 0, inside = 0;
  for (const auto& e : t["traceEvents"]) {
    if (e["ph"] != "X" || e["tid"] != 2 || !e["args"]["calibrated"].get<bool>()) continue;
    ++calibrated;
    const double a = e["ts"].get<double>(), b = a + e["dur"].get<double>();
    inside += std::any_of(frame_spans.begin(), frame_spans.end(),
                          [&](const auto& f) { return a >= f.first - 500.0 && b <= f.second + 500.0; });  // 0.5 ms slack
  }
  EXPECT_GT(calibrated, 60);
  EXPECT_EQ(inside, calibrated);
  EXPECT_EQ(names[1], "UI thread");
  EXPECT_EQ(names[2], "GPU");
  EXPECT_EQ(names[3], "solver thread");
  EXPECT_GE(slices[1], 60 * 6);  // each frame and its five parts
  EXPECT_GT(slices[2], 0);
  EXPECT_GT(slices[3], 0);
  for (const char* kind : {"request", "iterati", "local s", "solve", "right-h"}) EXPECT_EQ(solver_names.count(kind), 1u) << kind;
  for (const char* part : {"local step", "solve", "right-hand side"}) EXPECT_GT(solver_us[part], 0.0) << part;
  EXPECT_EQ(starts, static_cast<int>(latencies.size()));
  EXPECT_EQ(finishes, starts);

  int w = 0, h = 0, channels = 0;
  unsigned char* image = stbi_load(plot.string().c_str(), &w, &h, &channels, 3);
  ASSERT_NE(image, nullptr);
  int white = 0, red = 0;
  for (int p = 0; p < w * h; ++p) {
    white += image[3 * p] == 240 && image[3 * p + 1] == 240 && image[3 * p + 2] == 240;  // the frame-time line
    red += image[3 * p] == 230 && image[3 * p + 1] == 60 && image[3 * p + 2] == 60;      // the 16.7 ms line
  }
  stbi_image_free(image);
  EXPECT_EQ(w, 1200);
  EXPECT_EQ(h, 600);
  EXPECT_GT(white, 100);
  EXPECT_GT(red, 100);
}

TEST(Cli, ProfileRefusesWhatItCannotRun) {
  const auto cactus = arap::test::source_dir() / "assets/cactus.obj";
  EXPECT_EQ(run("profile no-such-mesh.off --frames 10").code, 1);
  EXPECT_EQ(run("profile " + quoted(cactus) + " --frames 2").code, 2);  // fewer than the script needs
  const auto empty = arap::test::scratch_dir() / "no-handles.json";
  std::ofstream(empty) << R"({"fixed": [0], "handles": []})";
  const Result r = run("profile " + quoted(cactus) + " --frames 20 --constraints " + quoted(empty));
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.out.find("needs a handle"), std::string::npos) << r.out;
  // CGAL's pyramid.off: the bench protocol's one handle (the highest in y, the last of two) is the back
  // corner of the square base at x = -1, behind the front corner from +Z. A press there would orbit, and
  // the report would measure no drag at all.
  const auto pyramid = arap::test::write_file("pyramid.off", "OFF\n5 5 0\n-1 -0.5 -0.5\n-1 -0.5 0.5\n-1 0.5 0.5\n-1 0.5 -0.5\n1 0 0\n"
                                                             "3 1 0 4\n3 2 1 4\n3 3 2 4\n3 0 3 4\n4 0 1 2 3\n");
  const Result hidden = run("profile " + quoted(pyramid) + " --frames 20");
  EXPECT_EQ(hidden.code, 1);
  EXPECT_NE(hidden.out.find("pyramid.off: the default drag needs a handle vertex in view of the default camera"), std::string::npos)
      << hidden.out;
  // With the handle in front (the protocol turned upside down by a --constraints file: vertex 2), it drags.
  const auto front = arap::test::scratch_dir() / "pyramid-front.json";
  std::ofstream(front) << R"({"fixed": [0], "handles": [{"vertex": 2, "position": [-1, 0.5, 0.5]}]})";
  const auto report = arap::test::scratch_dir() / "pyramid.json";
  const Result dragged = run("profile " + quoted(pyramid) + " --frames 40 --constraints " + quoted(front) + " --out " + quoted(report));
  ASSERT_EQ(dragged.code, 0) << dragged.out;
  EXPECT_GT(nlohmann::json::parse(arap::test::read_file(report))["solver_latency_ms"]["count"].get<int>(), 10) << dragged.out;
}
