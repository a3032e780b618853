#include "live/walk_writer.hpp"

#include <utility>

namespace stepcal::app {

LiveWalkWriter::LiveWalkWriter(std::vector<WalkRole> roles) : roles_(std::move(roles)), waiting_(roles_.size()) {
  for (const auto& r : roles_) chunkers_.emplace_back(r.chunking);
}

storage::Result<void> LiveWalkWriter::append(std::size_t r, const RawChunk& c) {
  const storage::ChunkData data{c.first_device_ns, c.last_device_ns, c.samples, c.lost_samples, c.bytes};
  if (auto s = recorder_->append(roles_[r].role, data); !s) return tl::unexpected(s.error());
  return {};
}

storage::Result<void> LiveWalkWriter::append_closed(std::size_t r) {
  auto chunks = chunkers_[r].take_chunks();
  if (!recorder_) {
    for (auto& c : chunks) waiting_[r].push_back(std::move(c));
    return {};
  }
  for (const auto& c : chunks) {
    if (auto a = append(r, c); !a) return a;
  }
  return {};
}

storage::Result<void> LiveWalkWriter::feed(std::size_t r, std::span<const std::uint8_t> bytes) {
  chunkers_.at(r).feed(bytes);
  return append_closed(r);
}

storage::Result<void> LiveWalkWriter::flush(std::size_t r) {
  if (auto a = append_closed(r); !a) return a;
  auto last = chunkers_.at(r).flush();
  if (!last) return {};
  if (!recorder_) {
    waiting_[r].push_back(std::move(*last));
    return {};
  }
  return append(r, *last);
}

storage::Result<std::int64_t> LiveWalkWriter::start(storage::Database& db, storage::NewWalk walk) {
  for (std::size_t r = 0; r < roles_.size() && r < walk.roles.size(); ++r) {
    walk.roles[r].role = roles_[r].role;
    walk.roles[r].header = chunkers_[r].header();
  }
  auto rec = storage::WalkRecorder::start(db, walk);
  if (!rec) return tl::unexpected(rec.error());
  recorder_.emplace(std::move(*rec));
  for (std::size_t r = 0; r < roles_.size(); ++r) {
    for (const auto& c : waiting_[r]) {
      const storage::ChunkData data{c.first_device_ns, c.last_device_ns, c.samples, c.lost_samples, c.bytes};
      if (auto s = recorder_->append(roles_[r].role, data); !s) return tl::unexpected(s.error());
    }
    waiting_[r].clear();
  }
  return recorder_->walk_id();
}

std::optional<std::int64_t> LiveWalkWriter::walk_id() const {
  if (!recorder_) return std::nullopt;
  return recorder_->walk_id();
}

storage::Result<storage::Walk> LiveWalkWriter::finish() {
  for (std::size_t r = 0; r < roles_.size(); ++r) {
    if (auto f = flush(r); !f) return tl::unexpected(f.error());
  }
  return recorder_->finish();
}

}  // namespace stepcal::app
