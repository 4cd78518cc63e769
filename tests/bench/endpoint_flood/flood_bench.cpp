// The endpoint's cost to the control loop (docs/service.md). Runs `mergemu run`
// on the Bronx scenario with the endpoint on 127.0.0.1, three ways, interleaved over repeats:
//   quiet  nobody connects;
//   flood  --connections clients (200) on one client thread, each sending GET /status over and
//          over, reconnecting at once when the daemon closes it (beyond max_connections);
//   idle   one client that connects and sends nothing (reconnecting when the read timeout
//          closes it);
//   slow   --slow clients (64) trickling a request a byte every 100 ms (a header longer than
//          the read deadline allows, so none ever completes; each reconnects when closed), and
//          a prompt probe: a new connection with GET /status every 250 ms, answered or not.
// For slow, it also prints how many probes were answered and their latency.
// and prints the loop's steps per second (summary.json: metrics.steps / metrics.wall_s) and the
// endpoint's counters, and the largest share of the loop's wall time spent serving (summary.json:
// endpoint.serving_wall_s / metrics.wall_s). A bench, not a test: it prints figures and asserts
// nothing.
//
//   bench_endpoint_flood [--duration S] [--connections N] [--slow N] [--repeats R]
//                        [--backend B] [--modes quiet,flood,idle,slow] [--config FILE]   (default
//                        config/bronx_river_parkway.json; its
//                                           endpoint section sets the limits, --listen the port)
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <fcntl.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <memory>
#include <optional>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <boost/asio/connect.hpp>
#include <boost/asio/io_context.hpp>
#include <boost/asio/ip/tcp.hpp>
#include <boost/asio/steady_timer.hpp>
#include <boost/beast/core/flat_buffer.hpp>
#include <boost/beast/http/empty_body.hpp>
#include <boost/beast/http/read.hpp>
#include <boost/beast/http/string_body.hpp>
#include <boost/beast/http/write.hpp>
#include <nlohmann/json.hpp>

#include "mergemu/config/run_json.hpp"

extern char** environ;

namespace {

namespace asio = boost::asio;
namespace beast = boost::beast;
namespace http = beast::http;
namespace fs = std::filesystem;
using tcp = asio::ip::tcp;

struct Load {
  std::atomic<long> responses{0};
  std::atomic<long> connects{0};
  std::atomic<long> closed{0};  // Connections that ended (closed by the daemon, or refused).
};

// One client connection: GET /status, read the answer, again; a new connection when it ends.
class Hammer : public std::enable_shared_from_this<Hammer> {
 public:
  Hammer(asio::io_context& io, tcp::endpoint endpoint, Load& load, bool idle)
      : socket_(io), timer_(io), endpoint_(endpoint), load_(load), idle_(idle) {
    request_.version(11);
    request_.method(http::verb::get);
    request_.target("/status");
    request_.set(http::field::host, "127.0.0.1");
    request_.keep_alive(true);
  }

  void Start() {
    socket_.async_connect(endpoint_, [self = shared_from_this()](beast::error_code error) {
      if (error) return self->Again(true);
      ++self->load_.connects;
      self->idle_ ? self->WaitForClose() : self->Send();
    });
  }

 private:
  void Send() {
    http::async_write(socket_, request_,
                      [self = shared_from_this()](beast::error_code error, std::size_t) {
                        if (error) return self->Again(false);
                        self->Read();
                      });
  }

  void Read() {
    response_ = {};
    http::async_read(socket_, buffer_, response_,
                     [self = shared_from_this()](beast::error_code error, std::size_t) {
                       if (error) return self->Again(false);
                       ++self->load_.responses;
                       if (!self->response_.keep_alive()) return self->Again(false);
                       self->Send();
                     });
  }

  // The idle client reads nothing it was not sent; the daemon's read timeout ends it.
  void WaitForClose() {
    socket_.async_read_some(asio::buffer(scratch_),
                            [self = shared_from_this()](beast::error_code error, std::size_t) {
                              if (error) return self->Again(false);
                              self->WaitForClose();
                            });
  }

