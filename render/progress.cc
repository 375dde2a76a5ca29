// SPDX-License-Identifier: MIT
#include "render/progress.h"

#include <unistd.h>

#include <algorithm>
#include <cstdio>

namespace irtrack::render {

namespace {

constexpr auto kRedrawInterval = std::chrono::milliseconds(100);
constexpr int kBarWidth = 30;

}  // namespace

bool StderrIsTerminal() { return ::isatty(STDERR_FILENO) == 1; }

ProgressBar::ProgressBar(std::string label, long long total, bool enabled)
    : label_(std::move(label)),
      total_(total),
      enabled_(enabled),
      start_(std::chrono::steady_clock::now()),
      last_draw_(start_ - kRedrawInterval) {}

ProgressBar::~ProgressBar() { Finish(); }

void ProgressBar::Update(long long done) {
  std::lock_guard<std::mutex> lock(mutex_);
  last_done_ = std::max(last_done_, done);
  if (!enabled_) return;
  const auto now = std::chrono::steady_clock::now();
  if (done < total_ && now - last_draw_ < kRedrawInterval) return;
  last_draw_ = now;
  Draw(last_done_);
}

void ProgressBar::Draw(long long done) {
  last_drawn_ = done;
  const double fraction = total_ > 0 ? static_cast<double>(done) / static_cast<double>(total_) : 1.0;
  const int filled = static_cast<int>(fraction * kBarWidth);
  const double elapsed_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  const double rate = elapsed_s > 0.0 ? static_cast<double>(done) / elapsed_s : 0.0;
  const double eta_s = rate > 0.0 ? static_cast<double>(total_ - done) / rate : 0.0;
  std::string bar(static_cast<size_t>(filled), '#');
  bar.resize(kBarWidth, '.');
  std::fprintf(stderr, "\r%s [%s] %3d%% %lld/%lld  %.1f/s  ETA %.0f s ", label_.c_str(), bar.c_str(),
               static_cast<int>(100.0 * fraction), done, total_, rate, eta_s);
  std::fflush(stderr);
}

void ProgressBar::Finish() {
  std::lock_guard<std::mutex> lock(mutex_);
  if (finished_) return;
  finished_ = true;
  if (!enabled_) return;
  if (last_drawn_ != last_done_) Draw(last_done_);
  std::fputc('\n', stderr);
}

}  // namespace irtrack::render
