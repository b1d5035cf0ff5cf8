#pragma once
// The recovery file: the editor saves its session every few seconds while it changes, and removes the file
// when it closes normally, so a file that is still there after a crash (or a kill) can be restored.
//   recovery.json: {"format": "arap-recovery", "version": 1, "saved": ISO time, "mesh": absolute path,
//                   "vertices": N, "groups": G, "fixed": [...], "handles": [{"vertex", "group", "position"}],
//                   "solver": {...}, "view": {"up": "+z"}, "pose": "recovery.pose.ply"}
//   recovery.pose.ply beside it: the pose as a binary PLY (double coordinates, the mesh's triangles).
// Both are written atomically, the pose first.
#include <chrono>
#include <filesystem>
#include <optional>
#include <string>
#include <thread>

#include "arap/mesh.h"
#include "engine/editor/editor.h"

namespace engine {

struct Recovery {
  std::string mesh;  // the mesh file the session edits (absolute), empty for the bundled cactus
  std::string saved;  // when, in UTC (ISO 8601)
  EditSession session;
  std::string up = "+y";  // the view's up axis (parse_up_axis): a Z-up mesh comes back upright (a file without it: +y)
};

// $ARAP_RECOVERY, else $XDG_STATE_HOME/arap/recovery.json, else ~/.local/state/arap/recovery.json.
std::filesystem::path default_recovery_path();
std::filesystem::path pose_path_of(const std::filesystem::path& recovery);

// Writes both files (creating the folder); throws arap::Error naming the file on failure.
void save_recovery(const std::filesystem::path& path, const Recovery& r, const arap::Triangles& triangles);
// Reads both files; throws arap::Error naming the file for anything missing, malformed or inconsistent.
Recovery load_recovery(const std::filesystem::path& path);
void remove_recovery(const std::filesystem::path& path);

// Saves on a thread of its own, so that a large pose (416k vertices: 20 MB) never stalls a frame: at most
// every `interval`, only when the session changed, one write at a time.
class Autosave {
 public:
  Autosave(std::filesystem::path path, std::chrono::milliseconds interval) : path_(std::move(path)), interval_(interval) {}
  ~Autosave() { finish(); }
  Autosave(const Autosave&) = delete;
  Autosave& operator=(const Autosave&) = delete;

  // Called every frame; copies the session and starts a write when it is due.
  void update(const Editor& editor, const std::string& mesh_path);
  // Waits for the write in progress; the last error, if any (empty: none).
  void finish();
  const std::string& error() const { return error_; }
  const std::filesystem::path& path() const { return path_; }
  int saves() const { return saves_; }

 private:
  std::filesystem::path path_;
  std::chrono::milliseconds interval_;
  std::chrono::steady_clock::time_point last_{};
  std::uint64_t saved_version_ = 0;
  std::string saved_up_;  // (the up axis is not part of the session's version: switching it saves too)
  const void* saved_editor_ = nullptr;
  std::thread writer_;
  std::string error_, pending_error_;
  int saves_ = 0;
};

}  // namespace engine
