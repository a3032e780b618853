#pragma once
// The samples of one role of a stored walk, decoded from its raw chunks through the same
// Xbus → sample conversion as .mtb files (input/xbus_samples.hpp), as a SampleSource for
// analyse_walk. Copes with what a live recording leaves behind: an interrupted walk
// (whatever chunks were stored), and a device clock that restarted mid-walk after a
// reconnect (bridged by DeviceClock: time goes on after the last sample, with a gap).
#include <cstdint>

#include <tl/expected.hpp>

#include "analysis/walk_analysis.hpp"
#include "stepcal/storage/database.hpp"
#include "stepcal/storage/roles.hpp"
#include "stepcal/storage/walks.hpp"

namespace stepcal::app {

// The walk, if it can be analysed now: not found → exit 1 with a hint to `stepcal walks
// list`; being recorded by a live recorder (this or another process) → exit 1 saying to
// wait or stop that recording. A walk still marked `recording` whose recorder died is fine.
[[nodiscard]] tl::expected<storage::Walk, AnalysisError> walk_to_analyse(storage::Database& db, std::int64_t walk_id);

// Whether the walk has samples of `role` (beyond its header chunk).
[[nodiscard]] tl::expected<bool, AnalysisError> walk_has_role(storage::Database& db, std::int64_t walk_id,
                                                              storage::Role role);

// Keeps a reference to `db`: it must outlive the source, and the source is read on the
// thread that owns `db`.
[[nodiscard]] SampleSource stored_walk_samples(storage::Database& db, std::int64_t walk_id, storage::Role role);

// The storage error as an analysis error: 3 when the database file itself is the problem.
[[nodiscard]] AnalysisError storage_failure(const storage::StorageError& error);

}  // namespace stepcal::app
