#include "montecarlo/mpi_runner.hpp"

#include <mpi.h>

#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <map>
#include <memory>
#include <mutex>
#include <thread>
#include <vector>

#include <oneapi/tbb/global_control.h>

#include "montecarlo/config.hpp"
#include "montecarlo/error.hpp"

namespace pfmc::mpi {

using nlohmann::json;

namespace {

// Rank 0 → servers: a session (the campaign and options, JSON), a block of runs, stop.
// Servers → rank 0: a request for work carrying the block just done, or an error.
constexpr int kTagSession = 1, kTagBlock = 2, kTagStop = 3, kTagRequest = 4, kTagError = 5;
// Runs per block handed out: small enough to balance runs of different
// lengths over the ranks, large enough that a message carries ~10 ms of work.
constexpr std::uint64_t kBlockRuns = 4;
// Records reach the disk in syncs of at least this many runs, as in run_campaign.
constexpr std::uint64_t kSyncRuns = 64;

bool g_initialised = false;
bool g_session_open = false;

void send_text(const std::string& s, int dest, int tag) {
  MPI_Send(s.data(), static_cast<int>(s.size()), MPI_CHAR, dest, tag, MPI_COMM_WORLD);
}

std::string recv_text(int source, int tag, MPI_Status* st = nullptr) {
  MPI_Status probe;
  MPI_Probe(source, tag, MPI_COMM_WORLD, &probe);
  int n = 0;
  MPI_Get_count(&probe, MPI_CHAR, &n);
  std::string s(static_cast<std::size_t>(n), '\0');
  MPI_Recv(s.data(), n, MPI_CHAR, probe.MPI_SOURCE, probe.MPI_TAG, MPI_COMM_WORLD, st ? st : MPI_STATUS_IGNORE);
  return s;
}

/// A request: the block [begin, end) it carries (begin == end: none), then its records.
std::string request(std::uint64_t begin, std::uint64_t end, const std::string& records) {
  std::string s(16, '\0');
  std::memcpy(s.data(), &begin, 8);
  std::memcpy(s.data() + 8, &end, 8);
  return s + records;
}

void send_block(int dest, std::uint64_t begin, std::uint64_t end) {
  const std::uint64_t b[2] = {begin, end};
  MPI_Send(b, 2, MPI_UINT64_T, dest, kTagBlock, MPI_COMM_WORLD);
}

/// Rank 0's own share of the simulation, in a thread that never calls MPI.
class LocalWorker {
 public:
  LocalWorker(const Campaign& c, const RunnerOptions& opt) : c_(c), opt_(opt), thread_([this] { loop(); }) {}
  LocalWorker(const LocalWorker&) = delete;
  LocalWorker& operator=(const LocalWorker&) = delete;
  ~LocalWorker() {
    {
      std::lock_guard<std::mutex> g(m_);
      quit_ = true;
    }
    cv_.notify_all();
    thread_.join();
  }
  bool idle() {
    std::lock_guard<std::mutex> g(m_);
    return !busy_ && !ready_;
  }
  void give(std::uint64_t begin, std::uint64_t end) {
    {
      std::lock_guard<std::mutex> g(m_);
      begin_ = begin, end_ = end, busy_ = true;
    }
    cv_.notify_all();
  }
  /// The finished block, if there is one: {begin, end, records}.
  bool take(std::uint64_t& begin, std::uint64_t& end, std::string& records) {
    std::lock_guard<std::mutex> g(m_);
    if (error_) std::rethrow_exception(error_);
    if (!ready_) return false;
    begin = begin_, end = end_, records = std::move(records_), ready_ = false;
    return true;
  }