  // A refused connect waits a little (the daemon is not up yet); a closed one reconnects now.
  void Again(bool refused) {
    ++load_.closed;
    beast::error_code ignored;
    socket_.close(ignored);
    buffer_.clear();
    timer_.expires_after(std::chrono::milliseconds(refused ? 20 : 0));
    timer_.async_wait([self = shared_from_this()](beast::error_code error) {
      if (!error) self->Start();
    });
  }

  tcp::socket socket_;
  asio::steady_timer timer_;
  tcp::endpoint endpoint_;
  Load& load_;
  bool idle_;
  beast::flat_buffer buffer_;
  http::request<http::empty_body> request_;
  http::response<http::string_body> response_;
  char scratch_[512];
};

// A slowloris client: sends a request one byte every 100 ms, never finishing it (the header
// is longer than the daemon's read deadline lets it trickle); reconnects when closed.
class Trickler : public std::enable_shared_from_this<Trickler> {
 public:
  Trickler(asio::io_context& io, tcp::endpoint endpoint, Load& load)
      : socket_(io), timer_(io), endpoint_(endpoint), load_(load) {
    request_ = "GET /status HTTP/1.1\r\nHost: 127.0.0.1\r\nX-Pad: " + std::string(4000, 'p');
  }

  void Start() {
    sent_ = 0;
    socket_.async_connect(endpoint_, [self = shared_from_this()](beast::error_code error) {
      if (error) return self->Again(20);
      ++self->load_.connects;
      self->WaitForClose();
      self->Next();
    });
  }

 private:
  void Next() {
    timer_.expires_after(std::chrono::milliseconds(100));
    timer_.async_wait([self = shared_from_this()](beast::error_code error) {
      if (error || !self->socket_.is_open()) return;
      asio::async_write(self->socket_, asio::buffer(&self->request_[self->sent_ % 4000], 1),
                        [self](beast::error_code e, std::size_t) {
                          if (e) return;
                          ++self->sent_;
                          self->Next();
                        });
    });
  }
  void WaitForClose() {
    socket_.async_read_some(asio::buffer(scratch_),
                            [self = shared_from_this()](beast::error_code error, std::size_t) {
                              if (error) return self->Again(0);
                              self->WaitForClose();
                            });
  }
  void Again(int wait_ms) {
    ++load_.closed;
    beast::error_code ignored;
    socket_.close(ignored);
    timer_.cancel();
    auto retry = std::make_shared<asio::steady_timer>(socket_.get_executor());
    retry->expires_after(std::chrono::milliseconds(wait_ms));
    retry->async_wait([self = shared_from_this(), retry](beast::error_code error) {
      if (!error) self->Start();
    });
  }

  tcp::socket socket_;
  asio::steady_timer timer_;
  tcp::endpoint endpoint_;
  Load& load_;
  std::string request_;
  std::size_t sent_{0};
  char scratch_[512];
};

// The prompt client: every 250 ms a new connection, GET /status, read the answer; records
// whether it was answered (a refused or closed connection is not) and how long it took.
class Probe : public std::enable_shared_from_this<Probe> {
 public:
  Probe(asio::io_context& io, tcp::endpoint endpoint)
      : socket_(io), timer_(io), endpoint_(endpoint) {
    request_.version(11);
    request_.method(http::verb::get);
    request_.target("/status");
    request_.set(http::field::host, "127.0.0.1");
    request_.keep_alive(false);
  }
  void Start() {
    timer_.expires_after(std::chrono::milliseconds(250));
    timer_.async_wait([self = shared_from_this()](beast::error_code error) {
      if (!error) self->Once();
    });
  }
  long tried{0};
  long answered{0};
  std::vector<double> latency_ms;

 private:
  void Once() {
    ++tried;
    started_ = std::chrono::steady_clock::now();
    beast::error_code ignored;
    socket_.close(ignored);
    socket_.async_connect(endpoint_, [self = shared_from_this()](beast::error_code error) {
      if (error) return self->Start();
      http::async_write(self->socket_, self->request_, [self](beast::error_code e, std::size_t) {
        if (e) return self->Start();
        self->response_ = {};
        self->buffer_.clear();
        http::async_read(
            self->socket_, self->buffer_, self->response_,
            [self](beast::error_code r, std::size_t) {
              if (!r && self->response_.result_int() == 200) {
                ++self->answered;
                self->latency_ms.push_back(std::chrono::duration<double, std::milli>(
                                               std::chrono::steady_clock::now() - self->started_)
                                               .count());
              }
              self->Start();
            });
      });
    });
  }

