#include "sim/worker_pool.hpp"

namespace arcmas {

WorkerPool::WorkerPool(std::size_t threads) {
  for (std::size_t i = 0; i < threads; ++i) threads_.emplace_back([this] { work(); });
}

WorkerPool::~WorkerPool() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stop_ = true;
  }
  wake_.notify_all();
  for (auto& t : threads_) t.join();
}

std::vector<std::exception_ptr> WorkerPool::run(const std::vector<std::function<void()>>& jobs) {
  std::vector<std::exception_ptr> errors(jobs.size());
  if (jobs.empty()) return errors;
  std::unique_lock<std::mutex> lock(mutex_);
  jobs_ = &jobs;
  errors_ = &errors;
  next_ = 0;
  finished_ = 0;
  ++generation_;
  wake_.notify_all();
  done_.wait(lock, [&] { return finished_ == jobs.size(); });
  jobs_ = nullptr;
  errors_ = nullptr;
  return errors;
}

void WorkerPool::work() {
  std::unique_lock<std::mutex> lock(mutex_);
  for (;;) {
    wake_.wait(lock, [&] { return stop_ || (jobs_ && next_ < jobs_->size()); });
    if (stop_) return;
    const std::size_t i = next_++;
    const auto& job = (*jobs_)[i];
    auto* errors = errors_;
    lock.unlock();
    try {
      job();
    } catch (...) {
      (*errors)[i] = std::current_exception();
    }
    lock.lock();
    if (++finished_ == jobs_->size()) done_.notify_all();
  }
}

}  // namespace arcmas
