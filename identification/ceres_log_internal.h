#pragma once

// Ceres' own log lines kept off standard error (not installed).

#include <mutex>

#include <glog/logging.h>

namespace ampc::identification_internal {

/// Raises glog's minimum level to FATAL once per process (a level already higher is
/// kept). Ceres writes warnings and errors through glog ("Linear solver failure",
/// "Terminating: ...") even with logging_type SILENT, straight to stderr as raw library
/// text; a failed fit reaches the caller as its result (termination, fit) instead.
inline void QuietCeresLog() {
  static std::once_flag once;
  std::call_once(once, [] {
    if (FLAGS_minloglevel < google::GLOG_FATAL) FLAGS_minloglevel = google::GLOG_FATAL;
  });
}

}  // namespace ampc::identification_internal
