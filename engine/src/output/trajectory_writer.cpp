#include "output/trajectory_writer.hpp"

#include <algorithm>
#include <cstring>

#include "base/errors.hpp"
#include "output/csv_field.hpp"
#include "output/shortest_double.hpp"

namespace arcmas {

namespace {
constexpr std::size_t kBlockRows = 2048;
constexpr std::size_t kBlocks = 4;  // the one being filled and those queued or being formatted
constexpr auto kHandoverInterval = std::chrono::milliseconds(50);
constexpr std::size_t kCellCopy = 32;  // at least the longest text of a number
static_assert(kCellCopy >= arcmas::kShortestDoubleMax);
}  // namespace

TrajectoryWriter::TrajectoryWriter(const std::filesystem::path& path, const std::vector<std::string>& columns,
                                   std::size_t n_winners, std::vector<std::string> elements, ResumeGate* resume,
                                   int compression_level, int significant_digits)
    : n_values_(columns.size() - n_winners),
      n_winners_(n_winners),
      elements_(std::move(elements)),
      file_(path, resume, compression_level),
      last_handover_(std::chrono::steady_clock::now()),
      cells_(columns.size() - n_winners) {
  if (significant_digits > 0)
    for (std::size_t c = 0; c < n_values_; ++c)
      if (columns[c] != "t") cells_[c].digits = significant_digits;
  std::size_t longest_element = 0;
  for (const auto& e : elements_) longest_element = std::max(longest_element, e.size());
  // A row is at most every number's longest text, the commas, the longest
  // winner names and the newline; a cell's text is copied whole (see format).
  text_.resize(kBlockRows * (n_values_ * (kShortestDoubleMax + 1) + n_winners_ * (longest_element + 1) + 1) +
               kCellCopy);
  std::string header;
  for (const auto& c : columns) header += (header.empty() ? "" : ",") + csv_field(c);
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

void TrajectoryWriter::close() {
  flush();  // the writer thread is idle from here on: the file is this thread's
  file_.close();
}

void TrajectoryWriter::check() const {
  std::lock_guard<std::mutex> lock(mutex_);
  if (!error_.empty()) throw RunError(error_);
}

std::size_t TrajectoryWriter::format(const Block& b) {
  // Repeating values (schedules, step disturbances, held MVs) keep the text
  // of their last occurrence; the rest get the shortest text that reads
  // back to the same double. The text is written through a pointer into
  // room made for a full block up front.
  char* const begin = text_.data();
  char* p = begin;
  for (std::size_t r = 0; r < b.rows; ++r) {
    const double* v = b.values.data() + r * n_values_;
    for (std::size_t c = 0; c < n_values_; ++c) {
      Cell& cell = cells_[c];
      if (!cell.valid || std::memcmp(&cell.value, &v[c], sizeof(double)) != 0) {
        const char* end = cell.digits > 0 ? write_rounded(v[c], cell.digits, cell.text) : write_shortest(v[c], cell.text);
        cell.length = static_cast<std::size_t>(end - cell.text);
        cell.value = v[c];
        cell.valid = true;
      }
      // A fixed size copies without a call; the bytes past the text are overwritten.
      std::memcpy(p, cell.text, kCellCopy);
      p += cell.length;
      *p++ = ',';
    }
    if (n_winners_ == 0 && n_values_ > 0) --p;  // no comma after the last number
    const int32_t* w = b.winners.data() + r * n_winners_;
    for (std::size_t i = 0; i < n_winners_; ++i) {
      if (w[i] >= 0 && static_cast<std::size_t>(w[i]) < elements_.size()) {
        const std::string& name = elements_[static_cast<std::size_t>(w[i])];
        std::memcpy(p, name.data(), name.size());
        p += name.size();
      }
      if (i + 1 < n_winners_) *p++ = ',';
    }
    *p++ = '\n';
  }
  return static_cast<std::size_t>(p - begin);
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
      file_.lines(std::string_view(text_.data(), format(b)));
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
