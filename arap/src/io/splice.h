#pragma once
// Writing a pose into a copy of the file it came from: the source's bytes with some spans replaced, and the
// numbers that replace them.
#include <Eigen/Core>
#include <array>
#include <charconv>
#include <cstddef>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include "arap/mesh.h"

namespace arap::io {

// Shortest decimal that reads back as the same value (double or float).
template <class T>
void put_shortest(std::string& out, T v) {
  std::array<char, 32> buf;
  const auto r = std::to_chars(buf.data(), buf.data() + buf.size(), v);
  out.append(buf.data(), r.ptr);
}

// The source's bytes with spans replaced, in increasing order; everything between them is copied as it is.
class Splice {
 public:
  explicit Splice(std::string_view source) : source_(source) { out_.reserve(source.size() + source.size() / 8); }
  // Replaces `length` bytes at `at` (at or after the end of the last replacement) with `with`.
  void replace(std::size_t at, std::size_t length, std::string_view with) {
    out_.append(source_.substr(copied_, at - copied_));
    out_.append(with);
    copied_ = at + length;
  }
  // A token that views the source.
  void replace(std::string_view token, std::string_view with) {
    replace(static_cast<std::size_t>(token.data() - source_.data()), token.size(), with);
  }
  // A number token replaced by `value`'s shortest decimal.
  void replace_number(std::string_view token, double value) {
    number_.clear();
    put_shortest(number_, value);
    replace(token, number_);
  }
  std::string finish() {
    out_.append(source_.substr(copied_));
    return std::move(out_);
  }

 private:
  std::string_view source_;
  std::string out_;
  std::string number_;
  std::size_t copied_ = 0;
};

// What a rewrite writes: the posed positions, and each vertex's rotation for the normals the file holds,
// fitted on first use so that a file without normals never pays for the fit.
class PoseToWrite {
 public:
  PoseToWrite(const Mesh& rest, const Positions& pose) : rest_(rest), pose_(pose) {}
  // Set when the copy goes to another folder than its source: a relative path the file names (an OBJ's
  // material library) is rewritten to reach the same file from there.
  std::filesystem::path source_folder, destination_folder;
  std::string relink(std::string_view relative_path) const;
  const Positions& positions() const { return pose_; }
  const Eigen::Matrix3d& rotation(int vertex);
  // `normal` turned by `summed_rotations` (the sum of rotation(v) over the face corners that use it: their
  // mean), at its own length; as it was where the sum leaves no direction (rotations that cancel).
  Eigen::Vector3d turn(const Eigen::Vector3d& normal, const Eigen::Matrix3d& summed_rotations) const;
  // Fails, naming the file, when the source holds another number of vertices than the pose.
  void require_vertices(long long count, const std::string& name) const;

 private:
  const Mesh& rest_;
  const Positions& pose_;
  std::vector<Eigen::Matrix3d> rotations_;
};

std::string rewrite_obj(const std::string& bytes, const std::string& name, PoseToWrite& pose);
std::string rewrite_off(const std::string& bytes, const std::string& name, PoseToWrite& pose);
std::string rewrite_ply(const std::string& bytes, const std::string& name, PoseToWrite& pose);

}  // namespace arap::io
