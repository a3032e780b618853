#include "analysis/stored_walk_samples.hpp"

#include <fmt/core.h>

#include "exit_codes.hpp"
#include "input/xbus_samples.hpp"

namespace stepcal::app {

AnalysisError storage_failure(const storage::StorageError& error) {
  using storage::StorageErrc;
  const bool bad_file = error.code == StorageErrc::not_a_database || error.code == StorageErrc::corrupt ||
                        error.code == StorageErrc::too_new || error.code == StorageErrc::io;
  return {bad_file ? kExitBadInput : kExitFailure, error.to_string()};
}

tl::expected<storage::Walk, AnalysisError> walk_to_analyse(storage::Database& db, std::int64_t walk_id) {
  auto walk = storage::find_walk(db, walk_id);
  if (!walk) {
    if (walk.error().code == storage::StorageErrc::not_found) {
      return tl::unexpected(AnalysisError{
          kExitFailure, fmt::format("no walk {} in {}; see `stepcal walks list` for the stored walks", walk_id, db.path())});
    }
    return tl::unexpected(storage_failure(walk.error()));
  }
  auto live = storage::walk_is_being_recorded(db, walk_id);
  if (!live) return tl::unexpected(storage_failure(live.error()));
  if (*live) {
    return tl::unexpected(AnalysisError{
        kExitFailure, fmt::format("walk {} is being recorded right now; wait until the recording ends or stop it "
                                  "(Ctrl-C in its terminal), then try again",
                                  walk_id)});
  }
  return *walk;
}

tl::expected<bool, AnalysisError> walk_has_role(storage::Database& db, std::int64_t walk_id, storage::Role role) {
  auto roles = storage::walk_roles(db, walk_id);
  if (!roles) return tl::unexpected(storage_failure(roles.error()));
  for (const auto& r : *roles) {
    if (r.role == role) return r.samples > 0;
  }
  return false;
}

SampleSource stored_walk_samples(storage::Database& db, std::int64_t walk_id, storage::Role role) {
  SampleSource src;
  src.name = fmt::format("walk {} ({})", walk_id, storage::role_name(role));
  src.read = [&db, walk_id, role, name = src.name](const SampleSink& sink) -> tl::expected<SourceStats, AnalysisError> {
    // Stored walks always carry SampleTimeFine (the recorder and import refuse packets
    // without it), so no rate is needed to time them.
    XbusSampleDecoder decoder(0.0, sink);
    std::int64_t last_seq = -1;
    auto r = storage::for_each_chunk(db, walk_id, role, [&](const storage::ChunkView& c) {
      last_seq = c.seq;
      return decoder.feed(c.bytes);
    });
    if (!r) return tl::unexpected(storage_failure(r.error()));
    decoder.finish();
    if (decoder.error()) return tl::unexpected(AnalysisError{kExitBadInput, fmt::format("{}: {}", name, *decoder.error())});
    const XbusSampleStats st = decoder.stats();
    if (st.samples == 0 && !decoder.stopped()) {
      return tl::unexpected(AnalysisError{
          kExitBadInput, fmt::format("{}: no IMU samples in its {} stored chunk(s); the recording holds no "
                                     "acceleration and rate of turn for this sensor",
                                     name, last_seq + 1)});
    }
    std::string note = fmt::format("{} MTData2 packets in {} chunks, {} without acc/gyr, {} checksum errors", st.packets,
                                   last_seq + 1, st.without_imu, st.checksum_errors);
    if (st.clock_restarts > 0) {
      note += fmt::format("; the device clock restarted {} time(s) (bridged with a gap)", st.clock_restarts);
    }
    return SourceStats{st.samples, note, {}};
  };
  return src;
}

}  // namespace stepcal::app
