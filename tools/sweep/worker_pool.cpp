// Forked workers: tools/sweep/worker_pool.h.
#include "tools/sweep/worker_pool.h"

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <cerrno>
#include <cstdint>
#include <cstring>
#include <iostream>
#include <optional>
#include <type_traits>

#include "golden/input/errors.h"
#include "traces/files/atomic_file.h"

namespace vpsim::sweep {
namespace {

constexpr std::array<int, 3> kStopSignals = {SIGINT, SIGTERM, SIGHUP};

int g_signal_pipe = -1;  // the write end, for the handler

extern "C" void on_stop_signal(int sig) {
  const int saved = errno;
  const unsigned char b = static_cast<unsigned char>(sig);
  if (g_signal_pipe >= 0) {
    const ssize_t n = ::write(g_signal_pipe, &b, 1);
    (void)n;  // a full pipe already holds a stop
  }
  errno = saved;
}

struct Message {
  uint64_t task;
  char status;
};

// All `n` bytes through read(2) or write(2), across EINTR and short counts;
// false at end of file or on an error (the other end has gone).
template <class Buf, class Op>
bool transfer(int fd, Buf* buf, size_t n, Op op) {
  auto* p = reinterpret_cast<std::conditional_t<std::is_const_v<Buf>, const char, char>*>(buf);
  while (n > 0) {
    const ssize_t r = op(fd, p, n);
    if (r < 0 && errno == EINTR) continue;
    if (r <= 0) return false;
    p += r;
    n -= size_t(r);
  }
  return true;
}
bool read_full(int fd, void* buf, size_t n) { return transfer(fd, buf, n, ::read); }
bool write_full(int fd, const void* buf, size_t n) { return transfer(fd, buf, n, ::write); }

std::string how_it_ended(int status) {
  if (WIFSIGNALED(status))
    return "worker killed by signal " + std::to_string(WTERMSIG(status)) + " (" + strsignal(WTERMSIG(status)) + ")";
  if (WIFEXITED(status)) return "worker exited with status " + std::to_string(WEXITSTATUS(status));
  return "worker ended";
}

// The exit status of a worker its own signal handler ended (128 + signal).
std::optional<int> ended_by_stop_signal(int status) {
  if (!WIFEXITED(status)) return std::nullopt;
  for (int s : kStopSignals)
    if (WEXITSTATUS(status) == 128 + s) return s;
  return std::nullopt;
}

struct Worker {
  pid_t pid = -1;
  int cmd = -1, reply = -1;  // the parent's ends
  std::optional<size_t> task;
};

class Pool {
 public:
  Pool(const PoolTasks& calls, int signal_read) : calls_(calls), signal_read_(signal_read) {}

  void spawn(Worker& w, std::vector<Worker>& all) {
    int to_child[2], from_child[2];
    if (::pipe2(to_child, O_CLOEXEC) != 0) throw InternalError(std::string("sweep: pipe: ") + std::strerror(errno));
    if (::pipe2(from_child, O_CLOEXEC) != 0) {
      ::close(to_child[0]);
      ::close(to_child[1]);
      throw InternalError(std::string("sweep: pipe: ") + std::strerror(errno));
    }
    std::cout.flush();
    std::cerr.flush();
    const pid_t pid = ::fork();
    if (pid < 0) throw InternalError(std::string("sweep: fork: ") + std::strerror(errno));
    if (pid == 0) child(to_child[0], from_child[1], all, to_child[1], from_child[0]);
    ::close(to_child[0]);
    ::close(from_child[1]);
    w.pid = pid;
    w.cmd = to_child[1];
    w.reply = from_child[0];
    w.task.reset();
  }

  // Reaps a worker whose pipe closed; its task, if any, is reported.
  // Returns the stop signal when the worker was ended by one.
  std::optional<int> reap(Worker& w) {
    ::close(w.cmd);
    ::close(w.reply);
    w.cmd = w.reply = -1;
    int status = 0;
    while (::waitpid(w.pid, &status, 0) < 0 && errno == EINTR) {
    }
    w.pid = -1;
    if (auto s = ended_by_stop_signal(status)) return s;
    if (w.task) calls_.died(*w.task, how_it_ended(status));
    w.task.reset();
    return std::nullopt;
  }

