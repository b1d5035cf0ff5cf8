// Constraint files: the documented format, its round trip, and a clear error for each malformed entry.
#include <gtest/gtest.h>

#include <cmath>

#include "arap/constraints.h"
#include "test_support.h"

namespace arap {
namespace {

// n vertices along a line, so that each has a rest position of its own.
Positions line_of(int n) {
  Positions p = Positions::Zero(n, 3);
  for (int v = 0; v < n; ++v) p(v, 0) = v;
  return p;
}

std::string error_of(const std::string& text, int n = 10) {
  try {
    parse_constraints(text, line_of(n), "c.json");
  } catch (const Error& e) {
    return e.what();
  }
  return "no error";
}

TEST(Constraints, ParsesTheDocumentedFormat) {
  const Constraints c = parse_constraints(
      R"({"fixed": [0, 1, 1, 2], "handles": [{"vertex": 5, "position": [1.5, -2, 3e-3]}, {"vertex": 9, "position": [0, 0, 0]}]})",
      line_of(10), "c.json");
  EXPECT_EQ(c.fixed, (std::vector<int>{0, 1, 2}));  // duplicates among fixed are harmless and dropped
  ASSERT_EQ(c.handles.size(), 2u);
  EXPECT_EQ(c.handles[0].vertex, 5);
  EXPECT_EQ(c.handles[0].position, Eigen::Vector3d(1.5, -2, 3e-3));
  EXPECT_EQ(c.handle_vertices(), (std::vector<int>{5, 9}));
  EXPECT_EQ(parse_constraints("{}", line_of(3), "e.json").fixed.size(), 0u);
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
  EXPECT_EQ(load_constraints(mesh.parent_path() / "kept.JSON", line_of(3)).fixed, c.fixed);
}

TEST(Constraints, RoundTripIsExact) {
  Constraints c;
  c.fixed = {3, 1, 4};
  c.handles = {{7, Eigen::Vector3d(0.1 + 0.2, -1e-300, 123456.789012345678)}};
  const auto path = test::scratch_dir() / "round.json";
  save_constraints(path, c);
  const Constraints back = load_constraints(path, line_of(10));
  EXPECT_EQ(back.fixed, c.fixed);
  ASSERT_EQ(back.handles.size(), 1u);
  EXPECT_EQ(back.handles[0].position, c.handles[0].position);
}

// A rigid group's targets against the closed form of a quarter turn about z (x, y) -> (-y, x): about the
// group's rest centroid unless a centre is given, then translated; part of the way, the turn and the
// translation scaled alike. Groups are kept as numbered.
TEST(Constraints, ARigidGroupTurnsAboutItsCentroidThenTranslates) {
  Positions rest(6, 3);
  rest << 0, 0, 0, 1, 0, 0, 1, 2, 0, 3, 1, 5, -2, 4, 1, 7, 7, 7;
  const Constraints c = parse_constraints(
      R"({"fixed": [0], "handles": [{"vertex": 5, "position": [9, 8, 7], "group": 3},
          {"vertices": [1, 2, 3], "translate": [1, -2, 0.5], "rotate": {"axis": [0, 0, 2], "degrees": 90}, "group": 1},
          {"vertices": [4], "rotate": {"axis": [0, 0, -1], "degrees": -90, "centre": [1, 1, 1]}}]})",
      rest, "c.json");
  ASSERT_EQ(c.handles.size(), 5u);
  ASSERT_EQ(c.motions.size(), 2u);
  const auto quarter = [](const Eigen::Vector3d& p) { return Eigen::Vector3d(-p.y(), p.x(), p.z()); };
  const Eigen::Vector3d centroid = (rest.row(1) + rest.row(2) + rest.row(3)).transpose() / 3.0;
  EXPECT_EQ(c.handles[0].motion, -1);
  EXPECT_EQ(c.handles[0].group, 3);
  for (int k = 1; k <= 3; ++k) {
    const HandleTarget& h = c.handles[static_cast<std::size_t>(k)];
    EXPECT_EQ(h.vertex, k);
    EXPECT_EQ(h.group, 1);
    EXPECT_EQ(h.motion, 0);
    const Eigen::Vector3d expected = centroid + quarter(rest.row(k).transpose() - centroid) + Eigen::Vector3d(1, -2, 0.5);
    EXPECT_LT((h.position - expected).norm(), 1e-14) << "vertex " << k;
  }
  // -90 degrees about -z is +90 about z, about the given centre; no "group" is group 0.
  const Eigen::Vector3d centre(1, 1, 1);
  EXPECT_LT((c.handles[4].position - (centre + quarter(rest.row(4).transpose() - centre))).norm(), 1e-14);
  EXPECT_EQ(c.handles[4].group, 0);

  EXPECT_EQ(c.handle_positions_at(1, rest), c.handle_positions());
  const Positions start = c.handle_positions_at(0, rest);
  for (std::size_t h = 0; h < c.handles.size(); ++h)
    EXPECT_LT((start.row(static_cast<Eigen::Index>(h)) - rest.row(c.handles[h].vertex)).norm(), 1e-14) << "handle " << h;
  const Positions half = c.handle_positions_at(0.5, rest);
  EXPECT_LT((half.row(0) - (rest.row(5) + Eigen::RowVector3d(9, 8, 7)) / 2).norm(), 1e-14) << "a target of its own: the midpoint";
  const double s = std::sqrt(0.5);
  for (int k = 1; k <= 3; ++k) {
    const Eigen::Vector3d d = rest.row(k).transpose() - centroid;
    const Eigen::Vector3d expected = centroid + Eigen::Vector3d(s * (d.x() - d.y()), s * (d.x() + d.y()), d.z()) +
                                     Eigen::Vector3d(0.5, -1, 0.25);
    EXPECT_LT((half.row(k).transpose() - expected).norm(), 1e-14) << "vertex " << k << " half way: an eighth turn";
  }
}

