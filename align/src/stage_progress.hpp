#pragma once
/// Stage progress reported from worker threads (registration.hpp's progress callback).
#include <mutex>

#include "ukfpano/align/registration.hpp"

namespace ukfpano::align::detail {

/// Progress from worker threads: one callback at a time, in increasing `done`.
class StageProgress {
 public:
  StageProgress(const RegistrationOptions& o, const char* stage, std::size_t total)
      : o_(o), stage_(stage), total_(total) {}
  void step() {
    if (!o_.progress) return;
    std::lock_guard lock(m_);
    o_.progress(stage_, ++done_, total_);
  }

 private:
  const RegistrationOptions& o_;
  const char* stage_;
  std::size_t total_, done_ = 0;
  std::mutex m_;
};

}  // namespace ukfpano::align::detail
