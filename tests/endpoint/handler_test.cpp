// The endpoint's request handler, without sockets: every route and every error path.
#include "mergemu/endpoint/handler.hpp"

#include <cmath>
#include <limits>
#include <sstream>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

namespace mergemu::endpoint {
namespace {

using nlohmann::json;

constexpr double kTolerance = 1e-12;
constexpr const char* kToken = "s3cret-token";

DaemonState SampleState() {
  DaemonState s;
  s.time_s = 123.5;
  s.steps_per_second = 812.25;
  s.vehicles_by_road = {{"main", 7}, {"ramp", 2}, {"other", 1}};
  s.merges = 4;
  s.mu_by_vehicle = {{"main.0", 0.5}, {"main.1", 1.75}, {"ramp.3", std::nan("")}};
  s.policy = "fixed:0.5";
  s.last_errors = {"vehicle ramp.9 vanished", "teleport of main.4"};
  s.paused = true;
  return s;
}

Request Make(std::string method, std::string target, std::string body = "",
             std::string authorization = "") {
  Request r{std::move(method), std::move(target), std::move(body), {}};
  if (!authorization.empty()) r.headers["authorization"] = std::move(authorization);
  return r;
}

HandlerResult Handle(const Request& r, const std::string& token = "") {
  return HandleRequest(r, SampleState(), HandlerOptions{token});
}

std::string ErrorOf(const HandlerResult& result) {
  const json body = json::parse(result.response.body);
  return body.at("error").get<std::string>();
}

TEST(Handler, UnknownPathIs404) {
  for (const char* target : {"/", "/statusx", "/status/", "/STATUS", "/metrics/x", "/policy2"}) {
    const HandlerResult r = Handle(Make("GET", target));
    EXPECT_EQ(r.response.status, 404) << target;
    EXPECT_FALSE(r.action.has_value()) << target;
    EXPECT_EQ(r.response.content_type, "application/json");
  }
}

TEST(Handler, TargetThatIsNotAnAbsolutePathIs400) {
  for (const char* target : {"", "status", "http://127.0.0.1/status", "*"}) {
    const HandlerResult r = Handle(Make("GET", target));
    EXPECT_EQ(r.response.status, 400) << target;
    EXPECT_FALSE(r.action.has_value());
  }
}

TEST(Handler, WrongMethodIs405WithAllow) {
  const struct {
    const char* method;
    const char* target;
    const char* allow;
  } cases[] = {{"POST", "/status", "GET"}, {"PUT", "/metrics", "GET"},
               {"HEAD", "/status", "GET"}, {"GET", "/policy", "POST"},
               {"GET", "/pause", "POST"},  {"DELETE", "/resume", "POST"},
               {"GET", "/stop", "POST"},   {"post", "/stop", "POST"}};
  for (const auto& c : cases) {
    const HandlerResult r = Handle(Make(c.method, c.target, R"({"policy":"learned"})"));
    EXPECT_EQ(r.response.status, 405) << c.method << ' ' << c.target;
    EXPECT_EQ(r.response.allow, c.allow);
    EXPECT_FALSE(r.action.has_value());
  }
}

TEST(Handler, MutatingRequestWithoutTokenIs401AndWrongTokenIs403) {
  for (const char* target : {"/policy", "/pause", "/resume", "/stop"}) {
    const std::string body = R"({"policy": "optimal"})";
    const HandlerResult missing = Handle(Make("POST", target, body), kToken);
    EXPECT_EQ(missing.response.status, 401) << target;
    EXPECT_FALSE(missing.action.has_value());
    for (const char* wrong : {"Bearer nope", "Bearer s3cret-toke", "Bearer s3cret-tokenX",
                              "s3cret-token", "Basic s3cret-token", "Bearer "}) {
      const HandlerResult r = Handle(Make("POST", target, body, wrong), kToken);
      EXPECT_EQ(r.response.status, 403) << target << " with " << wrong;
      EXPECT_FALSE(r.action.has_value());
    }
    const HandlerResult right =
        Handle(Make("POST", target, body, std::string("Bearer ") + kToken), kToken);
    EXPECT_EQ(right.response.status, 200) << target;
    EXPECT_TRUE(right.action.has_value());
  }
}

TEST(Handler, ReadsNeedNoToken) {
  for (const char* target : {"/status", "/metrics"}) {
    EXPECT_EQ(Handle(Make("GET", target), kToken).response.status, 200) << target;
  }
}

TEST(Handler, PolicyBodyThatIsNotJsonIs400) {
  for (const char* body :
       {"", "{", "policy=fixed", R"({"policy": "fixed", "mu": })", R"({"policy": 'fixed'})",
        R"({"policy": "fixed", "mu": 1e400})", "{\"policy\": \"fixed\"} trailing"}) {
    const HandlerResult r = Handle(Make("POST", "/policy", body));
    EXPECT_EQ(r.response.status, 400) << body;
    EXPECT_FALSE(r.action.has_value());
  }
}

TEST(Handler, NumberOutOfRangeIsNamedAsSuch) {
  // Not "expected a JSON object": the body is one, with a number beyond double.
  const HandlerResult r = Handle(Make("POST", "/policy", R"({"policy": "fixed", "mu": 1e309})"));
  EXPECT_EQ(r.response.status, 400);
  EXPECT_EQ(ErrorOf(r),
            "body: expected numbers within the range of a double (one is out of range)");
  EXPECT_FALSE(r.action.has_value());
}

TEST(Handler, PolicyBodyThatIsNotAValidRequestIs422NamingTheField) {
  const struct {
    const char* body;
    const char* field;
  } cases[] = {
      {"[1, 2]", "body"},
      {"\"fixed\"", "body"},
      {"{}", "policy"},
      {R"({"policy": 3})", "policy"},
      {R"({"policy": null})", "policy"},
      {R"({"policy": "network"})", "policy"},
      {R"({"policy": "Fixed", "mu": 0.5})", "policy"},
      {R"({"policy": "fixed"})", "mu"},
      {R"({"policy": "fixed", "mu": 0})", "mu"},
      {R"({"policy": "fixed", "mu": -0.5})", "mu"},
      {R"({"policy": "fixed", "mu": "0.5"})", "mu"},
      {R"({"policy": "fixed", "mu": null})", "mu"},
      {R"({"policy": "learned", "mu": 0.5})", "mu"},
      {R"({"policy": "optimal", "mu": 0.5})", "mu"},
      {R"({"policy": "fixed", "mu": 0.5, "extra": 1})", "extra"},
  };
  for (const auto& c : cases) {
    const HandlerResult r = Handle(Make("POST", "/policy", c.body));
    EXPECT_EQ(r.response.status, 422) << c.body;
    EXPECT_FALSE(r.action.has_value()) << c.body;
    EXPECT_EQ(ErrorOf(r).rfind(c.field, 0), 0u) << c.body << " -> " << ErrorOf(r);
  }
}

TEST(Handler, PolicySwitchReturnsTheAction) {
  const HandlerResult fixed = Handle(Make("POST", "/policy", R"({"policy": "fixed", "mu": 0.8})"));
  ASSERT_EQ(fixed.response.status, 200);
  ASSERT_TRUE(fixed.action.has_value());
  EXPECT_EQ(fixed.action->kind, ActionKind::kSetPolicy);
  EXPECT_EQ(fixed.action->policy, PolicyKind::kFixed);
  EXPECT_NEAR(fixed.action->fixed_mu, 0.8, kTolerance);
  EXPECT_NEAR(json::parse(fixed.response.body).at("mu").get<double>(), 0.8, kTolerance);

  const HandlerResult integer = Handle(Make("POST", "/policy", R"({"mu": 2, "policy": "fixed"})"));
  ASSERT_TRUE(integer.action.has_value());
  EXPECT_NEAR(integer.action->fixed_mu, 2.0, kTolerance);

  for (const auto& [name, kind] :
       {std::pair{"learned", PolicyKind::kLearned}, std::pair{"optimal", PolicyKind::kOptimal},
        std::pair{"learned-raw", PolicyKind::kLearnedRaw}}) {
    const HandlerResult r =
        Handle(Make("POST", "/policy", std::string(R"({"policy": ")") + name + "\"}"));
    ASSERT_EQ(r.response.status, 200) << name;
    ASSERT_TRUE(r.action.has_value());
    EXPECT_EQ(r.action->kind, ActionKind::kSetPolicy);
    EXPECT_EQ(r.action->policy, kind);
    EXPECT_TRUE(std::isnan(r.action->fixed_mu));
    EXPECT_STREQ(ToString(r.action->policy), name);
  }
}

TEST(Handler, LearnedPolicyWithoutANetworkIs409WithTheReason) {
  DaemonState s = SampleState();
  s.learned_unavailable = "no weights named";
  const HandlerResult r =
      HandleRequest(Make("POST", "/policy", R"({"policy": "learned"})"), s, HandlerOptions{});
  EXPECT_EQ(r.response.status, 409);
  EXPECT_FALSE(r.action.has_value());
  EXPECT_NE(ErrorOf(r).find("no weights named"), std::string::npos) << ErrorOf(r);
  const HandlerResult raw =
      HandleRequest(Make("POST", "/policy", R"({"policy": "learned-raw"})"), s, HandlerOptions{});
  EXPECT_EQ(raw.response.status, 409);
  EXPECT_NE(ErrorOf(raw).find("learned-raw"), std::string::npos) << ErrorOf(raw);
  EXPECT_FALSE(json::parse(HandleRequest(Make("GET", "/status"), s, {}).response.body)
                   .at("learned_available")
                   .get<bool>());
  // The other policies stay available.
  EXPECT_EQ(
      HandleRequest(Make("POST", "/policy", R"({"policy": "optimal"})"), s, {}).response.status,
      200);
}

TEST(Handler, FixedGainOutsideTheStatesRangeIs422) {
  DaemonState s = SampleState();
  s.fixed_mu_min = 0.05;
  s.fixed_mu_max = 2.0;
  for (const char* body :
       {R"({"policy": "fixed", "mu": 0.01})", R"({"policy": "fixed", "mu": 2.5})"}) {
    const HandlerResult r = HandleRequest(Make("POST", "/policy", body), s, HandlerOptions{});
    EXPECT_EQ(r.response.status, 422) << body;
    EXPECT_FALSE(r.action.has_value());
    EXPECT_EQ(ErrorOf(r).rfind("mu = ", 0), 0u) << ErrorOf(r);
    // The bounds as written, not in 17 digits.
    EXPECT_NE(ErrorOf(r).find("expected a gain in [0.05, 2]"), std::string::npos) << ErrorOf(r);
  }
  const HandlerResult edge =
      HandleRequest(Make("POST", "/policy", R"({"policy": "fixed", "mu": 2.0})"), s, {});
  EXPECT_EQ(edge.response.status, 200);
  ASSERT_TRUE(edge.action.has_value());
  EXPECT_NEAR(edge.action->fixed_mu, 2.0, kTolerance);
}

TEST(Handler, PauseResumeStopReturnTheirActionsWhateverTheBody) {
  for (const auto& [target, kind] :
       {std::pair{"/pause", ActionKind::kPause}, std::pair{"/resume", ActionKind::kResume},
        std::pair{"/stop", ActionKind::kStop}}) {
    for (const char* body : {"", "{}", "ignored"}) {
      const HandlerResult r = Handle(Make("POST", target, body));
      ASSERT_EQ(r.response.status, 200) << target;
      ASSERT_TRUE(r.action.has_value());
      EXPECT_EQ(r.action->kind, kind);
      EXPECT_EQ(json::parse(r.response.body).at("accepted").get<std::string>(), ToString(kind));
    }
  }
}

TEST(Handler, StatusReportsTheState) {
  const DaemonState s = SampleState();
  const HandlerResult r = Handle(Make("GET", "/status?verbose=1"));
  ASSERT_EQ(r.response.status, 200);
  EXPECT_FALSE(r.action.has_value());
  EXPECT_EQ(r.response.content_type, "application/json");
  const json body = json::parse(r.response.body);
  EXPECT_NEAR(body.at("time_s").get<double>(), s.time_s, kTolerance);
  EXPECT_NEAR(body.at("steps_per_second").get<double>(), s.steps_per_second, kTolerance);
  EXPECT_EQ(body.at("merges").get<std::int64_t>(), s.merges);
  EXPECT_EQ(body.at("policy").get<std::string>(), s.policy);
  EXPECT_EQ(body.at("paused").get<bool>(), s.paused);
  EXPECT_EQ(body.at("last_errors").get<std::vector<std::string>>(), s.last_errors);
  EXPECT_EQ((body.at("vehicles_by_road").get<std::map<std::string, std::int64_t>>()),
            s.vehicles_by_road);
  const json& mu = body.at("mu_by_vehicle");
  ASSERT_EQ(mu.size(), s.mu_by_vehicle.size());
  for (const auto& [vehicle, value] : s.mu_by_vehicle) {
    if (std::isfinite(value)) {
      EXPECT_NEAR(mu.at(vehicle).get<double>(), value, kTolerance) << vehicle;
    } else {
      EXPECT_TRUE(mu.at(vehicle).is_null()) << vehicle;  // JSON has no NaN.
    }
  }
}

TEST(Handler, StatusOfAnEmptyStateIsValidJson) {
  const HandlerResult r = HandleRequest(Make("GET", "/status"), DaemonState{}, {});
  ASSERT_EQ(r.response.status, 200);
  const json body = json::parse(r.response.body);
  EXPECT_TRUE(body.at("mu_by_vehicle").is_object());
  EXPECT_TRUE(body.at("vehicles_by_road").is_object());
  EXPECT_TRUE(body.at("last_errors").is_array());
}

// Every sample line of the exposition, "name{labels}" -> value text.
std::map<std::string, std::string> Samples(const std::string& text,
                                           std::map<std::string, std::string>* types) {
  std::map<std::string, std::string> samples;
  std::istringstream in(text);
  std::string line;
  while (std::getline(in, line)) {
    if (line.rfind("# TYPE ", 0) == 0) {
      std::istringstream words(line.substr(7));
      std::string name, type;
      words >> name >> type;
      (*types)[name] = type;
      continue;
    }
    if (line.empty() || line[0] == '#') continue;
    const auto space = line.rfind(' ');
    samples[line.substr(0, space)] = line.substr(space + 1);
  }
  return samples;
}

TEST(Handler, MetricsAreInPrometheusTextFormat) {
  const DaemonState s = SampleState();
  const HandlerResult r = Handle(Make("GET", "/metrics"));
  ASSERT_EQ(r.response.status, 200);
  EXPECT_EQ(r.response.content_type.rfind("text/plain; version=0.0.4", 0), 0u);
  ASSERT_FALSE(r.response.body.empty());
  EXPECT_EQ(r.response.body.back(), '\n');
  std::map<std::string, std::string> types;
  const auto samples = Samples(r.response.body, &types);
  EXPECT_NEAR(std::stod(samples.at("mergemu_simulation_time_seconds")), s.time_s, kTolerance);
  EXPECT_NEAR(std::stod(samples.at("mergemu_steps_per_second")), s.steps_per_second, kTolerance);
  EXPECT_EQ(samples.at("mergemu_merges_total"), std::to_string(s.merges));
  EXPECT_EQ(types.at("mergemu_merges_total"), "counter");
  for (const auto& [road, n] : s.vehicles_by_road)
    EXPECT_EQ(samples.at("mergemu_vehicles{road=\"" + road + "\"}"), std::to_string(n));
  EXPECT_NEAR(std::stod(samples.at("mergemu_vehicle_mu{vehicle=\"main.1\"}")), 1.75, kTolerance);
  EXPECT_EQ(samples.at("mergemu_vehicle_mu{vehicle=\"ramp.3\"}"), "NaN");
  EXPECT_EQ(samples.at("mergemu_policy_info{policy=\"fixed:0.5\"}"), "1");
  EXPECT_EQ(samples.at("mergemu_paused"), "1");
  EXPECT_EQ(samples.at("mergemu_recent_errors"), std::to_string(s.last_errors.size()));
  // Every sample belongs to a declared family (a histogram's by its suffixes).
  for (const auto& [key, value] : samples) {
    std::string family = key.substr(0, key.find('{'));
    for (const char* suffix : {"_bucket", "_sum", "_count"}) {
      const std::string s(suffix);
      if (family.size() > s.size() && family.ends_with(s) &&
          types.count(family.substr(0, family.size() - s.size())) &&
          types.at(family.substr(0, family.size() - s.size())) == "histogram") {
        family.resize(family.size() - s.size());
      }
    }
    EXPECT_TRUE(types.count(family)) << key;
  }
}

// The step latency as a Prometheus histogram: cumulative buckets in increasing order of le,
// then +Inf with the count, the sum and the count.
TEST(Handler, MetricsExportTheStepLatencyAsAHistogram) {
  DaemonState s;
  s.step_latency.upper_bounds_s = {1e-6, 2e-6, 4e-6};
  s.step_latency.cumulative_counts = {1, 3, 3};
  s.step_latency.count = 5;
  s.step_latency.sum_s = 0.25;
  const HandlerResult r = HandleRequest(Make("GET", "/metrics"), s, {});
  std::map<std::string, std::string> types;
  const auto samples = Samples(r.response.body, &types);
  EXPECT_EQ(types.at("mergemu_step_latency_seconds"), "histogram");
  EXPECT_EQ(samples.at("mergemu_step_latency_seconds_bucket{le=\"1e-06\"}"), "1");
  EXPECT_EQ(samples.at("mergemu_step_latency_seconds_bucket{le=\"2e-06\"}"), "3");
  EXPECT_EQ(samples.at("mergemu_step_latency_seconds_bucket{le=\"4e-06\"}"), "3");
  EXPECT_EQ(samples.at("mergemu_step_latency_seconds_bucket{le=\"+Inf\"}"), "5");
  EXPECT_EQ(samples.at("mergemu_step_latency_seconds_count"), "5");
  EXPECT_NEAR(std::stod(samples.at("mergemu_step_latency_seconds_sum")), 0.25, kTolerance);
  const std::string& body = r.response.body;
  EXPECT_LT(body.find("le=\"1e-06\""), body.find("le=\"2e-06\""));
  EXPECT_LT(body.find("le=\"4e-06\""), body.find("le=\"+Inf\""));
}

// How the merges' gains were decided: a counter and the summed wall time per decision kind.
TEST(Handler, MetricsCountTheGainDecisionsByKind) {
  DaemonState s;
  s.gain_decisions = {{"network", 7}, {"optimiser", 2}};
  s.gain_decision_seconds = {{"network", 0.0015}, {"optimiser", 0.008}};
  const HandlerResult r = HandleRequest(Make("GET", "/metrics"), s, {});
  std::map<std::string, std::string> types;
  const auto samples = Samples(r.response.body, &types);
  EXPECT_EQ(types.at("mergemu_gain_decisions_total"), "counter");
  EXPECT_EQ(types.at("mergemu_gain_decision_seconds_total"), "counter");
  EXPECT_EQ(samples.at("mergemu_gain_decisions_total{decision=\"network\"}"), "7");
  EXPECT_EQ(samples.at("mergemu_gain_decisions_total{decision=\"optimiser\"}"), "2");
  EXPECT_NEAR(std::stod(samples.at("mergemu_gain_decision_seconds_total{decision=\"optimiser\"}")),
              0.008, kTolerance);
  EXPECT_EQ(samples.count("mergemu_gain_decisions_total{decision=\"refined\"}"), 0u);
}

TEST(Handler, MetricsLabelValuesAreEscaped) {
  DaemonState s;
  s.mu_by_vehicle = {{"a\"b\\c\nd", 1.0}};
  s.policy = "x\"y";
  const HandlerResult r = HandleRequest(Make("GET", "/metrics"), s, {});
  EXPECT_NE(r.response.body.find("mergemu_vehicle_mu{vehicle=\"a\\\"b\\\\c\\nd\"} 1\n"),
            std::string::npos);
  EXPECT_NE(r.response.body.find("mergemu_policy_info{policy=\"x\\\"y\"} 1\n"), std::string::npos);
}

TEST(Handler, ErrorResponseIsJson) {
  const Response r = ErrorResponse(413, "too \"big\"");
  EXPECT_EQ(r.status, 413);
  EXPECT_EQ(json::parse(r.body).at("error").get<std::string>(), "too \"big\"");
}

// Found by tests/fuzz/fuzz_request (regressions/request/invalid_utf8_target): a target that is
// not UTF-8 made json::dump() throw out of HandleRequest, and so out of Server::Poll.
TEST(Handler, TargetThatIsNotUtf8IsAnswered404) {
  const HandlerResult r = Handle(Make("GET", "/met\xf2ics"));
  EXPECT_EQ(r.response.status, 404);
  EXPECT_NE(ErrorOf(r).find("/met\xef\xbf\xbdics"), std::string::npos);  // U+FFFD.
}

TEST(Handler, StatusWithAVehicleIdThatIsNotUtf8IsStillJson) {
  DaemonState s = SampleState();
  s.mu_by_vehicle["ramp.\xff"] = 0.25;
  const HandlerResult r = HandleRequest(Make("GET", "/status"), s, HandlerOptions{});
  EXPECT_EQ(r.response.status, 200);
  EXPECT_EQ(json::parse(r.response.body).at("mu_by_vehicle").size(), s.mu_by_vehicle.size());
}

}  // namespace
}  // namespace mergemu::endpoint
