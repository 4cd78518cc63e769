// The endpoint's server on 127.0.0.1 with an ephemeral port, against real client sockets. The
// clients run on their own io_context in the test's thread, polled in the same loop as the
// server, as the control loop will poll it: nothing here runs concurrently.
#include "mergemu/endpoint/server.hpp"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <array>
#include <cerrno>
#include <chrono>
#include <memory>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>
#include <boost/asio/connect.hpp>
#include <boost/asio/ip/tcp.hpp>
#include <boost/asio/write.hpp>
#include <boost/system/system_error.hpp>
#include <nlohmann/json.hpp>

namespace mergemu::endpoint {
namespace {

namespace asio = boost::asio;
using tcp = asio::ip::tcp;
using nlohmann::json;

constexpr double kTolerance = 1e-12;
// How long a test waits for an exchange before it fails instead of hanging; never reached when
// the server works (a loopback exchange takes milliseconds).
constexpr auto kGiveUp = std::chrono::seconds(20);

// Connects, sends `bytes` (possibly nothing), and reads until the server closes.
class Client {
 public:
  Client(int port, std::string bytes) : socket_(io_), sent_(std::move(bytes)) {
    socket_.async_connect(
        tcp::endpoint(asio::ip::make_address("127.0.0.1"), static_cast<unsigned short>(port)),
        [this](const boost::system::error_code& error) {
          if (error) return Finish(error);
          if (sent_.empty()) return Read();
          asio::async_write(socket_, asio::buffer(sent_),
                            [this](const boost::system::error_code& e, std::size_t) {
                              if (e) return Finish(e);
                              Read();
                            });
        });
  }

  void Poll() {
    if (io_.stopped()) io_.restart();
    io_.poll();
  }
  [[nodiscard]] bool done() const { return done_; }
  [[nodiscard]] const boost::system::error_code& error() const { return error_; }
  [[nodiscard]] const std::string& received() const { return received_; }

  // The status code of the first response, 0 when there was none.
  [[nodiscard]] int status() const {
    if (received_.rfind("HTTP/1.1 ", 0) != 0 || received_.size() < 12) return 0;
    return std::stoi(received_.substr(9, 3));
  }
  [[nodiscard]] std::string body() const {
    const auto end = received_.find("\r\n\r\n");
    return end == std::string::npos ? "" : received_.substr(end + 4);
  }
  [[nodiscard]] bool HasHeader(const std::string& line) const {
    const auto end = received_.find("\r\n\r\n");
    return received_.substr(0, end).find("\r\n" + line + "\r\n") != std::string::npos;
  }

 private:
  void Read() {
    socket_.async_read_some(asio::buffer(buffer_),
                            [this](const boost::system::error_code& error, std::size_t n) {
                              received_.append(buffer_.data(), n);
                              if (error) return Finish(error);
                              Read();
                            });
  }
  void Finish(const boost::system::error_code& error) {
    error_ = error;
    done_ = true;
  }

