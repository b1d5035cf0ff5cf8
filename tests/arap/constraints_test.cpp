// Constraint files: the documented format, its round trip, and a clear error for each malformed entry.
#include <gtest/gtest.h>

#include "arap/constraints.h"
#include "test_support.h"

namespace arap {
namespace {

std::string error_of(const std::string& text, int n = 10) {
  try {
    parse_constraints(text, n, "c.json");
  } catch (const Error& e) {
    return e.what();
  }
  return "no error";
}

TEST(Constraints, ParsesTheDocumentedFormat) {
  const Constraints c = parse_constraints(
      R"({"fixed": [0, 1, 1, 2], "handles": [{"vertex": 5, "position": [1.5, -2, 3e-3]}, {"vertex": 9, "position": [0, 0, 0]}]})",
      10, "c.json");
  EXPECT_EQ(c.fixed, (std::vector<int>{0, 1, 2}));  // duplicates among fixed are harmless and dropped
  ASSERT_EQ(c.handles.size(), 2u);
  EXPECT_EQ(c.handles[0].vertex, 5);
  EXPECT_EQ(c.handles[0].position, Eigen::Vector3d(1.5, -2, 3e-3));
  EXPECT_EQ(c.handle_vertices(), (std::vector<int>{5, 9}));
  EXPECT_EQ(parse_constraints("{}", 3, "e.json").fixed.size(), 0u);
}

// Constraints are JSON: a name that is not .json (most likely the open mesh's, left in the editor's path
// field) is refused and the file there stays.
TEST(Constraints, AreWrittenOnlyUnderAJsonName) {
  const auto mesh = test::write_file("kept.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n");
  Constraints c;
  c.fixed = {0};
  for (const char* name : {"kept.obj", "kept.OFF", "kept"}) {
    try {
      save_constraints(mesh.parent_path() / name, c);
      FAIL() << name;
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find("choose a name ending in .json"), std::string::npos) << e.what();
    }
  }
  EXPECT_EQ(test::read_file(mesh), "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n");
  save_constraints(mesh.parent_path() / "kept.JSON", c);
  EXPECT_EQ(load_constraints(mesh.parent_path() / "kept.JSON", 3).fixed, c.fixed);
}

TEST(Constraints, RoundTripIsExact) {
  Constraints c;
  c.fixed = {3, 1, 4};
  c.handles = {{7, Eigen::Vector3d(0.1 + 0.2, -1e-300, 123456.789012345678)}};
  const auto path = test::scratch_dir() / "round.json";
  save_constraints(path, c);
  const Constraints back = load_constraints(path, 10);
  EXPECT_EQ(back.fixed, c.fixed);
  ASSERT_EQ(back.handles.size(), 1u);
  EXPECT_EQ(back.handles[0].position, c.handles[0].position);
}

TEST(Constraints, MalformedEntriesNameTheFileAndTheEntry) {
  EXPECT_NE(error_of("{\"fixed\": [1,").find("c.json: not valid JSON"), std::string::npos);
  EXPECT_NE(error_of("[1, 2]").find("c.json: must be a JSON object"), std::string::npos);
  EXPECT_NE(error_of(R"({"fixd": []})").find("c.json: unknown key 'fixd'"), std::string::npos);
  EXPECT_NE(error_of(R"({"fixed": 3})").find("c.json: 'fixed' must be an array"), std::string::npos);
  EXPECT_NE(error_of(R"({"fixed": [1, "2"]})").find("c.json: fixed[1]: must be a vertex index (an integer), found \"2\""),
            std::string::npos);
  EXPECT_NE(error_of(R"({"fixed": [1.5]})").find("fixed[0]: must be a vertex index"), std::string::npos);
  EXPECT_NE(error_of(R"({"fixed": [10]})").find("c.json: fixed[0]: vertex 10 is out of range (the mesh has 10 vertices)"),
            std::string::npos);
  EXPECT_NE(error_of(R"({"fixed": [-1]})").find("vertex -1 is out of range"), std::string::npos);
  EXPECT_NE(
      error_of(R"({"handles": [{"vertex": 1}]})").find("c.json: handles[0]: must be an object with 'vertex' and 'position'"),
      std::string::npos);
  EXPECT_NE(error_of(R"({"handles": [{"vertex": 1, "position": [1, 2]}]})").find("handles[0].position: must be [x, y, z]"),
            std::string::npos);
  EXPECT_NE(error_of(R"({"handles": [{"vertex": 1, "position": [1, null, 2]}]})")
                .find("handles[0].position[1]: must be a number, found null"),
            std::string::npos);
  const std::string overflow = error_of(R"({"handles": [{"vertex": 1, "position": [1, 1e999, 2]}]})");
  EXPECT_NE(overflow.find("c.json: "), std::string::npos) << overflow;
  EXPECT_NE(overflow.find("1e999"), std::string::npos) << overflow;
  EXPECT_NE(
      error_of(R"({"fixed": [1], "handles": [{"vertex": 1, "position": [0, 0, 0]}]})").find("handles[0]: vertex 1 is also fixed"),
      std::string::npos);
  EXPECT_NE(error_of(R"({"handles": [{"vertex": 2, "position": [0, 0, 0]}, {"vertex": 2, "position": [0, 0, 0]}]})")
                .find("handles[1]: vertex 2 is already a handle"),
            std::string::npos);
  EXPECT_NE(
      error_of(R"({"handles": [{"vertex": 2, "position": [0, 0, 0], "weight": 1}]})").find("handles[0]: unknown key 'weight'"),
      std::string::npos);
}

}  // namespace
}  // namespace arap
