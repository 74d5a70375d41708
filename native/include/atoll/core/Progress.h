#pragma once
/// @file Progress.h
/// @brief Progress reporting and cooperative cancellation for long jobs.
#include <atomic>
#include <functional>

#include "atoll/core/Error.h"

namespace Atoll {

/// @brief Shared between a job and its caller: the caller may cancel, the job reports progress.
class JobControl {
 public:
  /// @brief Ask the job to stop at its next check.
  void cancel() { cancelled_.store(true); }
  bool cancelled() const { return cancelled_.load(); }
  /// @brief Fraction done in [0, 1].
  double progress() const { return progress_.load(); }
  /// @brief Called by the job: records progress, throws Cancelled if cancel() was called.
  void step(double fraction) {
    progress_.store(fraction);
    if (cancelled_.load()) throw Cancelled();
  }

 private:
  std::atomic<bool> cancelled_{false};
  std::atomic<double> progress_{0.0};
};

/// @brief Reports progress to an optional JobControl (null means nobody listens).
inline void reportProgress(JobControl* job, double fraction) {
  if (job) job->step(fraction);
}

}  // namespace Atoll
