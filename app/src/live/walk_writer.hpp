#pragma once
// The storage side of a live recording: one FrameChunker per role fed with the bytes
// as they arrive, and the WalkRecorder they go into. The walk is created once every
// role has its header (after the first handshake of each device); chunks closed before
// that wait in memory and are appended then. From then on each chunk is appended in its
// own transaction as soon as it is closed (about a second of device time), so a killed
// process loses at most the last second.
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "live/frame_chunker.hpp"
#include "stepcal/storage/walk_recorder.hpp"

namespace stepcal::app {

struct WalkRole {
  storage::Role role = storage::Role::foot;
  FrameChunkerOptions chunking;
};

class LiveWalkWriter {
 public:
  explicit LiveWalkWriter(std::vector<WalkRole> roles);

  void new_connection(std::size_t r) { chunkers_.at(r).new_connection(); }
  // Bytes of role r; appends the chunks this closed (once the walk exists). Fails with the
  // storage error when an append fails (the chunk stays unwritten; what is stored stays).
  storage::Result<void> feed(std::size_t r, std::span<const std::uint8_t> bytes);
  // Stores role r's chunk in progress now (a disconnect; the end of the walk).
  storage::Result<void> flush(std::size_t r);

  [[nodiscard]] bool header_complete(std::size_t r) const { return chunkers_.at(r).header_complete(); }
  [[nodiscard]] bool span_complete(std::size_t r) const { return chunkers_.at(r).span_complete(); }
  [[nodiscard]] const FrameChunkerStats& stats(std::size_t r) const { return chunkers_.at(r).stats(); }

  // Creates the walk with every role's header; `walk.roles` gives the device fields (its
  // headers are filled in here, in the order of the roles given to the constructor).
  storage::Result<std::int64_t> start(storage::Database& db, storage::NewWalk walk);
  [[nodiscard]] bool started() const noexcept { return recorder_.has_value(); }
  [[nodiscard]] std::optional<std::int64_t> walk_id() const;
  // Flushes every role and marks the walk complete.
  storage::Result<storage::Walk> finish();

 private:
  storage::Result<void> append_closed(std::size_t r);
  storage::Result<void> append(std::size_t r, const RawChunk& c);

  std::vector<WalkRole> roles_;
  std::vector<FrameChunker> chunkers_;
  std::vector<std::vector<RawChunk>> waiting_;  // closed before the walk existed
  std::optional<storage::WalkRecorder> recorder_;
};

}  // namespace stepcal::app
