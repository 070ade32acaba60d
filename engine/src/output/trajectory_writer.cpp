#include "output/trajectory_writer.hpp"

#include <cstring>

#include <fmt/compile.h>
#include <fmt/format.h>

#include "config/config_error.hpp"

namespace arcmas {

namespace {
constexpr std::size_t kBlockRows = 2048;
constexpr std::size_t kBlocks = 4;  // the one being filled and those queued or being formatted
constexpr auto kHandoverInterval = std::chrono::milliseconds(50);
}  // namespace

TrajectoryWriter::TrajectoryWriter(const std::filesystem::path& path, const std::vector<std::string>& columns,
                                   std::size_t n_winners, std::vector<std::string> elements, ResumeGate* resume)
    : n_values_(columns.size() - n_winners),
      n_winners_(n_winners),
      elements_(std::move(elements)),
      file_(path, resume),
      last_handover_(std::chrono::steady_clock::now()),
      cells_(columns.size() - n_winners) {
  std::string header;
  for (const auto& c : columns) header += (header.empty() ? "" : ",") + c;
  file_.line(header);
  file_.flush();
  queue_.reserve(kBlocks);
  spare_.reserve(kBlocks);
  for (std::size_t k = 0; k < kBlocks; ++k) {
    Block b;
    b.values.reserve(kBlockRows * n_values_);
    b.winners.reserve(kBlockRows * n_winners_);
    (k == 0 ? current_ : spare_.emplace_back()) = std::move(b);
  }
  thread_ = std::thread([this] { work(); });
}

TrajectoryWriter::~TrajectoryWriter() {
  try {
    hand_over();
  } catch (...) {
    // Nothing more can be reported from a destructor.
  }
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stop_ = true;
  }
  wake_.notify_all();
  thread_.join();
}

void TrajectoryWriter::row(const double* values, const int32_t* winners) {
  current_.values.insert(current_.values.end(), values, values + n_values_);
  current_.winners.insert(current_.winners.end(), winners, winners + n_winners_);
  if (++current_.rows >= kBlockRows) hand_over();
}

void TrajectoryWriter::tick() {
  if (current_.rows > 0 && std::chrono::steady_clock::now() - last_handover_ >= kHandoverInterval) hand_over();
}

void TrajectoryWriter::hand_over() {
  last_handover_ = std::chrono::steady_clock::now();
  if (current_.rows == 0) return;
  std::unique_lock<std::mutex> lock(mutex_);
  queue_.push_back(std::move(current_));
  wake_.notify_one();
  returned_.wait(lock, [&] { return !spare_.empty(); });
  current_ = std::move(spare_.back());
  spare_.pop_back();
}

void TrajectoryWriter::flush() {
  hand_over();
  std::unique_lock<std::mutex> lock(mutex_);
  idle_.wait(lock, [&] { return queue_.empty() && !busy_; });
  lock.unlock();
  check();
}

void TrajectoryWriter::check() const {
  std::lock_guard<std::mutex> lock(mutex_);
  if (!error_.empty()) throw RunError(error_);
}

void TrajectoryWriter::format(const Block& b, std::string& out) {
  // Repeating values (schedules, step disturbances, held MVs) keep the text
  // of their last occurrence; the rest get the shortest text that reads
  // back to the same double.
  for (std::size_t r = 0; r < b.rows; ++r) {
    const double* v = b.values.data() + r * n_values_;
    for (std::size_t c = 0; c < n_values_; ++c) {
      if (c) out.push_back(',');
      Cell& cell = cells_[c];
      if (!cell.valid || std::memcmp(&cell.value, &v[c], sizeof(double)) != 0) {
        // fmt's shortest round-trip form, compiled: no locale, no stream.
        cell.length = static_cast<std::size_t>(fmt::format_to(cell.text, FMT_COMPILE("{}"), v[c]) - cell.text);
        cell.value = v[c];
        cell.valid = true;
      }
      out.append(cell.text, cell.length);
    }
    const int32_t* w = b.winners.data() + r * n_winners_;
    for (std::size_t i = 0; i < n_winners_; ++i) {
      out.push_back(',');
      if (w[i] >= 0 && static_cast<std::size_t>(w[i]) < elements_.size())
        out.append(elements_[static_cast<std::size_t>(w[i])]);
    }
    out.push_back('\n');
  }
}

void TrajectoryWriter::work() {
  std::unique_lock<std::mutex> lock(mutex_);
  for (;;) {
    wake_.wait(lock, [&] { return stop_ || !queue_.empty(); });
    if (queue_.empty() && stop_) break;
    Block b = std::move(queue_.front());
    queue_.erase(queue_.begin());
    busy_ = true;
    lock.unlock();
    try {
      text_.clear();
      format(b, text_);
      file_.lines(text_);
      file_.flush_if_due();
    } catch (const std::exception& e) {
      std::lock_guard<std::mutex> err(mutex_);
      if (error_.empty()) error_ = e.what();
    }
    b.values.clear();
    b.winners.clear();
    b.rows = 0;
    lock.lock();
    spare_.push_back(std::move(b));
    returned_.notify_one();
    busy_ = false;
    if (queue_.empty()) {
      lock.unlock();
      try {
        file_.flush();
      } catch (const std::exception& e) {
        std::lock_guard<std::mutex> err(mutex_);
        if (error_.empty()) error_ = e.what();
      }
      lock.lock();
      idle_.notify_all();
    }
  }
  lock.unlock();
  try {
    file_.close();
  } catch (...) {
  }
}

}  // namespace arcmas
