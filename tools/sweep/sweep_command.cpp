// vpsim sweep: tools/sweep/sweep_command.h.
#include "tools/sweep/sweep_command.h"

#include <CLI/CLI.hpp>
#include <sched.h>
#include <unistd.h>

#include <algorithm>
#include <charconv>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <iomanip>
#include <iostream>
#include <map>
#include <memory>
#include <set>
#include <sstream>

#include "golden/input/errors.h"
#include "golden/input/quote.h"
#include "traces/files/atomic_file.h"
#include "traces/files/output_dir.h"
#include "tools/sweep/sweep_file.h"
#include "tools/sweep/sweep_point.h"
#include "tools/sweep/sweep_table.h"
#include "tools/sweep/worker_pool.h"

namespace vpsim {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using namespace vpsim::sweep;

struct SweepArgs {
  std::string file, out, shard;
  std::vector<std::string> only;
  int jobs = 0;
  bool list = false;
  std::vector<std::string> merge_dirs;
};

std::string secs(double s) {
  std::ostringstream o;
  if (s < 0.01) o << std::setprecision(2) << s * 1e3 << " ms";
  else if (s < 1) o << std::fixed << std::setprecision(0) << s * 1e3 << " ms";
  else o << std::fixed << std::setprecision(s < 10 ? 1 : 0) << s << " s";
  return o.str();
}

// "K/N", 1 <= K <= N.
std::pair<size_t, size_t> parse_shard(const std::string& s) {
  size_t k = 0, n = 0;
  const size_t slash = s.find('/');
  const auto whole = [](std::string_view t, size_t& v) {
    const auto [end, ec] = std::from_chars(t.data(), t.data() + t.size(), v);
    return !t.empty() && ec == std::errc() && end == t.data() + t.size();
  };
  if (slash == std::string::npos || !whole(std::string_view(s).substr(0, slash), k) ||
      !whole(std::string_view(s).substr(slash + 1), n) || k < 1 || k > n || n > kMaxPoints)
    fail_input("--shard " + quote_input(s) + ": expected K/N, whole numbers with 1 <= K <= N <= " +
               std::to_string(kMaxPoints));
  return {k, n};
}

std::string shell_word(const std::string& arg) {
  if (!arg.empty() && arg.find_first_not_of("ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789_-+=./:,@%") ==
                          std::string::npos)
    return arg;
  std::string q = "'";
  for (char c : arg) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

void write_point(const std::string& dir, const json& result) {
  write_text_atomic(point_path(dir, result.at("id").get<std::string>()), result.dump(1) + "\n");
}

// The progress of a run: a line rewritten on a terminal, a line per point otherwise.
class Progress {
 public:
  Progress(const std::vector<std::string>& columns, size_t total, size_t skipped)
      : columns_(columns), total_(total), skipped_(skipped), tty_(isatty(2)) {}

  void point(const Resolved& p, const std::string& status, const json& result) {
    ++ran_;
    if (status == "refused") ++refused_;
    if (status == "failed") ++failed_;
    if (tty_) return line();
    std::string keys;
    for (size_t c = 0; c < p.point.values.size(); ++c) keys += " " + columns_[c] + "=" + p.point.values[c]->plain;
    std::string err = result.value("error", "");
    std::cerr << "sweep: [" << skipped_ + ran_ << "/" << total_ << "] " << p.id << " " << status << " "
              << secs(result.value("wall_s", 0.0)) << ":" << keys << (err.empty() ? "" : ": " + err) << std::endl;
  }
  void line() {
    if (!tty_) return;
    const double t = elapsed(), left = double(total_ - skipped_ - ran_);
    std::cerr << "\rsweep: " << skipped_ + ran_ << "/" << total_ << " done, " << refused_ << " refused, " << failed_
              << " failed, " << secs(t) << " elapsed"
              << (ran_ ? ", ETA " + secs(t / double(ran_) * left) : std::string()) << "    " << std::flush;
  }
  void end() {
    if (tty_) std::cerr << "\n";
  }
  double elapsed() const { return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0_).count(); }
  size_t ran() const { return ran_; }
  size_t refused() const { return refused_; }
  size_t failed() const { return failed_; }

 private:
  const std::vector<std::string>& columns_;
  size_t total_, skipped_, ran_ = 0, refused_ = 0, failed_ = 0;
  bool tty_;
  std::chrono::steady_clock::time_point t0_ = std::chrono::steady_clock::now();
};

// Writes DIR/results.csv and DIR/results.jsonl of `indices`, as one set.
void write_table(const std::string& dir, const Plan& plan, const std::vector<size_t>& indices,
                 const std::map<std::string, json>& results) {
  const Table t = make_table(plan, indices, [&](const std::string& id) -> const json* {
    auto it = results.find(id);
    return it == results.end() ? nullptr : &it->second;
  });
  FileSet files;
  for (const auto& [name, text] : {std::pair{"results.csv", &t.csv}, std::pair{"results.jsonl", &t.jsonl}}) {
    const std::string path = (fs::path(dir) / name).string();
    files.add(path);
    write_text_atomic(path, *text);
  }
  files.commit();
}

void make_points_dir(const std::string& out) {
  std::error_code ec;
  fs::create_directories(fs::path(out) / "points", ec);
  if (ec) fail_input("cannot create " + quote_input((fs::path(out) / "points").string()) + ": " + ec.message());
}

int run_sweep(const SweepArgs& a) {
  const SweepFile sweep = load_sweep(a.file);
  std::optional<std::pair<size_t, size_t>> shard;
  if (!a.shard.empty()) shard = parse_shard(a.shard);

  std::vector<Resolved> points;
  points.reserve(sweep.points);
  for (size_t i = 0; i < sweep.points; ++i) points.push_back(resolve(sweep, i));

  std::vector<size_t> chosen;
  std::set<std::string> only(a.only.begin(), a.only.end());
  for (const std::string& id : only)
    if (std::none_of(points.begin(), points.end(), [&](const Resolved& r) { return r.id == id; }))
      fail_input("--only " + quote_input(id) + ": no point of " + quote_input(a.file) + " has this id");
  for (size_t i = 0; i < points.size(); ++i)
    if ((!shard || i % shard->second == shard->first - 1) && (only.empty() || only.count(points[i].id)))
      chosen.push_back(i);

  if (a.list) {
    const std::string exe = fs::read_symlink("/proc/self/exe").string();
    const std::string file = fs::absolute(a.file).lexically_normal().string();
    const std::string out = fs::absolute(a.out).lexically_normal().string();
    std::set<std::string> listed;
    for (size_t i : chosen)
      if (listed.insert(points[i].id).second)
        std::cout << shell_word(exe) << " sweep " << shell_word(file) << " --only " << points[i].id << " --jobs 1 --out "
                  << shell_word(out + "/point-" + points[i].id) << "\n";
    return 0;
  }

  OutputDir out_dir(a.out, std::cerr);
  make_points_dir(a.out);
  const Plan plan = make_plan(sweep, points, chosen);
  write_text_atomic((fs::path(a.out) / "sweep.json").string(), plan_json(plan));
  out_dir.keep();

  // What is left: not finished before (a failed point runs again), each id once.
  std::map<std::string, json> results;
  std::vector<size_t> todo;
  std::set<std::string> queued;
  size_t skipped = 0;
  for (size_t i : chosen) {
    const Resolved& p = points[i];
    if (results.count(p.id) || !queued.insert(p.id).second) {
      ++skipped;  // the same run as an earlier point
      continue;
    }
    if (auto r = read_point(a.out, p.id); r && (*r)["status"] != "failed") {
      results[p.id] = *r;
      ++skipped;
    } else {
      todo.push_back(i);
    }
  }

  Progress progress(sweep.columns, chosen.size(), skipped);
  const auto record = [&](size_t i, json r) {
    const std::string status = r["status"];
    progress.point(points[i], status, r);
    results[points[i].id] = std::move(r);
  };
  // Refused while resolving: recorded here, no worker needed.
  std::vector<size_t> to_run;
  for (size_t i : todo) {
    if (!points[i].refused) {
      to_run.push_back(i);
      continue;
    }
    const json r = point_result(points[i], "refused", *points[i].refused, 0);
    write_point(a.out, r);
    record(i, r);
  }

  // Default: the cores this process may run on (a batch system's allocation).
  cpu_set_t cpus;
  const int allowed = sched_getaffinity(0, sizeof cpus, &cpus) == 0 ? CPU_COUNT(&cpus) : 0;
  const int jobs = a.jobs > 0 ? a.jobs : std::max(1, allowed > 0 ? allowed : int(sysconf(_SC_NPROCESSORS_ONLN)));
  VolumeCache volumes;  // the workers' (each has its own after the fork)
  PoolTasks calls;
  calls.work = [&](size_t i) -> char {
    try {
      const json r = run_point(points[i], volumes);
      write_point(a.out, r);
      const std::string s = r["status"];
      return s == "ok" ? 'o' : s == "refused" ? 'r' : 'f';
    } catch (const std::exception&) {
      return 'w';  // the result could not be written
    }
  };
  calls.done = [&](size_t i, char status) {
    if (status == 'w') fail_input("cannot write " + quote_input(point_path(a.out, points[i].id)));
    auto r = read_point(a.out, points[i].id);
    if (!r) throw InternalError("sweep: a worker reported " + points[i].id + " done without its result");
    record(i, *r);
  };
  calls.died = [&](size_t i, const std::string& how) {
    const json r = point_result(points[i], "failed", how, 0);
    write_point(a.out, r);
    record(i, r);
  };
  calls.tick = [&] { progress.line(); };
  const int stop = run_pool(to_run, jobs, calls);
  progress.end();
  if (stop) {
    std::cerr << "sweep: stopped by signal " << stop << " after " << progress.ran() << " points; " << a.out
              << "/points keeps them, the same command resumes" << std::endl;
    return 128 + stop;
  }

  write_table(a.out, plan, chosen, results);
  const size_t workers = std::min<size_t>(size_t(jobs), std::max<size_t>(1, to_run.size()));
  std::cout << "sweep: " << chosen.size() << " points (" << progress.ran() << " run, " << skipped << " done before; "
            << progress.refused() << " refused, " << progress.failed() << " failed) in " << secs(progress.elapsed())
            << " on " << workers << (workers == 1 ? " worker" : " workers") << " -> " << a.out
            << "/results.csv\n";
  return 0;
}

int run_merge(const SweepArgs& a) {
  // The folders' plans, joined: each covers some points of one sweep.
  Plan plan;
  for (const std::string& d : a.merge_dirs) {
    Plan p = read_plan(d);
    if (plan.hash.empty()) {
      plan = std::move(p);
      continue;
    }
    if (p.hash != plan.hash || p.columns != plan.columns || p.total != plan.total || p.objectives != plan.objectives)
      fail_input(quote_input(d) + ": holds another sweep than " + quote_input(a.merge_dirs.front()) +
                 " (its points differ)");
    plan.points.merge(p.points);
  }
  // A point's result from the first folder that finished it (a failed one only if none did).
  std::map<std::string, json> results;
  for (const auto& [i, p] : plan.points) {
    if (results.count(p.id)) continue;
    for (const std::string& d : a.merge_dirs) {
      auto r = read_point(d, p.id);
      if (!r) continue;
      const bool failed = (*r)["status"] == "failed";
      if (!results.count(p.id) || !failed) results[p.id] = *r;
      if (!failed) break;
    }
  }
  OutputDir out_dir(a.out, std::cerr);
  make_points_dir(a.out);
  write_text_atomic((fs::path(a.out) / "sweep.json").string(), plan_json(plan));
  for (const auto& [id, r] : results) write_point(a.out, r);
  std::vector<size_t> all(plan.total);
  for (size_t i = 0; i < all.size(); ++i) all[i] = i;
  write_table(a.out, plan, all, results);
  out_dir.keep();
  size_t missing = plan.total - plan.points.size();
  for (const auto& [i, p] : plan.points) missing += !results.count(p.id);
  std::cout << "sweep merge: " << plan.total << " points from " << a.merge_dirs.size() << " folders, " << missing
            << " missing -> " << a.out << "/results.csv\n";
  return 0;
}

const char* const kFooter =
    "Exit 0 when every point has a result (refused and failed points are results too); 130/143 when stopped by "
    "SIGINT/SIGTERM (finished points are kept). Bad input: exit 2, nothing written.";

}  // namespace