  asio::io_context io_;
  tcp::socket socket_;
  std::string sent_;
  std::array<char, 4096> buffer_{};
  std::string received_;
  boost::system::error_code error_;
  bool done_{false};
};

DaemonState SampleState() {
  DaemonState s;
  s.time_s = 42.25;
  s.steps_per_second = 500.0;
  s.vehicles_by_road = {{"main", 3}, {"ramp", 1}};
  s.merges = 2;
  s.mu_by_vehicle = {{"main.0", 0.5}, {"main.1", 0.75}};
  s.policy = "learned";
  return s;
}

EndpointParams Loopback() {
  EndpointParams p;
  p.host = "127.0.0.1";
  p.port = 0;
  return p;
}

// Polls the server and the clients until `until` holds; returns the actions the server
// reported. Fails the test when kGiveUp passes first.
template <typename Until>
std::vector<ControlAction> Drive(Server& server, const DaemonState& state,
                                 const std::vector<Client*>& clients, Until until) {
  std::vector<ControlAction> actions;
  const auto deadline = std::chrono::steady_clock::now() + kGiveUp;
  while (!until()) {
    if (std::chrono::steady_clock::now() > deadline) {
      ADD_FAILURE() << "gave up waiting for the exchange";
      break;
    }
    for (const ControlAction& a : server.Poll(state)) actions.push_back(a);
    for (Client* c : clients) c->Poll();
  }
  return actions;
}

std::vector<ControlAction> Exchange(Server& server, const DaemonState& state, Client& client) {
  return Drive(server, state, {&client}, [&] { return client.done(); });
}

std::string Get(const std::string& target) {
  return "GET " + target + " HTTP/1.1\r\nHost: 127.0.0.1\r\nConnection: close\r\n\r\n";
}

std::string Post(const std::string& target, const std::string& body,
                 const std::string& extra_headers = "") {
  return "POST " + target + " HTTP/1.1\r\nHost: 127.0.0.1\r\nConnection: close\r\n" +
         extra_headers +
         "Content-Type: application/json\r\nContent-Length: " + std::to_string(body.size()) +
         "\r\n\r\n" + body;
}

TEST(EndpointParams, RejectsWhatCannotBeServedSafely) {
  const auto invalid = [](auto change) {
    EndpointParams p = Loopback();
    change(p);
    const auto error = p.Validate();
    return error ? error->Message() : std::string();
  };
  EXPECT_EQ(invalid([](EndpointParams& p) { p.host = "localhost"; }).rfind("host = ", 0), 0u);
  EXPECT_EQ(invalid([](EndpointParams& p) { p.host = ""; }).rfind("host = ", 0), 0u);
  EXPECT_EQ(invalid([](EndpointParams& p) { p.port = -1; }).rfind("port = -1", 0), 0u);
  EXPECT_EQ(invalid([](EndpointParams& p) { p.port = 65536; }).rfind("port = 65536", 0), 0u);
  EXPECT_EQ(invalid([](EndpointParams& p) { p.host = "0.0.0.0"; }).rfind("token = ", 0), 0u);
  EXPECT_EQ(invalid([](EndpointParams& p) { p.host = "192.168.1.4"; }).rfind("token = ", 0), 0u);
  EXPECT_EQ(invalid([](EndpointParams& p) { p.token = "has space"; }).rfind("token = ", 0), 0u);
  EXPECT_EQ(invalid([](EndpointParams& p) { p.body_limit_bytes = 0; }).rfind("body_limit", 0), 0u);
  EXPECT_EQ(invalid([](EndpointParams& p) { p.read_timeout_s = 0.0; }).rfind("read_timeout", 0),
            0u);
  EXPECT_EQ(invalid([](EndpointParams& p) { p.max_connections = 0; }).rfind("max_conn", 0), 0u);
  EXPECT_EQ(invalid([](EndpointParams& p) { p.max_handlers_per_poll = 0; }).rfind("max_hand", 0),
            0u);
  EXPECT_EQ(invalid([](EndpointParams& p) { p.poll_budget_s = 0.0; }).rfind("poll_budget", 0), 0u);
  EXPECT_EQ(invalid([](EndpointParams& p) { p.poll_interval_s = -1.0; }).rfind("poll_interval", 0),
            0u);
  // Valid: the defaults, IPv6 loopback, any address with a token.
  EXPECT_EQ(invalid([](EndpointParams&) {}), "");
  EXPECT_EQ(invalid([](EndpointParams& p) { p.host = "::1"; }), "");
  EXPECT_EQ(invalid([](EndpointParams& p) {
              p.host = "0.0.0.0";
              p.token = "t0ken";
            }),
            "");
}

TEST(ParseListen, RejectsWhatIsNotHostColonPort) {
  for (const char* bad : {"", "8080", ":8080", "127.0.0.1:", "127.0.0.1:http", "127.0.0.1:65536",
                          "127.0.0.1:123456", "::1:8080", "[::1:8080", "[]:8080", "127.0.0.1:-1"}) {
    EndpointParams p;
    std::string message;
    EXPECT_FALSE(ParseListen(bad, &p, &message)) << bad;
    EXPECT_EQ(message.rfind(std::string("listen = ") + bad + ": expected", 0), 0u) << message;
    EXPECT_EQ(p.host, EndpointParams{}.host);
  }
}

TEST(ParseListen, SetsHostAndPort) {
  EndpointParams p;
  std::string message;
  ASSERT_TRUE(ParseListen("10.0.0.2:8080", &p, &message)) << message;
  EXPECT_EQ(p.host, "10.0.0.2");
  EXPECT_EQ(p.port, 8080);
  ASSERT_TRUE(ParseListen("[::1]:0", &p, &message)) << message;
  EXPECT_EQ(p.host, "::1");
  EXPECT_EQ(p.port, 0);
  EXPECT_FALSE(p.Validate().has_value()) << p.Validate()->Message();
}

TEST(Server, InvalidParamsOrABoundPortThrow) {
  EndpointParams bad = Loopback();
  bad.host = "0.0.0.0";
  EXPECT_THROW(Server{bad}, std::invalid_argument);

  Server first(Loopback());
  ASSERT_GT(first.port(), 0);
  EndpointParams same = Loopback();
  same.port = first.port();
  EXPECT_THROW(Server{same}, boost::system::system_error);
}

TEST(Server, MalformedRequestIs400AndServingGoesOn) {
  Server server(Loopback());
  const DaemonState state = SampleState();
  for (const char* garbage : {"GARBAGE\r\n\r\n", "GET /status HTTP/9.9\r\n\r\n",
                              "GET /status HTTP/1.1\r\nBad Header Line\r\n\r\n",
                              "POST /pause HTTP/1.1\r\nContent-Length: x\r\n\r\n"}) {
    Client client(server.port(), garbage);
    const auto actions = Exchange(server, state, client);
    EXPECT_EQ(client.status(), 400) << garbage;
    EXPECT_TRUE(actions.empty());
  }
  EXPECT_EQ(server.stats().bad_requests, 4u);
  Client good(server.port(), Get("/status"));
  (void)Exchange(server, state, good);
  EXPECT_EQ(good.status(), 200);
}

TEST(Server, BodyOverTheLimitIs413AndAtTheLimitIsServed) {
  Server server(Loopback());
  const std::size_t limit = EndpointParams{}.body_limit_bytes;
  const std::string request = R"({"policy": "learned"})";
  std::string at_limit = request + std::string(limit - request.size(), ' ');

  Client over(server.port(), Post("/policy", at_limit + " "));
  const auto rejected = Exchange(server, SampleState(), over);
  EXPECT_EQ(over.status(), 413);
  EXPECT_TRUE(rejected.empty());

  Client at(server.port(), Post("/policy", at_limit));
  const auto accepted = Exchange(server, SampleState(), at);
  EXPECT_EQ(at.status(), 200);
  ASSERT_EQ(accepted.size(), 1u);
  EXPECT_EQ(accepted[0].policy, PolicyKind::kLearned);
}

TEST(Server, GetStatusOverASocket) {
  Server server(Loopback());
  const DaemonState state = SampleState();
  Client client(server.port(), Get("/status"));
  const auto actions = Exchange(server, state, client);
  ASSERT_EQ(client.status(), 200) << client.received();
  EXPECT_TRUE(client.HasHeader("Content-Type: application/json"));
  EXPECT_TRUE(actions.empty());
  const json body = json::parse(client.body());
  EXPECT_NEAR(body.at("time_s").get<double>(), state.time_s, kTolerance);
  EXPECT_EQ(body.at("merges").get<std::int64_t>(), state.merges);
  EXPECT_EQ(body.at("policy").get<std::string>(), state.policy);
  EXPECT_NEAR(body.at("mu_by_vehicle").at("main.1").get<double>(), 0.75, kTolerance);
  EXPECT_EQ(server.stats().requests, 1u);
}

TEST(Server, ErrorsAndActionsOverASocket) {
  Server server(Loopback());
  const DaemonState state = SampleState();
  Client missing(server.port(), Get("/nowhere"));
  (void)Exchange(server, state, missing);
  EXPECT_EQ(missing.status(), 404);

  Client wrong(server.port(), Get("/pause"));
  (void)Exchange(server, state, wrong);
  EXPECT_EQ(wrong.status(), 405);
  EXPECT_TRUE(wrong.HasHeader("Allow: POST")) << wrong.received();

  // Kept alive by HTTP/1.1 by default, but a HEAD's 405 ends the connection.
  Client head(server.port(), "HEAD /status HTTP/1.1\r\nHost: 127.0.0.1\r\n\r\n");
  (void)Exchange(server, state, head);
  EXPECT_EQ(head.status(), 405);
  EXPECT_TRUE(head.HasHeader("Allow: GET")) << head.received();

  Client bad_json(server.port(), Post("/policy", "{nope"));
  EXPECT_TRUE(Exchange(server, state, bad_json).empty());
  EXPECT_EQ(bad_json.status(), 400);

  Client policy(server.port(), Post("/policy", R"({"policy": "fixed", "mu": 1.5})"));
  const auto actions = Exchange(server, state, policy);
  EXPECT_EQ(policy.status(), 200);
  ASSERT_EQ(actions.size(), 1u);
  EXPECT_EQ(actions[0].kind, ActionKind::kSetPolicy);
  EXPECT_NEAR(actions[0].fixed_mu, 1.5, kTolerance);
}

TEST(Server, TokenIsCheckedOnMutatingRequests) {
  EndpointParams p = Loopback();
  p.token = "abc123";
  Server server(p);
  const DaemonState state = SampleState();
  Client none(server.port(), Post("/stop", ""));
  EXPECT_TRUE(Exchange(server, state, none).empty());
  EXPECT_EQ(none.status(), 401);

  Client wrong(server.port(), Post("/stop", "", "Authorization: Bearer abc124\r\n"));
  EXPECT_TRUE(Exchange(server, state, wrong).empty());
  EXPECT_EQ(wrong.status(), 403);

  Client right(server.port(), Post("/stop", "", "authorization: Bearer abc123\r\n"));
  const auto actions = Exchange(server, state, right);
  EXPECT_EQ(right.status(), 200);
  ASSERT_EQ(actions.size(), 1u);
  EXPECT_EQ(actions[0].kind, ActionKind::kStop);

  Client read(server.port(), Get("/metrics"));
  (void)Exchange(server, state, read);
  EXPECT_EQ(read.status(), 200);
}

TEST(Server, PipelinedRequestsOnOneConnectionAreAnsweredInOrder) {
  Server server(Loopback());
  const std::string keep_alive = "POST /pause HTTP/1.1\r\nHost: 127.0.0.1\r\n\r\n";
  Client client(server.port(), keep_alive + Post("/resume", ""));
  const auto actions = Exchange(server, SampleState(), client);
  ASSERT_EQ(actions.size(), 2u);
  EXPECT_EQ(actions[0].kind, ActionKind::kPause);
  EXPECT_EQ(actions[1].kind, ActionKind::kResume);
  const std::string& r = client.received();
  EXPECT_EQ(r.find("HTTP/1.1 200"), 0u);
  EXPECT_NE(r.find("HTTP/1.1 200", 1), std::string::npos);
}

TEST(Server, StateIsBuiltOnlyWhenARequestNeedsIt) {
  Server server(Loopback());
  int built = 0;
  const std::function<DaemonState()> state = [&] {
    ++built;
    return SampleState();
  };
  for (int i = 0; i < 100; ++i) EXPECT_TRUE(server.Poll(state).empty());
  EXPECT_EQ(built, 0);
  Client client(server.port(), Get("/status"));
  const auto deadline = std::chrono::steady_clock::now() + kGiveUp;
  while (!client.done() && std::chrono::steady_clock::now() < deadline) {
    (void)server.Poll(state);
    client.Poll();
  }
  EXPECT_EQ(client.status(), 200);
  EXPECT_EQ(built, 1);
}

TEST(Server, IdleConnectionDoesNotBlockPollOrOtherClients) {
  Server server(Loopback());
  const DaemonState state = SampleState();
  Client idle(server.port(), "");
  (void)Drive(server, state, {&idle}, [&] { return server.stats().accepted == 1; });
  for (int i = 0; i < 3; ++i) {
    Client client(server.port(), Get("/status"));
    (void)Drive(server, state, {&idle, &client}, [&] { return client.done(); });
    EXPECT_EQ(client.status(), 200);
  }
  EXPECT_FALSE(idle.done());  // Still open: the default timeout is seconds away.
  EXPECT_EQ(server.stats().timeouts, 0u);
}

TEST(Server, IdleConnectionIsClosedAfterTheReadTimeout) {
  EndpointParams p = Loopback();
  p.read_timeout_s = 0.05;
  Server server(p);
  Client idle(server.port(), "");
  Client half(server.port(), "GET /status HTTP/1.1\r\nHost: 127");
  // The timer closes the socket before the read's completion (which counts the timeout) runs,
  // and a poll runs only a few handlers: drive until the count is in or the test gives up.
  (void)Drive(server, SampleState(), {&idle, &half},
              [&] { return idle.done() && half.done() && server.stats().timeouts >= 2; });
  EXPECT_TRUE(idle.received().empty());
  EXPECT_TRUE(half.received().empty());
  EXPECT_EQ(server.stats().timeouts, 2u);
}

TEST(Server, ConnectionsBeyondTheLimitAreClosed) {
  EndpointParams p = Loopback();
  p.max_connections = 1;
  p.evict_after_s = 1e6;  // The idle one has not waited long enough to be evicted.
  Server server(p);
  const DaemonState state = SampleState();
  Client idle(server.port(), "");
  (void)Drive(server, state, {&idle}, [&] { return server.stats().accepted == 1; });
  Client extra(server.port(), Get("/status"));
  (void)Drive(server, state, {&idle, &extra}, [&] { return extra.done(); });
  EXPECT_EQ(extra.status(), 0);
  EXPECT_EQ(server.stats().rejected, 1u);
  EXPECT_FALSE(idle.done());
}

// A client that sends its request a byte at a time, one byte per tick, and connects again
// whenever the server closes it: the slow client of a slowloris attack. Plain non-blocking
// sockets, ticked from the test's loop.
class SlowClient {
 public:
  SlowClient(int port, std::string request) : port_(port), request_(std::move(request)) {
    Connect();
  }
  ~SlowClient() { ::close(fd_); }
  SlowClient(const SlowClient&) = delete;
  SlowClient& operator=(const SlowClient&) = delete;