 private:
  void loop() {
    std::unique_lock<std::mutex> lk(m_);
    for (;;) {
      cv_.wait(lk, [&] { return quit_ || busy_; });
      if (quit_) return;
      const std::uint64_t b = begin_, e = end_;
      lk.unlock();
      std::string out;
      std::exception_ptr err;
      try {
        out = simulate_block(c_, b, e, opt_);
      } catch (...) {
        err = std::current_exception();
      }
      lk.lock();
      records_ = std::move(out), error_ = err, busy_ = false, ready_ = true;
    }
  }
  const Campaign& c_;
  const RunnerOptions opt_;
  std::mutex m_;
  std::condition_variable cv_;
  bool busy_ = false, ready_ = false, quit_ = false;
  std::uint64_t begin_ = 0, end_ = 0;
  std::string records_;
  std::exception_ptr error_;
  std::thread thread_;  // last: started once the rest is built
};

}  // namespace

bool session_open() { return g_session_open; }

bool launched_by_mpirun() {
  for (const char* v : {"OMPI_COMM_WORLD_SIZE", "PMIX_RANK", "PMI_RANK", "PMI_SIZE"})
    if (std::getenv(v)) return true;
  return false;
}

int init(int& argc, char**& argv) {
  int provided = 0;
  MPI_Init_thread(&argc, &argv, MPI_THREAD_FUNNELED, &provided);
  g_initialised = true;
  return rank();
}

int rank() {
  int r = 0;
  if (g_initialised) MPI_Comm_rank(MPI_COMM_WORLD, &r);
  return r;
}

int size() {
  int n = 1;
  if (g_initialised) MPI_Comm_size(MPI_COMM_WORLD, &n);
  return n;
}

int serve() {
  for (;;) {
    MPI_Status st;
    MPI_Probe(0, MPI_ANY_TAG, MPI_COMM_WORLD, &st);
    if (st.MPI_TAG == kTagStop) {
      MPI_Recv(nullptr, 0, MPI_CHAR, 0, kTagStop, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
      break;
    }
    const std::string text = recv_text(0, kTagSession);
    try {
      const json s = json::parse(text);
      const Campaign c = parse_campaign(s.at("campaign"), "the campaign rank 0 sent", s.at("dir").get<std::string>());
      RunnerOptions opt;
      opt.threads = s.at("threads").get<int>();
      opt.run_timeout_s = s.at("run_timeout_s").get<double>();
      std::unique_ptr<oneapi::tbb::global_control> gc;
      if (opt.threads > 0)
        gc = std::make_unique<oneapi::tbb::global_control>(oneapi::tbb::global_control::max_allowed_parallelism,
                                                           static_cast<std::size_t>(opt.threads));
      std::string done = request(0, 0, "");
      for (;;) {
        send_text(done, 0, kTagRequest);
        std::uint64_t b[2];
        MPI_Recv(b, 2, MPI_UINT64_T, 0, kTagBlock, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
        if (b[0] == b[1]) break;  // no more work in this session
        done = request(b[0], b[1], simulate_block(c, b[0], b[1], opt));
      }
    } catch (const std::exception& e) {
      send_text(std::string("rank ") + std::to_string(rank()) + ": " + e.what(), 0, kTagError);
    }
  }
  MPI_Finalize();
  return 0;
}

void finish() {
  if (!g_initialised) return;
  for (int w = 1; w < size(); ++w) MPI_Send(nullptr, 0, MPI_CHAR, w, kTagStop, MPI_COMM_WORLD);
  MPI_Finalize();
  g_initialised = false;
}

void abort(int code) {
  if (g_initialised) MPI_Abort(MPI_COMM_WORLD, code);
  std::exit(code);
}

std::string library_version() {
  char v[MPI_MAX_LIBRARY_VERSION_STRING];
  int n = 0;
  MPI_Get_library_version(v, &n);
  std::string s(v, static_cast<std::size_t>(n));
  return s.substr(0, s.find_first_of(",\n"));
}

RunnerResult run_campaign(const Campaign& c, const std::string& out_dir, const RunnerOptions& opt) {
  const auto t0 = std::chrono::steady_clock::now();
  RunsFile out(c, out_dir, opt);
  std::unique_ptr<oneapi::tbb::global_control> gc;
  if (opt.threads > 0)
    gc = std::make_unique<oneapi::tbb::global_control>(oneapi::tbb::global_control::max_allowed_parallelism,
                                                       static_cast<std::size_t>(opt.threads));
  RunnerResult res;
  res.runs_resumed = out.resumed();
  const int servers = size() - 1;
  const std::string session =
      json{{"campaign", c.resolved}, {"dir", out_dir}, {"threads", opt.threads}, {"run_timeout_s", opt.run_timeout_s}}.dump();
  for (int w = 1; w <= servers; ++w) send_text(session, w, kTagSession);
  g_session_open = true;  // from here the servers wait on this rank

  std::uint64_t handed = out.next();  // the first run not yet handed to anyone
  std::vector<char> idle(static_cast<std::size_t>(servers) + 1, 0);  // per server: told there is no more work
  std::map<std::uint64_t, std::pair<std::uint64_t, std::string>> arrived;  // begin → (end, records), not yet written
  std::string pending;                                                      // contiguous records from out.next()
  std::uint64_t pending_end = out.next();
  bool stopping = false;
  const auto next_block = [&](std::uint64_t& b, std::uint64_t& e) {
    if (stopping || handed >= out.end()) return false;
    b = handed, e = std::min(out.end(), handed + kBlockRuns), handed = e;
    return true;
  };
  LocalWorker local(c, opt);
  bool local_busy = false;
  for (;;) {
    if (!stopping && opt.stop_requested && opt.stop_requested->load() != 0) stopping = true;
    bool progressed = false;
    int flag = 0;
    MPI_Status st;
    MPI_Iprobe(MPI_ANY_SOURCE, MPI_ANY_TAG, MPI_COMM_WORLD, &flag, &st);
    if (flag) {
      progressed = true;
      if (st.MPI_TAG == kTagError) throw Error(ErrorKind::runtime, recv_text(st.MPI_SOURCE, kTagError));
      const std::string msg = recv_text(st.MPI_SOURCE, kTagRequest);
      std::uint64_t b = 0, e = 0;
      std::memcpy(&b, msg.data(), 8);
      std::memcpy(&e, msg.data() + 8, 8);
      if (e > b) arrived[b] = {e, msg.substr(16)};
      if (next_block(b, e)) {
        send_block(st.MPI_SOURCE, b, e);
      } else {
        send_block(st.MPI_SOURCE, 0, 0);
        idle[static_cast<std::size_t>(st.MPI_SOURCE)] = 1;
      }
    }
    std::uint64_t lb = 0, le = 0;
    std::string lr;
    if (local_busy && local.take(lb, le, lr)) {
      arrived[lb] = {le, std::move(lr)};
      local_busy = false;
      progressed = true;
    }
    if (!local_busy && next_block(lb, le)) {
      local.give(lb, le);
      local_busy = true;
    }
    // Records go to the file in run order, whichever rank finished first.
    for (auto it = arrived.begin(); it != arrived.end() && it->first == pending_end; it = arrived.erase(it)) {
      pending += it->second.second;
      pending_end = it->second.first;
    }
    if (pending_end > out.next() && (pending_end - out.next() >= kSyncRuns || pending_end == out.end() || stopping)) {
      out.append(pending, pending_end - out.next());
      pending.clear();
      if (opt.progress) {
        const double el = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        const double rate = el > 0 ? static_cast<double>(out.next() - out.first() - out.resumed()) / el : 0.0;
        std::fprintf(stderr, "\r[pfmc] %llu/%llu runs, %.1f runs/s, %d ranks   ",
                     static_cast<unsigned long long>(out.next() - out.first()),
                     static_cast<unsigned long long>(out.end() - out.first()), rate, servers + 1);
        std::fflush(stderr);
      }
    }
    bool all_idle = true;
    for (int w = 1; w <= servers; ++w) all_idle = all_idle && idle[static_cast<std::size_t>(w)];
    if (out.next() == out.end() && all_idle && !local_busy) break;
    // A stop keeps what is written in order and leaves the blocks still out:
    // a rank that died never answers, and a resume simulates them again.
    if (stopping && !local_busy) {
      res.interrupted = out.next() < out.end();
      if (res.interrupted) break;
    }
    if (!progressed) std::this_thread::sleep_for(std::chrono::microseconds(100));
  }
  if (opt.progress) std::fprintf(stderr, "\n");
  g_session_open = res.interrupted;  // a stopped session may leave blocks out on other ranks
  res.runs_done = out.next() - out.first();
  res.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return res;
}

}  // namespace pfmc::mpi