  tcp::socket socket_;
  asio::steady_timer timer_;
  tcp::endpoint endpoint_;
  std::chrono::steady_clock::time_point started_{};
  beast::flat_buffer buffer_;
  http::request<http::empty_body> request_;
  http::response<http::string_body> response_;
};

std::string ReadFile(const fs::path& file) {
  std::ifstream in(file);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

struct Result {
  double steps_per_second{0.0};
  double simulated_s{0.0};
  double serving_fraction{0.0};  // Of the loop's wall time, spent serving the endpoint.
  long responses{0};
  long probes{0};
  long probes_answered{0};
  double probe_p50_ms{0.0};
  double probe_max_ms{0.0};
  nlohmann::json endpoint;
};

// One run of the daemon with the given load; its summary's figures.
Result RunOnce(const std::string& mode, const fs::path& dir, const std::string& config,
               double duration_s, int connections, int slow, const std::string& backend) {
  fs::create_directories(dir);
  std::vector<std::string> args = {
      MERGEMU_BINARY,      "run",         "--config",   config,
      "--policy",          "fixed",       "--backend",  backend,
      "--listen",          "127.0.0.1:0", "--duration", std::to_string(duration_s),
      "--no-trajectories", "--quiet",     "--out",      (dir / "out").string()};
  std::vector<char*> argv;
  for (std::string& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  const std::string err = (dir / "stderr.txt").string();
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, 1, "/dev/null", O_WRONLY, 0);
  posix_spawn_file_actions_addopen(&actions, 2, err.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  pid_t pid = -1;
  if (posix_spawn(&pid, MERGEMU_BINARY, &actions, nullptr, argv.data(), environ) != 0) {
    std::cerr << "cannot start " << MERGEMU_BINARY << "\n";
    std::exit(1);
  }
  posix_spawn_file_actions_destroy(&actions);

  const std::string marker = "listening on http://127.0.0.1:";
  int port = -1;
  while (port < 0) {
    const std::string text = ReadFile(err);
    const auto at = text.find(marker);
    if (at != std::string::npos && text.find('\n', at) != std::string::npos) {
      port = std::stoi(text.substr(at + marker.size()));
    } else if (::waitpid(pid, nullptr, WNOHANG) == pid) {
      std::cerr << "the daemon exited: " << text << "\n";
      std::exit(1);
    } else {
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
  }

  asio::io_context io;
  Load load;
  const tcp::endpoint endpoint(asio::ip::make_address("127.0.0.1"),
                               static_cast<unsigned short>(port));
  const int clients = mode == "flood" ? connections : mode == "idle" ? 1 : 0;
  for (int i = 0; i < clients; ++i) {
    std::make_shared<Hammer>(io, endpoint, load, mode == "idle")->Start();
  }
  std::shared_ptr<Probe> probe;
  if (mode == "slow") {
    for (int i = 0; i < slow; ++i) std::make_shared<Trickler>(io, endpoint, load)->Start();
    probe = std::make_shared<Probe>(io, endpoint);
    probe->Start();
  }
  std::thread client([&io] { io.run(); });
  int status = 0;
  ::waitpid(pid, &status, 0);
  io.stop();
  client.join();
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) {
    std::cerr << mode << ": the daemon failed: " << ReadFile(err) << "\n";
    std::exit(1);
  }
  // Through the daemon's summary reader, which checks its format_version.
  const std::optional<nlohmann::json> read =
      mergemu::config::ReadRunSummary((dir / "out/summary.json").string());
  if (!read) {
    std::cerr << mode << ": no summary in " << (dir / "out").string() << "\n";
    std::exit(1);
  }
  const nlohmann::json& summary = *read;
  const nlohmann::json& m = summary.at("metrics");
  Result r;
  r.steps_per_second = m.at("steps").get<double>() / m.at("wall_s").get<double>();
  r.simulated_s = m.at("simulated_s").get<double>();
  r.serving_fraction =
      summary.at("endpoint").at("serving_wall_s").get<double>() / m.at("wall_s").get<double>();
  r.responses = load.responses.load();
  r.endpoint = summary.at("endpoint");
  if (probe) {
    r.probes = probe->tried;
    r.probes_answered = probe->answered;
    std::vector<double> v = probe->latency_ms;
    std::sort(v.begin(), v.end());
    if (!v.empty()) {
      r.probe_p50_ms = v[v.size() / 2];
      r.probe_max_ms = v.back();
    }
  }
  return r;
}

}  // namespace

int main(int argc, char** argv) {
  double duration_s = 300.0;
  int connections = 200;
  int slow = 64;
  std::vector<std::string> modes = {"quiet", "flood", "idle"};
  int repeats = 3;
  std::string backend = "libtraci";
  std::string config = std::string(MERGEMU_SOURCE_DIR) + "/config/bronx_river_parkway.json";
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string flag = argv[i], value = argv[i + 1];
    if (flag == "--duration") {
      duration_s = std::stod(value);
    } else if (flag == "--connections") {
      connections = std::stoi(value);
    } else if (flag == "--slow") {
      slow = std::stoi(value);
    } else if (flag == "--modes") {
      modes.clear();
      std::istringstream list(value);
      for (std::string m; std::getline(list, m, ',');) modes.push_back(m);
    } else if (flag == "--repeats") {
      repeats = std::stoi(value);
    } else if (flag == "--backend") {
      backend = value;
    } else if (flag == "--config") {
      config = value;
    } else {
      std::cerr << "usage: bench_endpoint_flood [--duration S] [--connections N] [--slow N] "
                   "[--repeats R] [--backend libtraci|libsumo] [--modes quiet,flood,idle,slow] "
                   "[--config FILE]\n";
      return 2;
    }
  }
  ::setenv("MERGEMU_SCENARIO_DIR", MERGEMU_SCENARIO_DIR, 0);
  ::signal(SIGPIPE, SIG_IGN);
  const fs::path root = fs::temp_directory_path() / ("mergemu-flood-" + std::to_string(::getpid()));

  std::map<std::string, std::vector<Result>> results;
  for (int rep = 0; rep < repeats; ++rep) {
    for (const std::string& mode : modes) {
      const Result r = RunOnce(mode, root / (mode + std::to_string(rep)), config, duration_s,
                               connections, slow, backend);
      results[mode].push_back(r);
      std::printf(
          "rep %d %-5s %8.1f steps/s, %5.2f %% serving (%.0f s simulated; %ld responses; "
          "endpoint %s)\n",
          rep, mode.c_str(), r.steps_per_second, 100.0 * r.serving_fraction, r.simulated_s,
          r.responses, r.endpoint.dump().c_str());
      if (mode == "slow") {
        std::printf("rep %d slow  probes answered %ld of %ld, latency p50 %.1f ms, max %.1f ms\n",
                    rep, r.probes_answered, r.probes, r.probe_p50_ms, r.probe_max_ms);
      }
      std::fflush(stdout);
    }
  }
  fs::remove_all(root);

  std::printf("\nBronx, %s, %.0f simulated s per run, %d repeats, %d flood connections\n",
              backend.c_str(), duration_s, repeats, connections);
  std::printf("%-6s %12s %12s %12s %10s %10s\n", "mode", "mean st/s", "min st/s", "max st/s",
              "vs quiet", "serving");
  auto mean = [](const std::vector<Result>& v) {
    double sum = 0.0;
    for (const Result& r : v) sum += r.steps_per_second;
    return sum / static_cast<double>(v.size());
  };
  const double quiet = results.count("quiet") ? mean(results["quiet"]) : 0.0;
  for (const std::string& mode : modes) {
    double lo = 1e300, hi = 0.0, serving = 0.0;
    for (const Result& r : results[mode]) {
      serving = std::max(serving, r.serving_fraction);
      lo = std::min(lo, r.steps_per_second);
      hi = std::max(hi, r.steps_per_second);
    }
    const double m = mean(results[mode]);
    std::printf("%-6s %12.1f %12.1f %12.1f %+9.1f%% %9.2f%%\n", mode.c_str(), m, lo, hi,
                100.0 * (m / quiet - 1.0), 100.0 * serving);
  }
  return 0;
}