  // Sends the next byte; reconnects when the server has closed the connection.
  void Tick() {
    char scratch[512];
    const ssize_t n = ::recv(fd_, scratch, sizeof scratch, MSG_DONTWAIT);
    const bool closed = n == 0 || (n < 0 && errno != EAGAIN && errno != EWOULDBLOCK);
    if (!closed && sent_ < request_.size() &&
        ::send(fd_, request_.data() + sent_, 1, MSG_NOSIGNAL | MSG_DONTWAIT) == 1) {
      ++sent_;
      return;
    }
    if (closed) {
      ++closed_;
      ::close(fd_);
      Connect();
    }
  }
  [[nodiscard]] int times_closed() const { return closed_; }

 private:
  void Connect() {
    fd_ = ::socket(AF_INET, SOCK_STREAM | SOCK_NONBLOCK, 0);
    sockaddr_in address{};
    address.sin_family = AF_INET;
    address.sin_port = htons(static_cast<std::uint16_t>(port_));
    address.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    (void)::connect(fd_, reinterpret_cast<sockaddr*>(&address), sizeof address);  // In progress.
    sent_ = 0;
  }

  int port_;
  std::string request_;
  int fd_{-1};
  std::size_t sent_{0};
  int closed_{0};
};

// A request whose header alone takes longer to trickle than any deadline in these tests.
std::string LongRequest() {
  return "GET /status HTTP/1.1\r\nHost: 127.0.0.1\r\nX-Pad: " + std::string(4000, 'p') + "\r\n\r\n";
}

TEST(Server, TricklingClientCannotStretchTheRequestDeadline) {
  // A byte every few milliseconds would keep a per-read timeout from ever firing; the deadline
  // is for the whole request, so the server closes the connection.
  EndpointParams p = Loopback();
  p.read_timeout_s = 0.2;
  Server server(p);
  SlowClient slow(server.port(), LongRequest());
  const auto deadline = std::chrono::steady_clock::now() + kGiveUp;
  while (slow.times_closed() == 0 && std::chrono::steady_clock::now() < deadline) {
    (void)server.Poll(SampleState());
    slow.Tick();
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  EXPECT_GE(slow.times_closed(), 1);
  EXPECT_GE(server.stats().timeouts, 1u);
}

TEST(Server, PromptClientIsAnsweredWhile64SlowOnesTrickle) {
  EndpointParams p = Loopback();  // 64 connections, evict after 0.25 s: the defaults.
  ASSERT_EQ(p.max_connections, 64u);
  // A deadline beyond the test, so the slow clients are not all closed and reconnected at once
  // (the deadline itself is the test above).
  p.read_timeout_s = 600.0;
  Server server(p);
  const DaemonState state = SampleState();
  std::vector<std::unique_ptr<SlowClient>> slow;
  for (int i = 0; i < 64; ++i) {
    slow.push_back(std::make_unique<SlowClient>(server.port(), LongRequest()));
  }
  auto last_tick = std::chrono::steady_clock::now();
  const auto tick = [&] {
    if (std::chrono::steady_clock::now() - last_tick < std::chrono::milliseconds(20)) return;
    last_tick = std::chrono::steady_clock::now();
    for (auto& c : slow) c->Tick();
  };
  // Every slot taken by a slow client, each older than evict_after_s.
  const auto full_since = std::chrono::steady_clock::now();
  const auto deadline = full_since + kGiveUp;
  while ((server.stats().accepted < 64 ||
          std::chrono::steady_clock::now() - full_since < std::chrono::milliseconds(400)) &&
         std::chrono::steady_clock::now() < deadline) {
    (void)server.Poll(state);
    tick();
  }
  ASSERT_GE(server.stats().accepted, 64u);
  constexpr int kProbes = 17;
  int answered = 0;
  for (int i = 0; i < kProbes; ++i) {
    Client probe(server.port(), Get("/status"));
    (void)Drive(server, state, {&probe}, [&] {
      tick();
      return probe.done();
    });
    if (probe.status() == 200) ++answered;
  }
  const ServerStats& st = server.stats();
  EXPECT_EQ(answered, kProbes) << "accepted " << st.accepted << ", rejected " << st.rejected
                               << ", evicted " << st.evicted << ", timeouts " << st.timeouts;
  EXPECT_EQ(st.rejected, 0u);
}

TEST(Server, OldestWaitingConnectionMakesRoomForANewOne) {
  EndpointParams p = Loopback();
  p.max_connections = 1;
  p.evict_after_s = 0.0;
  Server server(p);
  const DaemonState state = SampleState();
  Client idle(server.port(), "");
  (void)Drive(server, state, {&idle}, [&] { return server.stats().accepted == 1; });
  Client prompt(server.port(), Get("/status"));
  (void)Drive(server, state, {&idle, &prompt}, [&] { return prompt.done() && idle.done(); });
  EXPECT_EQ(prompt.status(), 200);
  EXPECT_TRUE(idle.received().empty());
  EXPECT_EQ(server.stats().evicted, 1u);
  EXPECT_EQ(server.stats().rejected, 0u);
}

}  // namespace
}  // namespace mergemu::endpoint