SweepCommand add_sweep_command(CLI::App& app) {
  auto args = std::make_shared<SweepArgs>();
  CLI::App* cmd = app.add_subcommand("sweep", "Run the points of a sweep file (docs/design-space.md) into one table");
  cmd->add_option("FILE", args->file, "Sweep file (TOML)")->type_name("FILE");
  cmd->add_option("--jobs", args->jobs, "Worker processes; 0 = one per core (default)")
      ->type_name("N")
      ->check(CLI::Range(0, 1024));
  cmd->add_option("--out", args->out,
                  "Output directory: sweep.json, points/ID.json (one per point; kept, so a second run resumes), "
                  "results.csv, results.jsonl")
      ->type_name("DIR");
  cmd->add_option("--shard", args->shard, "Only the K-th of N disjoint subsets of the points (index mod N = K - 1)")
      ->type_name("K/N");
  cmd->add_option("--only", args->only, "Only the point of this id (repeatable)")
      ->type_name("ID")
      ->allow_extra_args(false);
  cmd->add_flag("--list", args->list,
                "Print one command per point (into DIR/point-ID), for GNU parallel; writes nothing");
  CLI::App* merge = cmd->add_subcommand("merge", "Merge the folders of shards or single points into one table");
  merge->add_option("DIR", args->merge_dirs, "Folders written by vpsim sweep")->type_name("DIR")->required();
  merge->add_option("--out", args->out, "Output directory: the merged sweep (as if run at once)")
      ->type_name("DIR")
      ->required();
  cmd->footer(kFooter);
  return {cmd, [args, merge](const std::string&) {
            if (*merge) return run_merge(*args);
            if (args->file.empty()) fail_input("sweep: FILE is required (or: vpsim sweep merge DIR... --out DIR)");
            if (args->out.empty()) fail_input("sweep: --out is required");
            return run_sweep(*args);
          }};
}

}  // namespace vpsim
