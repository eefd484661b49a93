#pragma once
/// The campaign hub: a task queue per model, dispatch to idle workers, results to the journal and the
/// result cache, failure policies. Stage code calls run_tasks() from its own thread; the MPI traffic
/// stays on the thread that called serve(). A worker that answers gets its next task at once; its
/// result is made durable by a writer thread (cache entries and journal records of all results that
/// arrived together, one flush each: group commit) before any stage sees it.
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <filesystem>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "mlfb/coupler/journal.hpp"
#include "mlfb/coupler/transport.hpp"

namespace mlfb::coupler {

/// What to do when a task fails.
struct FailurePolicy {
  enum class Action { kRetry, kSkip, kStop };
  Action action = Action::kStop;
  int retries = 0;            ///< retries with a new seed (kRetry); afterwards the task counts as skipped
  double time_limit_s = 0.0;  ///< per-task wall-clock limit; 0 = none
};

/// Parses "retry" | "skip" | "stop"; anything else is an InputError naming `where`.
FailurePolicy::Action parse_failure_action(const std::string& text, const std::string& where);

/// One task as a stage asks for it.
struct TaskRequest {
  std::string stage;                   ///< stage that asked (journal)
  std::string label;                   ///< human-readable point, e.g. "e=0.8 eps_s=0.1"
  std::string model;                   ///< model name (workers announce theirs)
  Json scene;                          ///< resolved parameters
  std::uint64_t seed = 0;              ///< seed of the first attempt
  Json input_hashes = Json::object();  ///< hashes of files the task reads (part of the key)
  Json unhashed = Json::object();      ///< scene keys sent to the model but not hashed (file paths)
  FailurePolicy policy;
};

/// Outcome of a request after its retries.
struct TaskOutcome {
  bool ok = false;
  std::string key;  ///< key of the attempt that produced this outcome
  Json observables = Json::object();
  std::vector<Record> records;
  std::string kind;    ///< failure kind: input, numerical, time_limit, exception, stopped
  std::string reason;  ///< failure reason
  int attempts = 0;    ///< attempts made (1 = no retry)
  bool from_cache = false;
};

/// Thrown by run_tasks() once a task with policy "stop" has failed.
class CampaignStopped : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Derives the seed of attempt `attempt` (0 = the given seed).
std::uint64_t derive_seed(std::uint64_t seed, const std::string& salt, std::uint64_t index);

/// Counters of one hub run (from the journal they can be recounted).
struct HubStats {
  long dispatched = 0;
  long finished_ok = 0;
  long failed = 0;
  long from_cache = 0;
  long from_journal = 0;  ///< failed attempts replayed from the journal of an earlier run
};

class Hub {
 public:
  /// `previous` is the journal of earlier runs of this campaign (failed attempts are not redone).
  Hub(std::filesystem::path dir, std::string code_version, Journal& journal,
      const std::vector<Json>& previous);

  /// Runs the requests (thread-safe; blocks). Identical tasks are served from the cache or share one
  /// run; failures follow each request's policy. Throws CampaignStopped after a "stop" failure.
  std::vector<TaskOutcome> run_tasks(const std::vector<TaskRequest>& requests);

  /// Handshakes every other rank of MPI_COMM_WORLD, runs `body` on a new thread and serves tasks
  /// until it returns; then stops the workers. Rethrows what `body` threw.
  void serve(const Role& role, const std::function<void(Hub&)>& body);

  Journal& journal() { return journal_; }
  /// The cached outcome of a finished task (observables, records), or nothing.
  std::optional<Json> cached(const std::string& key) const { return cache_.get(key); }
  HubStats stats() const;
  /// Number of accepted workers per model.
  std::map<std::string, int> workers() const;

 private:
  struct Batch;
  struct Job {
    TaskRequest request;
    std::string key;
    std::uint64_t seed = 0;
    int attempt = 0;
    std::vector<std::pair<std::shared_ptr<Batch>, std::size_t>> waiters;
  };
  struct Worker {
    int rank = 0;
    std::string model;
    bool busy = false;
    bool lost = false;
    std::shared_ptr<Job> job;
    double started = 0.0;
  };

  void submit_locked(std::shared_ptr<Job> job);
  void complete_locked(const std::shared_ptr<Job>& job, TaskOutcome outcome);
  struct Arrived {
    std::shared_ptr<Job> job;
    Message message;
    int worker = 0;
  };
  void handle_result_locked(Worker& w, Message m);
  void finish_result_locked(const std::shared_ptr<Job>& job, const Message& m);
  void writer_loop();
  void dispatch_locked();
  void check_limits_locked(double now);
  void write_status_locked(double now);

  std::filesystem::path dir_;
  std::string code_version_;
  Journal& journal_;
  ResultCache cache_;
  std::map<std::string, std::pair<std::string, std::string>> failed_before_;  ///< key -> (kind, reason)

  mutable std::mutex mutex_;
  std::condition_variable done_cv_;
  std::condition_variable wake_cv_;     ///< wakes the MPI thread (new tasks, results made durable)
  std::condition_variable writer_cv_;   ///< wakes the writer thread
  std::deque<Arrived> arrived_;         ///< results not yet durable
  std::vector<Json> dispatch_records_;  ///< dispatch journal records not yet written
  bool writing_ = false;                ///< the writer holds results it is making durable
  bool writer_quit_ = false;
  std::map<std::string, std::deque<std::shared_ptr<Job>>> queues_;  ///< by model
  std::map<std::string, std::shared_ptr<Job>> inflight_;            ///< by key
  std::map<int, Worker> workers_;                                   ///< by world rank
  std::map<std::string, double> progress_;                          ///< key -> fraction
  bool stopped_ = false;
  std::string stop_reason_;
  HubStats stats_;
  double last_status_ = -1.0;
};

}  // namespace mlfb::coupler
