// The measurement of `tcpcal-bench load`'s modes (load.h): closed-loop unary
// calls, stream RPCs, and a fleet made on the fly, each against the
// service and then against Echo with the same payloads.
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <fstream>
#include <functional>
#include <memory>
#include <sstream>
#include <thread>

#include "absl/status/status.h"
#include "benchmarks/bench/load.h"
#include "benchmarks/bench/load_server.h"
#include "benchmarks/bench/report.h"
#include "client/client.h"

namespace tcpcal::bench {

double Percentile(const std::vector<double>& sorted, double q) {
  if (sorted.empty()) return kNan;
  const double n = static_cast<double>(sorted.size());
  size_t rank = static_cast<size_t>(std::ceil(q * n));
  rank = std::min(std::max<size_t>(rank, 1), sorted.size());
  return sorted[rank - 1];
}

std::optional<int64_t> StatusFieldKb(const std::string& status_text,
                                     const std::string& name) {
  std::istringstream in(status_text);
  std::string line;
  const std::string prefix = name + ":";
  while (std::getline(in, line)) {
    if (line.compare(0, prefix.size(), prefix) != 0) continue;
    std::istringstream fields(line.substr(prefix.size()));
    int64_t value = 0;
    std::string unit;
    if (fields >> value >> unit && unit == "kB" && value >= 0) return value;
    return std::nullopt;
  }
  return std::nullopt;
}

std::optional<int64_t> ProcStatusKb(int pid, const std::string& name) {
  std::ifstream in("/proc/" + std::to_string(pid) + "/status");
  if (!in) return std::nullopt;
  std::stringstream text;
  text << in.rdbuf();
  return StatusFieldKb(text.str(), name);
}

double LoadStats::Throughput() const {
  return seconds > 0 ? answered / seconds : kNan;
}

int64_t LoadStats::ErrorCount() const {
  int64_t n = 0;
  for (const auto& [k, v] : errors) n += v;
  return n;
}

namespace {

using Clock = std::chrono::steady_clock;

double Seconds(Clock::duration d) {
  return std::chrono::duration<double>(d).count();
}

void Merge(LoadStats&& other, LoadStats* into) {
  into->answered += other.answered;
  into->stream_calls += other.stream_calls;
  for (const auto& [k, v] : other.errors) into->errors[k] += v;
  for (const auto& [k, v] : other.results) into->results[k] += v;
  into->latency_us.insert(into->latency_us.end(), other.latency_us.begin(),
                          other.latency_us.end());
}

// One stream result answered at `now`: its status counted, and its latency
// when index is one of the first `sent_count` requests, whose send times
// `sent` holds.
void Answer(const v1::CalibrateResponse& response, int64_t index,
            const std::vector<Clock::time_point>& sent, int64_t sent_count,
            Clock::time_point now, LoadStats* s) {
  s->answered += 1;
  s->results[v1::Status_Name(response.result().status())] += 1;
  if (index >= 0 && index < sent_count) {
    s->latency_us.push_back(std::chrono::duration<double, std::micro>(
                                now - sent[static_cast<size_t>(index)])
                                .count());
  }
}

void CountError(const absl::Status& status, LoadStats* stats) {
  stats->errors[absl::StatusCodeToString(status.code())] += 1;
}

// How much work a case does: until a deadline, or a number of requests
// shared by its threads.
class Budget {
 public:
  Budget(double duration_s, int64_t requests)
      : duration_s_(duration_s), requests_(requests) {}
  void Start(Clock::time_point start) {
    deadline_ = start + std::chrono::duration_cast<Clock::duration>(
                            std::chrono::duration<double>(duration_s_));
    taken_ = 0;
  }
  // Up to n more requests for a thread; 0 when the case is over (or the run
  // interrupted).
  int64_t Take(int64_t n) {
    if (Interrupted()) return 0;
    if (requests_ <= 0) return Clock::now() < deadline_ ? n : 0;
    const int64_t got = taken_.fetch_add(n);
    if (got >= requests_) return 0;
    return std::min(n, requests_ - got);
  }

