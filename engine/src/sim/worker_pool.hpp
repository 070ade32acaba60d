// A small fixed pool of threads that runs a batch of independent jobs and
// waits for all of them (the concurrent polls of one instant). Exceptions
// are caught per job and handed back, so the caller can rethrow the first
// in declaration order.
#pragma once

#include <condition_variable>
#include <exception>
#include <functional>
#include <mutex>
#include <thread>
#include <vector>

namespace arcmas {

class WorkerPool {
 public:
  explicit WorkerPool(std::size_t threads);
  ~WorkerPool();
  WorkerPool(const WorkerPool&) = delete;
  WorkerPool& operator=(const WorkerPool&) = delete;

  /** Run every job, return when all are done; errors[i] is job i's exception. */
  std::vector<std::exception_ptr> run(const std::vector<std::function<void()>>& jobs);

 private:
  void work();
  std::vector<std::thread> threads_;
  std::mutex mutex_;
  std::condition_variable wake_, done_;
  const std::vector<std::function<void()>>* jobs_{nullptr};
  std::vector<std::exception_ptr>* errors_{nullptr};
  std::size_t next_{0}, finished_{0};
  std::uint64_t generation_{0};
  bool stop_{false};
};

}  // namespace arcmas
