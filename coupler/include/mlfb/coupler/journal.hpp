#pragma once
/// The campaign journal (append-only JSON lines, fsync'd) and the content-addressed result cache (an
/// append-only pack of CBOR entries indexed by task key, fsync'd per group of results).
#include <cstdint>
#include <filesystem>
#include <map>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "mlfb/core/rundir.hpp"  // write_file_atomic
#include "mlfb/coupler/message.hpp"

namespace mlfb::coupler {

/// Append-only journal DIR/journal.jsonl. Each record gets "seq" (1, 2, ...). A durable append is
/// flushed to disk (fsync) before it returns, together with every record written before it. A torn
/// last line left by a kill is cut off when the journal opens.
class Journal {
 public:
  explicit Journal(const std::filesystem::path& file);
  ~Journal();
  Journal(const Journal&) = delete;
  Journal& operator=(const Journal&) = delete;

  /// Appends one record (thread-safe). `durable = false` only writes it (the next durable append
  /// flushes it too): for records that nothing relies on after a crash (dispatch).
  void append(Json record, bool durable = true);
  /// Appends several records with one write and (durable) one fsync: group commit.
  void append_batch(std::vector<Json> records, bool durable = true);

  /// Every complete record of a journal file (an absent file gives none).
  static std::vector<Json> read(const std::filesystem::path& file);

 private:
  std::mutex mutex_;
  int fd_ = -1;
  long seq_ = 0;
};

/// Content-addressed store of successful task results: the append-only pack DIR/results.pack of
/// entries  "MLFR" | u32 key length | u64 body length | key | CBOR body, indexed by key when the
/// cache opens. A torn last entry (a kill in the middle of an append) is ignored and overwritten by
/// the next append. Entries DIR/ab/abcdef....cbor of the earlier one-file-per-key layout are read too.
class ResultCache {
 public:
  explicit ResultCache(std::filesystem::path dir);
  ~ResultCache();
  ResultCache(const ResultCache&) = delete;
  ResultCache& operator=(const ResultCache&) = delete;

  /// The entry of `key` (thread-safe), or nothing (absent or unreadable: the task is recomputed).
  std::optional<Json> get(const std::string& key) const;
  /// Appends one entry and flushes it to disk (fdatasync) before returning.
  void put(const std::string& key, const Json& value);
  /// Appends several entries with one fdatasync (group commit).
  void put_batch(const std::vector<std::pair<std::string, Json>>& entries);
  /// Number of entries in the pack.
  std::size_t size() const;

 private:
  std::filesystem::path legacy_path(const std::string& key) const;
  std::filesystem::path dir_;
  mutable std::mutex mutex_;
  int fd_ = -1;
  std::uint64_t end_ = 0;  ///< end of the last complete entry (where the next one goes)
  std::map<std::string, std::pair<std::uint64_t, std::uint64_t>> index_;  ///< key -> (body offset, length)
};

/// Canonical text of a JSON value for hashing: object keys sorted, numbers by mlfb::canonical_double.
std::string canonical_json(const Json& j);

/// The task key: sha256 of canonical (model, scene, seed, code version, input file hashes).
std::string task_key(const std::string& model, const Json& scene, std::uint64_t seed,
                     const std::string& code_version, const Json& input_hashes);

}  // namespace mlfb::coupler
