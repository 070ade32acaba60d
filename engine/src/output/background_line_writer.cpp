#include "output/background_line_writer.hpp"

#include <stdexcept>

namespace arcmas {

namespace {
constexpr std::size_t kBuffers = 4;              // the one being filled and those queued or being written
constexpr std::size_t kHandOverBytes = 1 << 20;  // a buffer this full is handed over before the next flush
// A batched window's end hands the buffer over once it holds this much: a
// Case IIB window of six stand-in calls is about 40 KB, and a hand-over per
// window was some thousands of futex calls per run.
constexpr std::size_t kBatchBytes = 256 << 10;
}  // namespace

BackgroundLineWriter::BackgroundLineWriter(const std::filesystem::path& path, ResumeGate* resume, int level)
    : file_(path, resume, level) {
  if (resume) return;
  current_.text.reserve(kHandOverBytes);
  queue_.reserve(kBuffers);
  spare_.reserve(kBuffers);
  for (std::size_t k = 1; k < kBuffers; ++k) spare_.emplace_back().text.reserve(kHandOverBytes);
  thread_ = std::thread([this] { work(); });
}

BackgroundLineWriter::~BackgroundLineWriter() {
  if (!threaded()) return;  // file_ closes itself
  try {
    queue_current();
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

void BackgroundLineWriter::fill(std::string& text, const LineHash& hash) {
  const std::string hex = sha256_hex(std::string_view(text).substr(hash.of, hash.size));
  text.replace(hash.at, hex.size(), hex);
}

void BackgroundLineWriter::line(std::string_view text, const LineHash* hash) {
  if (hash && (hash->at > text.size() || text.size() - hash->at < 64 || hash->of > text.size() ||
               text.size() - hash->of < hash->size))
    throw std::logic_error("BackgroundLineWriter: a line's hash lies outside it");
  if (!threaded()) {
    if (!hash) {
      file_.line(text);
      return;
    }
    std::string filled(text);
    fill(filled, *hash);
    file_.line(filled);
    return;
  }
  if (hash) {
    const std::size_t base = current_.text.size();
    current_.hashes.push_back(LineHash{base + hash->at, base + hash->of, hash->size});
  }
  current_.text.append(text);
  current_.text.push_back('\n');
  if (current_.text.size() >= kHandOverBytes) {
    queue_current();
    rethrow();
  }
}

void BackgroundLineWriter::hand_over(bool batch) {
  if (!threaded()) {
    file_.flush();
    return;
  }
  if (!current_.text.empty() && (current_.ends.empty() || current_.ends.back() != current_.text.size()))
    current_.ends.push_back(current_.text.size());
  if (!batch || current_.text.size() >= kBatchBytes) queue_current();
  rethrow();
}

void BackgroundLineWriter::flush() {
  if (!threaded()) {
    file_.flush();
    return;
  }
  queue_current();
  {
    std::unique_lock<std::mutex> lock(mutex_);
    idle_.wait(lock, [&] { return queue_.empty() && !busy_; });
  }
  rethrow();
}

void BackgroundLineWriter::close() {
  if (threaded()) {
    queue_current();
    {
      std::lock_guard<std::mutex> lock(mutex_);
      stop_ = true;
    }
    wake_.notify_all();
    thread_.join();  // it writes what is queued first
    rethrow();
  }
  file_.close();
}

void BackgroundLineWriter::queue_current() {
  if (current_.text.empty()) return;
  std::unique_lock<std::mutex> lock(mutex_);
  queue_.push_back(std::move(current_));
  wake_.notify_one();
  returned_.wait(lock, [&] { return !spare_.empty(); });
  current_ = std::move(spare_.back());
  spare_.pop_back();
}

void BackgroundLineWriter::rethrow() {
  std::exception_ptr error;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    error = error_;
  }
  if (error) std::rethrow_exception(error);
}

void BackgroundLineWriter::work() {
  std::unique_lock<std::mutex> lock(mutex_);
  for (;;) {
    wake_.wait(lock, [&] { return stop_ || !queue_.empty(); });
    if (queue_.empty()) break;  // stopped, and everything written
    Batch batch = std::move(queue_.front());
    queue_.erase(queue_.begin());
    const bool failed = error_ != nullptr;
    busy_ = true;
    lock.unlock();
    if (!failed) {
      // After an error nothing more is written, so the file keeps no gap.
      try {
        for (const LineHash& h : batch.hashes) fill(batch.text, h);
        const std::string_view text = batch.text;
        std::size_t begin = 0;
        if (file_.compressed()) {
          // A block ends at each window's end, as written inline.
          for (const std::size_t end : batch.ends) {
            file_.lines(text.substr(begin, end - begin));
            file_.flush();
            begin = end;
          }
        }
        if (begin < text.size()) {
          file_.lines(text.substr(begin));
          file_.flush();
        }
      } catch (...) {
        std::lock_guard<std::mutex> err(mutex_);
        error_ = std::current_exception();
      }
    }
    batch.text.clear();
    batch.ends.clear();
    batch.hashes.clear();
    lock.lock();
    spare_.push_back(std::move(batch));
    busy_ = false;
    returned_.notify_one();
    if (queue_.empty()) idle_.notify_all();
  }
}

}  // namespace arcmas
