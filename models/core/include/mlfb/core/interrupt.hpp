#pragma once
/// Graceful stop of a long run on SIGINT (Ctrl-C) or SIGTERM (batch systems before they kill a job).
///
/// While an InterruptGuard lives, the first SIGINT or SIGTERM only records the signal; the model loop
/// polls interrupt_signal(), finishes its step, writes its outputs and a checkpoint and returns. The
/// handler is one-shot (SA_RESETHAND): a second signal of the same kind terminates the process as
/// usual, so a run that does not poll can still be stopped.
namespace mlfb {

/// Installs the SIGINT/SIGTERM handlers for its lifetime and restores the previous ones afterwards.
/// Clears a signal recorded before it was created. Not nestable (one per process at a time).
class InterruptGuard {
 public:
  InterruptGuard();
  ~InterruptGuard();
  InterruptGuard(const InterruptGuard&) = delete;
  InterruptGuard& operator=(const InterruptGuard&) = delete;
};

/// The signal received while an InterruptGuard was installed (SIGINT or SIGTERM), or 0.
int interrupt_signal();

}  // namespace mlfb
