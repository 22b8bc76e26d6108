// A pool of forked worker processes for `vpsim sweep`: each worker is a
// fork of the command (no exec, nothing loaded twice), takes tasks one after
// another over a pipe and answers with a status byte, so that what it loads
// (volumes) serves many tasks. A worker that dies in a task (a crash, an
// abort, the kernel's OOM killer) is reported with how it died and replaced;
// the other tasks go on. SIGINT, SIGTERM and SIGHUP stop the pool: the
// workers are sent SIGTERM (their handlers remove their half-written files,
// traces/files/atomic_file.h) and waited for.
#pragma once

#include <cstddef>
#include <functional>
#include <string>
#include <vector>

namespace vpsim::sweep {

struct PoolTasks {
  // In the worker: does task `t`, returns its status byte.
  std::function<char(size_t t)> work;
  // In the parent: task `t` finished with `status`.
  std::function<void(size_t t, char status)> done;
  // In the parent: the worker died in task `t`; `how` says how ("killed by signal 6 (Aborted)").
  std::function<void(size_t t, const std::string& how)> died;
  // In the parent, about once a second while tasks run (the progress line).
  std::function<void()> tick;
};

// Runs every task of `tasks` on `jobs` workers (at most one per task).
// Returns 0 when all are done, or the signal that stopped the pool.
int run_pool(const std::vector<size_t>& tasks, int jobs, const PoolTasks& calls);

}  // namespace vpsim::sweep
