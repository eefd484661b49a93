#pragma once
/// The closure database: one HDF5 file of closure versions (record.hpp), read by models through
/// validity-checked lookups and written by one writer at a time (lock file FILE.lock) through a
/// temporary file that replaces the database atomically (an interrupted write leaves the old file).
///
///   mlfb::closuredb::Database db("closures.h5", mlfb::closuredb::DomainPolicy::kError);
///   double mu = db.closure("emulsion_viscosity").at({{"eps_s", 0.5}});
#include <atomic>
#include <filesystem>
#include <map>
#include <memory>
#include <mutex>
#include <span>
#include <string>
#include <vector>

#include "mlfb/closuredb/record.hpp"

namespace mlfb::closuredb {

/// What a lookup outside a closure's validity domain does (the scene decides).
enum class DomainPolicy {
  kError,  ///< InputError naming the closure, the axis, the value and the domain
  kClamp,  ///< clamp the value onto the domain and count it (Closure::clamps, Database::clamp_report)
};

/// "error" -> kError, "clamp" -> kClamp; anything else is an InputError listing both.
DomainPolicy parse_domain_policy(const std::string& text);

/// Clamped lookups of one axis of one closure.
struct ClampRecord {
  std::string closure;
  int version = 0;
  std::string axis;
  long count = 0;    ///< lookups clamped on this axis
  double min_value;  ///< smallest requested value seen outside the domain
  double max_value;  ///< largest requested value seen outside the domain
  double lo, hi;     ///< the domain
};

/// A closure opened for lookups (a table interpolates multilinearly, a form evaluates its law).
class Closure {
 public:
  Closure(ClosureRecord record, DomainPolicy policy);

  /// Value at the named axis values: every axis must be given and no other name; outside the domain
  /// the policy decides. Thread-safe.
  double at(const std::map<std::string, double>& point) const;
  /// The same with the values in axis order (no name lookups; for hot loops).
  double at(std::span<const double> point) const;

  const ClosureRecord& record() const { return record_; }
  const std::string& name() const { return record_.name; }
  int version() const { return record_.version; }
  const std::vector<Axis>& axes() const { return record_.axes; }
  /// Fitted parameter of a form (InputError for an unknown name or a table).
  double parameter(const std::string& name) const;

  /// Lookups clamped so far, per axis (only with DomainPolicy::kClamp; axes never clamped are left out).
  std::vector<ClampRecord> clamps() const;

 private:
  double eval_form(std::span<const double> x) const;
  double eval_table(std::span<const double> x) const;

  ClosureRecord record_;
  DomainPolicy policy_;
  std::vector<int> law_slot_;     ///< form: for each law input, -1 fixed/default, else the axis index
  std::vector<double> law_args_;  ///< form: law inputs with parameters, fixed inputs and defaults filled
  struct ClampStats {
    long count = 0;
    double min_value = 0.0, max_value = 0.0;
  };
  mutable std::mutex clamp_mutex_;
  mutable std::vector<ClampStats> clamp_stats_;
};

/// A closure database opened for reading. The file is read whole at construction (it is small); it
/// may be replaced afterwards by a writer without affecting this object.
class Database {
 public:
  Database(const std::filesystem::path& path, DomainPolicy policy = DomainPolicy::kError);

  /// The newest version of closure `name`; an unknown name is an InputError listing the closures.
  const Closure& closure(const std::string& name) const;
  /// Version `version` of closure `name`.
  const Closure& closure(const std::string& name, int version) const;
  /// Closure names, sorted.
  std::vector<std::string> names() const;
  /// Every closure version, sorted by (name, version).
  std::vector<const Closure*> all() const;
  /// Clamped lookups of every closure so far.
  std::vector<ClampRecord> clamp_report() const;
  const std::filesystem::path& path() const { return path_; }

 private:
  std::filesystem::path path_;
  std::map<std::string, std::map<int, std::unique_ptr<Closure>>> closures_;
};

/// Exclusive right to write a database: FILE.lock created with O_CREAT|O_EXCL holding "pid host". A
/// live writer's lock is refused naming its pid and host; a lock left by a dead process on this host is
/// reported with the command that removes it (never broken silently).
class WriteLock {
 public:
  explicit WriteLock(const std::filesystem::path& db);
  ~WriteLock();
  WriteLock(const WriteLock&) = delete;
  WriteLock& operator=(const WriteLock&) = delete;
  /// The lock file of database `db`.
  static std::filesystem::path lock_path(const std::filesystem::path& db);

 private:
  std::filesystem::path lock_;
};

/// Writes a database: takes the lock, loads the existing file (unless `fresh`), collects records and
/// commit() writes them all to a temporary next to FILE, fsyncs it and renames it over FILE (then fsyncs
/// the directory).
/// The file content depends only on the records: sorted by (name, version), HDF5 time tracking off.
class Writer {
 public:
  explicit Writer(const std::filesystem::path& db, bool fresh = false);

  /// Adds or replaces version r.version of closure r.name (validated and sealed here). Version 0 means
  /// "next": the newest version if its content and lineage hashes equal r's, else newest + 1.
  /// Returns the version stored.
  int put(ClosureRecord r);
  /// Removes every version of closure `name` (InputError if there is none).
  void remove(const std::string& name);
  /// Newest stored version of `name`, 0 if none.
  int newest_version(const std::string& name) const;
  const std::map<std::pair<std::string, int>, ClosureRecord>& records() const { return records_; }
  /// Writes the database (atomic replace). The writer stays usable.
  void commit();

 private:
  std::filesystem::path path_;
  WriteLock lock_;
  std::map<std::pair<std::string, int>, ClosureRecord> records_;
};

/// Reads every closure record of a database file as stored (hashes not checked). A missing or
/// unreadable file or a wrong format is an InputError naming the file.
std::vector<ClosureRecord> read_records(const std::filesystem::path& path);

/// Writes `records` as a complete database file at `path` (no lock; Writer::commit uses it). The file is
/// written under a temporary name in the same directory and renamed over `path` when complete.
void write_records(const std::filesystem::path& path, const std::vector<ClosureRecord>& records);

/// The outcome of verifying one closure version.
struct VerifyIssue {
  std::string closure;
  int version = 0;
  bool content_ok = false;
  bool lineage_ok = false;
  std::string message;
};

/// Recomputes every closure's content and lineage hash and returns one entry per closure version
/// (content_ok/lineage_ok false where the stored hash does not match).
std::vector<VerifyIssue> verify_database(const std::filesystem::path& path);

}  // namespace mlfb::closuredb