 private:
  [[noreturn]] void child(int cmd, int reply, std::vector<Worker>& all, int other_a, int other_b) {
    // The cleanup handlers of the command again (saved by the caller), and
    // none of the parent's ends of any pipe: a worker that dies must close
    // its pipe for the parent to see it.
    // The handlers again, now for this process: they exit on its own thread.
    for (size_t i = 0; i < kStopSignals.size(); ++i) ::sigaction(kStopSignals[i], &saved_[i], nullptr);
    ::sigaction(SIGPIPE, &saved_pipe_, nullptr);
    install_cleanup_signal_handlers();
    ::close(other_a);
    ::close(other_b);
    ::close(signal_read_);
    ::close(g_signal_pipe);
    g_signal_pipe = -1;
    for (Worker& w : all)
      if (w.pid > 0) {
        ::close(w.cmd);
        ::close(w.reply);
      }
    Message m{};
    while (read_full(cmd, &m.task, sizeof m.task)) {
      m.status = calls_.work(size_t(m.task));
      if (!write_full(reply, &m, sizeof m)) break;
    }
    ::_exit(0);
  }

 public:
  std::array<struct sigaction, kStopSignals.size()> saved_{};
  struct sigaction saved_pipe_{};  // SIGPIPE is ignored by the parent while the pool runs

 private:
  const PoolTasks& calls_;
  int signal_read_;
};

// Done or stopped: closing a worker's pipe ends it; a stop ends it at once.
// The handlers of before again.
void end_pool(Pool& pool, std::vector<Worker>& workers, int stop, const int (&sp)[2]) {
  for (Worker& w : workers)
    if (w.pid > 0) {
      if (stop) ::kill(w.pid, SIGTERM);
      w.task.reset();
      pool.reap(w);
    }
  for (size_t i = 0; i < kStopSignals.size(); ++i) ::sigaction(kStopSignals[i], &pool.saved_[i], nullptr);
  ::sigaction(SIGPIPE, &pool.saved_pipe_, nullptr);
  g_signal_pipe = -1;
  ::close(sp[0]);
  ::close(sp[1]);
}

}  // namespace

int run_pool(const std::vector<size_t>& tasks, int jobs, const PoolTasks& calls) {
  if (tasks.empty()) return 0;
  int sp[2];
  if (::pipe2(sp, O_CLOEXEC | O_NONBLOCK) != 0) throw InternalError(std::string("sweep: pipe: ") + std::strerror(errno));
  Pool pool(calls, sp[0]);
  g_signal_pipe = sp[1];
  for (size_t i = 0; i < kStopSignals.size(); ++i) {
    struct sigaction sa{};
    sa.sa_handler = on_stop_signal;
    sigemptyset(&sa.sa_mask);
    ::sigaction(kStopSignals[i], &sa, &pool.saved_[i]);
  }
  // A task sent to a worker that has just died is an error of write(2), not
  // the end of the command.
  struct sigaction ignore{};
  ignore.sa_handler = SIG_IGN;
  sigemptyset(&ignore.sa_mask);
  ::sigaction(SIGPIPE, &ignore, &pool.saved_pipe_);

  std::vector<Worker> workers(size_t(std::max(1, std::min<int>(jobs, int(tasks.size())))));
  size_t next = 0, busy = 0;
  int stop = 0;
  try {
    while (!stop && (next < tasks.size() || busy > 0)) {
      // Every idle worker gets the next task (a dead one is replaced first).
      for (Worker& w : workers) {
        if (w.task || next >= tasks.size()) continue;
        if (w.pid < 0) pool.spawn(w, workers);
        const uint64_t t = tasks[next];
        if (!write_full(w.cmd, &t, sizeof t)) {  // died while idle: replace it
          if (auto s = pool.reap(w)) stop = *s;
          continue;
        }
        w.task = tasks[next++];
        ++busy;
      }
      if (stop) break;
      std::vector<pollfd> fds{{sp[0], POLLIN, 0}};
      std::vector<Worker*> of;
      for (Worker& w : workers)
        if (w.task) {
          fds.push_back({w.reply, POLLIN, 0});
          of.push_back(&w);
        }
      const int n = ::poll(fds.data(), fds.size(), 1000);
      if (n < 0 && errno != EINTR) throw InternalError(std::string("sweep: poll: ") + std::strerror(errno));
      if (calls.tick) calls.tick();
      if (n <= 0) continue;
      if (fds[0].revents) {
        unsigned char b = 0;
        if (::read(sp[0], &b, 1) == 1) stop = b;
        break;
      }
      for (size_t i = 1; i < fds.size(); ++i) {
        if (!fds[i].revents) continue;
        Worker& w = *of[i - 1];
        Message m{};
        --busy;
        if (read_full(w.reply, &m, sizeof m) && m.task == *w.task) {
          w.task.reset();
          calls.done(size_t(m.task), m.status);
        } else if (auto s = pool.reap(w)) {
          stop = *s;
        }
      }
    }
  } catch (...) {
    end_pool(pool, workers, SIGTERM, sp);
    throw;
  }
  end_pool(pool, workers, stop, sp);
  return stop;
}

}  // namespace vpsim::sweep
