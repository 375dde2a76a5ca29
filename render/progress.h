// SPDX-License-Identifier: MIT
// A one-line progress bar on stderr, drawn only when stderr is a terminal
// (so logs and CI output stay clean) and not asked to be quiet. Update and
// Finish may be called from several threads.
#pragma once

#include <chrono>
#include <mutex>
#include <string>

namespace irtrack::render {

bool StderrIsTerminal();

class ProgressBar {
 public:
  // Draws nothing unless `enabled`.
  ProgressBar(std::string label, long long total, bool enabled);
  ~ProgressBar();
  ProgressBar(const ProgressBar&) = delete;
  ProgressBar& operator=(const ProgressBar&) = delete;

  // Redraws at most every kRedrawInterval (and always at the end).
  void Update(long long done);
  // Ends the line (also done by the destructor).
  void Finish();

 private:
  void Draw(long long done);
  std::mutex mutex_;
  std::string label_;
  long long total_ = 0;
  bool enabled_ = false;
  bool finished_ = false;
  long long last_done_ = 0;
  long long last_drawn_ = -1;
  std::chrono::steady_clock::time_point start_;
  std::chrono::steady_clock::time_point last_draw_;
};

}  // namespace irtrack::render