 private:
  double duration_s_;
  int64_t requests_;
  Clock::time_point deadline_;
  std::atomic<int64_t> taken_{0};
};

// Runs body(i) on n threads from a common start (returned in *start) while
// this thread calls tick() every 100 ms; returns when all have finished.
// *seconds: from the start to the last thread's end.
void RunThreads(int n, Budget* budget,
                const std::function<void(int, LoadStats*)>& body,
                const std::function<void()>& tick, LoadStats* merged) {
  std::atomic<bool> go{false};
  std::atomic<int> finished{0};
  std::vector<LoadStats> stats(static_cast<size_t>(n));
  std::vector<Clock::time_point> ends(static_cast<size_t>(n));
  std::vector<std::thread> threads;
  for (int i = 0; i < n; ++i) {
    threads.emplace_back([&, i] {
      while (!go.load(std::memory_order_acquire)) std::this_thread::yield();
      body(i, &stats[static_cast<size_t>(i)]);
      ends[static_cast<size_t>(i)] = Clock::now();
      finished.fetch_add(1);
    });
  }
  const Clock::time_point start = Clock::now();
  if (budget != nullptr) budget->Start(start);
  go.store(true, std::memory_order_release);
  while (finished.load() < n) {
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
    tick();
  }
  for (std::thread& t : threads) t.join();
  Clock::time_point end = start;
  for (const Clock::time_point& e : ends) end = std::max(end, e);
  for (LoadStats& s : stats) Merge(std::move(s), merged);
  merged->seconds = Seconds(end - start);
}

// One Client (one channel, one TCP connection) per simulated client.
// Channels with identical arguments share gRPC's global subchannel pool,
// i.e. one connection; separate cell programs would each have their own, so
// each client gets a receive limit one byte apart (256 MiB + i), which makes
// its channel arguments, and so its connection, distinct.
std::vector<std::unique_ptr<Client>> MakeClients(const std::string& address,
                                                 int n, std::string* error) {
  std::vector<std::unique_ptr<Client>> clients;
  for (int i = 0; i < n && !Interrupted(); ++i) {
    ClientOptions options;
    options.address = address;
    options.timeout = std::chrono::milliseconds(30000);
    options.max_attempts = 1;  // errors are counted, not retried away
    options.max_receive_bytes = (256 << 20) + i;
    clients.push_back(std::make_unique<Client>(options));
    const absl::Status ready =
        clients.back()->WaitForReady(std::chrono::milliseconds(10000));
    if (!ready.ok()) {
      *error = std::string(ready.message());
      return {};
    }
  }
  return clients;
}

void SortLatencies(LoadStats* s) {
  std::sort(s->latency_us.begin(), s->latency_us.end());
}

// ---------------------------------------------------------------------------
// Unary: each thread one client, closed loop (the next call when the last
// one answered).
LoadStats RunUnary(bool echo, std::vector<std::unique_ptr<Client>>& clients,
                   const std::vector<v1::CalibrateRequest>& pool,
                   const LoadOptions& settings,
                   const std::function<void()>& tick) {
  Budget budget(settings.duration_s, settings.requests);
  LoadStats merged;
  const int n = static_cast<int>(clients.size());
  RunThreads(
      n, &budget,
      [&](int i, LoadStats* s) {
        Client& client = *clients[static_cast<size_t>(i)];
        size_t k = static_cast<size_t>(i) * 7919;
        s->latency_us.reserve(1 << 16);
        while (budget.Take(1) > 0) {
          const v1::CalibrateRequest& request = pool[k++ % pool.size()];
          const Clock::time_point a = Clock::now();
          absl::Status status;
          if (echo) {
            status = client.Echo(request).status();
          } else {
            absl::StatusOr<v1::CalibrateResponse> r = client.Calibrate(request);
            status = r.status();
            if (r.ok()) s->results[v1::Status_Name(r->result().status())] += 1;
          }
          const Clock::time_point b = Clock::now();
          if (status.ok()) {
            s->answered += 1;
            s->latency_us.push_back(
                std::chrono::duration<double, std::micro>(b - a).count());
          } else {
            CountError(status, s);
          }
        }
      },
      tick, &merged);
  SortLatencies(&merged);
  return merged;
}

// Streams: each thread one client, repeated stream RPCs of up to
// batch_size requests. CalibrateBatch in its generator form, so the latency
// of each problem (from the moment it is handed to the client's writer to
// its answer) is measured; EchoBatch answers the stream as a whole, so its
// per-problem latency is not measured. Both copy each request from the
// same per-thread vector.
LoadStats RunStreams(bool echo, std::vector<std::unique_ptr<Client>>& clients,
                     const std::vector<v1::CalibrateRequest>& pool,
                     const LoadOptions& settings,
                     const std::function<void()>& tick) {
  Budget budget(settings.duration_s, settings.requests);
  LoadStats merged;
  const int n = static_cast<int>(clients.size());
  // Problems per stream RPC. With a request count, every stream gets a
  // share even when the count is below streams x batch_size.
  int64_t take = settings.batch_size;
  if (settings.requests > 0) {
    take = std::min<int64_t>(take, (settings.requests + n - 1) / n);
  }
  std::vector<std::vector<v1::CalibrateRequest>> batches(
      static_cast<size_t>(n));
  for (int i = 0; i < n; ++i) {
    for (int64_t k = 0; k < take; ++k) {
      batches[static_cast<size_t>(i)].push_back(
          pool[(static_cast<size_t>(i) * 7919 + k) % pool.size()]);
    }
  }
  RunThreads(
      n, &budget,
      [&](int i, LoadStats* s) {
        Client& client = *clients[static_cast<size_t>(i)];
        const std::vector<v1::CalibrateRequest>& full =
            batches[static_cast<size_t>(i)];
        std::vector<Clock::time_point> sent(full.size());
        int64_t b = 0;
        while ((b = budget.Take(take)) > 0) {
          s->stream_calls += 1;
          if (echo) {
            // Only a last, shorter RPC copies a prefix first.
            const absl::Status status =
                b == static_cast<int64_t>(full.size())
                    ? client.EchoBatch(full, settings.stream_options)
                    : client.EchoBatch(std::vector<v1::CalibrateRequest>(
                                           full.begin(), full.begin() + b),
                                       settings.stream_options);
            if (status.ok()) {
              s->answered += b;
            } else {
              CountError(status, s);
            }
            continue;
          }
          int64_t next = 0;
          const absl::Status status = client.CalibrateStream(
              [&](v1::CalibrateRequest* request) {
                if (next == b || Interrupted()) return false;
                sent[static_cast<size_t>(next)] = Clock::now();
                *request = full[static_cast<size_t>(next)];
                ++next;
                return true;
              },
              [&](int64_t index, v1::CalibrateResponse&& response) {
                Answer(response, index, sent, b, Clock::now(), s);
              },
              settings.stream_options);
          if (!status.ok()) CountError(status, s);
        }
      },
      tick, &merged);
  SortLatencies(&merged);
  return merged;
}

// Fleet: problems 0 .. total-1 made on the fly (MovedFleetRequest of
// templates[index % templates.size()]), split over the clients (client i
// takes i, i + n, ...), one stream each.
LoadStats RunFleet(bool echo, std::vector<std::unique_ptr<Client>>& clients,
                   const std::vector<v1::CalibrateRequest>& templates,
                   uint64_t seed, int64_t total, int tools,
                   const LoadOptions& settings, std::atomic<int64_t>* done,
                   double* generate_s, const std::function<void()>& tick) {
  LoadStats merged;
  const int n = static_cast<int>(clients.size());
  std::vector<double> gen(static_cast<size_t>(n), 0.0);
  RunThreads(
      n, nullptr,
      [&](int i, LoadStats* s) {
        Client& client = *clients[static_cast<size_t>(i)];
        int64_t next = i;  // global index of the next problem
        auto make = [&](v1::CalibrateRequest* request) {
          const Clock::time_point a = Clock::now();
          *request = MovedFleetRequest(
              templates[static_cast<size_t>(next) % templates.size()], seed,
              next, tools);
          gen[static_cast<size_t>(i)] += Seconds(Clock::now() - a);
          next += n;
        };
        if (echo) {
          std::vector<v1::CalibrateRequest> batch;
          while (next < total && !Interrupted()) {
            batch.clear();
            while (next < total &&
                   static_cast<int>(batch.size()) < settings.batch_size) {
              make(&batch.emplace_back());
            }
            s->stream_calls += 1;
            const absl::Status status =
                client.EchoBatch(batch, settings.stream_options);
            if (status.ok()) {
              s->answered += static_cast<int64_t>(batch.size());
              done->fetch_add(static_cast<int64_t>(batch.size()));
            } else {
              CountError(status, s);
            }
          }
          return;
        }
        const int64_t mine = total > i ? (total - i + n - 1) / n : 0;
        std::vector<Clock::time_point> sent(static_cast<size_t>(mine));
        int64_t count = 0;  // index within this stream
        s->stream_calls = 1;
        s->latency_us.reserve(static_cast<size_t>(mine));
        const absl::Status status = client.CalibrateStream(
            [&](v1::CalibrateRequest* request) {
              if (next >= total || Interrupted()) return false;
              make(request);
              sent[static_cast<size_t>(count++)] = Clock::now();
              return true;
            },
            [&](int64_t index, v1::CalibrateResponse&& response) {
              Answer(response, index, sent, mine, Clock::now(), s);
              done->fetch_add(1, std::memory_order_relaxed);
            },
            settings.stream_options);
        if (!status.ok()) CountError(status, s);
      },
      tick, &merged);
  *generate_s = 0;
  for (double g : gen) *generate_s += g;
  SortLatencies(&merged);
  return merged;
}

}  // namespace

absl::StatusOr<std::vector<UnaryCase>> MeasureUnary(
    const std::string& address, const LoadOptions& options,
    const std::vector<v1::CalibrateRequest>& pool) {
  std::vector<UnaryCase> cases;
  Progress progress("load unary (cases)",
                    static_cast<long>(2 * options.clients.size()));
  long cases_done = 0;
  auto tick = [&] { progress.Update(cases_done); };
  for (int c : options.clients) {
    std::string error;
    std::vector<std::unique_ptr<Client>> clients =
        MakeClients(address, c, &error);
    if (Interrupted()) return absl::CancelledError("interrupted");
    if (clients.empty()) return absl::UnavailableError(error);
    // Warm-up: connections up, server threads and caches warm.
    for (auto& client : clients) {
      for (int k = 0; k < 10; ++k) {
        (void)client->Echo(pool[k % pool.size()]);
        (void)client->Calibrate(pool[k % pool.size()]);
      }
    }
    UnaryCase unary;
    unary.clients = c;
    unary.calibrate = RunUnary(false, clients, pool, options, tick);
    ++cases_done;
    if (Interrupted()) return absl::CancelledError("interrupted");
    unary.echo = RunUnary(true, clients, pool, options, tick);
    ++cases_done;
    if (Interrupted()) return absl::CancelledError("interrupted");
    cases.push_back(std::move(unary));
  }
  progress.Finish();
  return cases;
}

absl::StatusOr<std::vector<StreamCase>> MeasureStreams(
    const std::string& address, const LoadOptions& options,
    const std::vector<v1::CalibrateRequest>& pool) {
  std::vector<StreamCase> cases;
  Progress progress("load stream (cases)",
                    static_cast<long>(2 * options.streams.size()));
  long cases_done = 0;
  auto tick = [&] { progress.Update(cases_done); };
  for (int c : options.streams) {
    std::string error;
    std::vector<std::unique_ptr<Client>> clients =
        MakeClients(address, c, &error);
    if (Interrupted()) return absl::CancelledError("interrupted");
    if (clients.empty()) return absl::UnavailableError(error);
    {
      const std::vector<v1::CalibrateRequest> warm(
          pool.begin(), pool.begin() + std::min<size_t>(pool.size(), 64));
      for (auto& client : clients) {
        (void)client->EchoBatch(warm, options.stream_options);
        (void)client->CalibrateBatch(
            warm, [](int64_t, v1::CalibrateResponse&&) {},
            options.stream_options);
      }
    }
    StreamCase stream;
    stream.streams = c;
    stream.calibrate = RunStreams(false, clients, pool, options, tick);
    ++cases_done;
    if (Interrupted()) return absl::CancelledError("interrupted");
    stream.echo = RunStreams(true, clients, pool, options, tick);
    ++cases_done;
    if (Interrupted()) return absl::CancelledError("interrupted");
    cases.push_back(std::move(stream));
  }
  progress.Finish();
  return cases;
}

absl::StatusOr<FleetRun> MeasureFleet(
    const std::string& address, const LoadOptions& options,
    const std::function<std::optional<int64_t>(const std::string&)>& memory) {
  const int64_t total = options.FleetProblems();
  std::string error;
  std::vector<std::unique_ptr<Client>> clients =
      MakeClients(address, options.fleet_streams, &error);
  if (Interrupted()) return absl::CancelledError("interrupted");
  if (clients.empty()) return absl::UnavailableError(error);
  std::vector<v1::CalibrateRequest> templates;
  for (int64_t i = 0;
       i < std::min<int64_t>(options.fleet_templates, total) && !Interrupted();
       ++i) {
    templates.push_back(
        FleetRequest(static_cast<uint64_t>(options.seed), i, options.tools));
  }
  if (Interrupted()) return absl::CancelledError("interrupted");
  FleetRun fleet;
  fleet.templates = static_cast<int64_t>(templates.size());
  fleet.vmhwm_kb_before = memory("VmHWM");
  for (const bool echo : {false, true}) {
    std::atomic<int64_t> done{0};
    Progress progress(echo ? "load fleet EchoBatch (problems)"
                           : "load fleet CalibrateBatch (problems)",
                      static_cast<long>(total));
    double generate_s = 0;
    LoadStats stats =
        RunFleet(echo, clients, templates, static_cast<uint64_t>(options.seed),
                 total, options.tools, options, &done, &generate_s,
                 [&] { progress.Update(static_cast<long>(done.load())); });
    if (Interrupted()) return absl::CancelledError("interrupted");
    progress.Finish();
    (echo ? fleet.echo : fleet.calibrate) = std::move(stats);
    (echo ? fleet.echo_generate_s : fleet.calibrate_generate_s) = generate_s;
    (echo ? fleet.vmhwm_kb_after_echo : fleet.vmhwm_kb_after_calibrate) =
        memory("VmHWM");
  }
  fleet.vmrss_kb_after = memory("VmRSS");
  return fleet;
}

}  // namespace tcpcal::bench