// The editor's groups survive a save and a load.
TEST(Constraints, GroupsRoundTrip) {
  Constraints c;
  c.fixed = {0};
  c.handles = {{2, Eigen::Vector3d(1, 2, 3), 0}, {4, Eigen::Vector3d(4, 5, 6), 2}, {3, Eigen::Vector3d(0, 0, 1), 1}};
  const auto path = test::scratch_dir() / "groups.json";
  save_constraints(path, c);
  const Constraints back = load_constraints(path, line_of(5));
  ASSERT_EQ(back.handles.size(), 3u);
  for (std::size_t h = 0; h < 3; ++h) {
    EXPECT_EQ(back.handles[h].vertex, c.handles[h].vertex);
    EXPECT_EQ(back.handles[h].group, c.handles[h].group);
    EXPECT_EQ(back.handles[h].position, c.handles[h].position);
  }
}

TEST(Constraints, MalformedRigidGroupsAndGroupsNameTheEntry) {
  const auto expect_error = [](const std::string& text, const std::string& message) {
    const std::string e = error_of(text);
    EXPECT_NE(e.find(message), std::string::npos) << text << "\n -> " << e;
  };
  expect_error(R"({"handles": [{"vertices": []}]})", "c.json: handles[0].vertices: must be a non-empty array of vertex indices");
  expect_error(R"({"handles": [{"vertices": 3}]})", "handles[0].vertices: must be a non-empty array");
  expect_error(R"({"handles": [{"vertices": [1, 12]}]})", "handles[0].vertices[1]: vertex 12 is out of range");
  expect_error(R"({"fixed": [2], "handles": [{"vertices": [1, 2]}]})", "handles[0].vertices[1]: vertex 2 is also fixed");
  expect_error(R"({"handles": [{"vertex": 1, "position": [0, 0, 0]}, {"vertices": [3, 1]}]})",
               "handles[1].vertices[1]: vertex 1 is already a handle");
  expect_error(R"({"handles": [{"vertices": [1, 1]}]})", "handles[0].vertices[1]: vertex 1 is already a handle");
  expect_error(R"({"handles": [{"vertices": [1], "translate": [1, 2]}]})", "handles[0].translate: must be [x, y, z]");
  expect_error(R"({"handles": [{"vertices": [1], "rotate": {"axis": [0, 0, 1]}}]})",
               "handles[0].rotate: must be an object with 'axis' and 'degrees'");
  expect_error(R"({"handles": [{"vertices": [1], "rotate": {"axis": [0, 0, 0], "degrees": 5}}]})",
               "handles[0].rotate.axis: must be a non-zero direction");
  expect_error(R"({"handles": [{"vertices": [1], "rotate": {"axis": [0, 0, 1], "degrees": "5"}}]})",
               "handles[0].rotate.degrees: must be a number, found \"5\"");
  expect_error(R"({"handles": [{"vertices": [1], "rotate": {"axis": [0, 0, 1], "degrees": 5, "center": [0, 0, 0]}}]})",
               "handles[0].rotate: unknown key 'center' (expected 'axis', 'degrees' or 'centre')");
  expect_error(R"({"handles": [{"vertices": [1], "scale": 2}]})",
               "handles[0]: unknown key 'scale' (expected 'vertices', 'translate', 'rotate' or 'group')");
  expect_error(R"({"handles": [{"vertices": [1, 9], "rotate": {"axis": [0, 0, 1], "degrees": 180, "centre": [1.7e308, 0, 0]}}]})",
               "handles[0]: the motion takes vertex 1 to a non-finite position");
  // A whole turn ends where it began, but half way (deform --frames) it would overflow.
  expect_error(R"({"handles": [{"vertices": [1], "rotate": {"axis": [0, 1, 0], "degrees": 360, "centre": [1.7e308, 0, 0]}}]})",
               "handles[0]: the motion takes vertex 1 to a non-finite position");
  expect_error(R"({"handles": [{"vertex": 1, "position": [0, 0, 0], "group": -1}]})",
               "handles[0].group: must be an integer from 0 to 9, found -1");
  expect_error(R"({"handles": [{"vertex": 1, "position": [0, 0, 0], "group": 10}]})", "handles[0].group: must be an integer from 0 to 9");
  expect_error(R"({"handles": [{"vertices": [1], "group": 1.5}]})", "handles[0].group: must be an integer from 0 to 9, found 1.5");
  expect_error(R"({"handles": [{"position": [0, 0, 0]}]})",
               "handles[0]: must be an object with 'vertex' and 'position', or with 'vertices'");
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
