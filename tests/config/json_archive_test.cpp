// The one JSON archive of the parameter structs: strict reading (unknown keys, types, finite
// numbers, integral integers, enums by name, Validate under the JSON path), writing every field
// under its name, and the round trip of the whole config.
#include "mergemu/config/json_archive.hpp"

#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "mergemu/config/config.hpp"

namespace mergemu::config {
namespace {

using nlohmann::json;

enum class Colour { kRed, kGreen };
inline constexpr common::EnumName<Colour> kColourNames[] = {{Colour::kRed, "red"},
                                                            {Colour::kGreen, "green"}};
constexpr std::span<const common::EnumName<Colour>> EnumNames(Colour) { return kColourNames; }
const char* ToString(Colour c) { return common::NameOf(c); }

struct Inner {
  int count{3};
  std::optional<double> limit_s;

  template <class Archive>
  void Serialize(Archive* a) {
    a->Visit(MERGEMU_NVP(count));
    a->Visit(MERGEMU_NVP(limit_s));
  }
  [[nodiscard]] std::optional<common::FieldError> Validate() const {
    if (count < 1) return common::Invalid("count", count, "an integer >= 1");
    return std::nullopt;
  }
};

struct Outer {
  double speed_mps{30.0};
  std::uint64_t seed{7};
  Colour colour{Colour::kRed};
  std::vector<std::string> names{"a"};
  std::string label{"x"};
  bool on{false};
  Inner inner;

  template <class Archive>
  void Serialize(Archive* a) {
    a->Visit(MERGEMU_NVP(speed_mps));
    a->Visit(MERGEMU_NVP(seed));
    a->Visit(MERGEMU_NVP(colour));
    a->Visit(MERGEMU_NVP(names));
    a->Visit(MERGEMU_NVP(label));
    a->Visit(MERGEMU_NVP(on));
    a->Visit(MERGEMU_NVP(inner));
  }
};

// The error of reading `j` into an Outer, as "path = value: expected what".
std::string ReadError(const json& j) {
  Outer out;
  try {
    JsonReadArchive::Read(j, "outer", out);
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "(no error)";
}

TEST(JsonReadArchive, ErrorsNameThePathTheValueAndTheExpectation) {
  EXPECT_EQ(ReadError(json::array()), "outer = []: expected a JSON object");
  EXPECT_EQ(ReadError({{"speed", 1}}).rfind("outer.speed = 1: expected no such key here", 0), 0u);
  EXPECT_EQ(ReadError({{"speed_mps", "fast"}}), "outer.speed_mps = \"fast\": expected a number");
  EXPECT_EQ(ReadError({{"seed", -1}}), "outer.seed = -1: expected an integer >= 0");
  EXPECT_EQ(ReadError({{"seed", 1.5}}), "outer.seed = 1.5: expected an integer");
  EXPECT_EQ(ReadError({{"colour", "blue"}}),
            "outer.colour = \"blue\": expected one of \"red\", \"green\"");
  EXPECT_EQ(ReadError({{"colour", 1}}), "outer.colour = 1: expected one of \"red\", \"green\"");
  EXPECT_EQ(ReadError({{"names", {"a", 2}}}), "outer.names[1] = 2: expected a string");
  EXPECT_EQ(ReadError({{"on", 1}}), "outer.on = 1: expected true or false");
  EXPECT_EQ(ReadError({{"inner", 5}}), "outer.inner = 5: expected a JSON object");
  EXPECT_EQ(ReadError({{"inner", {{"count", 2.5}}}}),
            "outer.inner.count = 2.5: expected an integer");
  // Validate() of the nested struct, under its path.
  EXPECT_EQ(ReadError({{"inner", {{"count", 0}}}}),
            "outer.inner.count = 0: expected an integer >= 1");
  EXPECT_EQ(ReadError({{"inner", {{"limit_s", "soon"}}}}),
            "outer.inner.limit_s = \"soon\": expected a number");
}

TEST(JsonReadArchive, KeepsDefaultsForAbsentKeysAndReadsThePresentOnes) {
  Outer out;
  JsonReadArchive::Read(
      {{"speed_mps", 25}, {"colour", "green"}, {"seed", 40.0}, {"inner", {{"limit_s", 2.5}}}}, "",
      out);
  EXPECT_EQ(out.speed_mps, 25.0);
  EXPECT_EQ(out.colour, Colour::kGreen);
  EXPECT_EQ(out.seed, 40u);  // 40.0 is an integer.
  EXPECT_EQ(out.names, std::vector<std::string>{"a"});
  EXPECT_EQ(out.inner.count, 3);
  EXPECT_EQ(out.inner.limit_s, 2.5);
  JsonReadArchive::Read({{"inner", {{"limit_s", nullptr}}}}, "", out);
  EXPECT_FALSE(out.inner.limit_s.has_value());
}

TEST(JsonWriteArchive, WritesEveryFieldUnderItsNameAndReadsBack) {
  Outer out;
  out.colour = Colour::kGreen;
  out.inner.limit_s = 1.25;
  const json j = JsonWriteArchive::Write(out);
  EXPECT_EQ(j, json::parse(R"({"speed_mps": 30.0, "seed": 7, "colour": "green", "names": ["a"],
                               "label": "x", "on": false,
                               "inner": {"count": 3, "limit_s": 1.25}})"));
  Outer back;
  JsonReadArchive::Read(j, "", back);
  EXPECT_EQ(JsonWriteArchive::Write(back), j);
  EXPECT_TRUE(JsonWriteArchive::Write(Inner{}).at("limit_s").is_null());
}

TEST(ConfigJson, KeysAreTheFieldNames) {
  const Config defaults;
  const json j = ToJson(defaults);
  // The gain policy's fields are named as the shipped configs' keys.
  EXPECT_EQ(j.at("coordinator").at("gain"), json::parse(R"({"policy": "learned", "fixed_mu": 0.5,
                            "weights": "net/weights/mu_net.json",
                            "certificate": {"baseline_mu": 0.5, "refine_half_width": 0.15,
                                            "refine_iterations": 6, "refine_bits": 10,
                                            "doubt_spread": 0.2},
                            "comfort_mps2": 0.0})"));
  EXPECT_EQ(j.at("coordinator").at("terminal_speed").at("policy"), "uniform");
  EXPECT_EQ(j.at("sumo").at("binary"), "sumo");
  EXPECT_EQ(j.at("sumo").at("backend"), "libtraci");
  EXPECT_EQ(j.at("horizon").at("cost_rule"), "rk4");
  EXPECT_EQ(j.at("horizon").at("integrator"), "dopri5");
  EXPECT_TRUE(j.at("sumo").at("attach_to").contains("port"));
  EXPECT_EQ(j.at("sumo").at("attach_to").at("handshake_timeout_s"), 10.0);
  EXPECT_EQ(j.at("endpoint").at("evict_after_s"), 0.25);
}

// The error of applying `j` over the defaults, as "path = value: expected what".
std::string ApplyError(const json& j) {
  Config c;
  try {
    ApplyJson(j, c);
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "(no error)";
}

TEST(ConfigJson, TheInfeasibleRuleIsAKeyNamedByItsValues) {
  EXPECT_EQ(ApplyError({{"optimizer", {{"infeasible_rule", "clamp"}}}}),
            "optimizer.infeasible_rule = \"clamp\": expected one of \"least_violation\", "
            "\"cut_loop\"");
  Config c;
  EXPECT_EQ(c.optimizer.infeasible_rule, model::InfeasibleRule::kLeastViolation);
  ApplyJson({{"optimizer", {{"infeasible_rule", "cut_loop"}}}}, c);
  EXPECT_EQ(c.optimizer.infeasible_rule, model::InfeasibleRule::kCutLoop);
  EXPECT_EQ(ToJson(c).at("optimizer").at("infeasible_rule"), "cut_loop");
}

TEST(ConfigJson, TheIntegratorTheBatchedBackendAndTheAttachDeadlinesAreKeys) {
  Config c;
  ApplyJson({{"horizon", {{"integrator", "rk4_fixed"}}},
             {"sumo",
              {{"backend", "traci-batched"},
               {"attach", true},
               {"num_clients", 2},
               {"client_order", 2},
               {"attach_to", {{"handshake_timeout_s", 2.5}}}}},
             {"endpoint", {{"evict_after_s", 0.5}}}},
            c);
  EXPECT_EQ(c.horizon.integrator, model::IntegratorKind::kRk4Fixed);
  EXPECT_EQ(c.sumo.backend, sumo::Backend::kTraciBatched);
  EXPECT_EQ(c.endpoint.params.evict_after_s, 0.5);
  // What sumo::Attach is given: attach_to with the section's backend and clients.
  const sumo::AttachOptions attach = c.sumo.ResolvedAttachOptions();
  EXPECT_EQ(attach.backend, sumo::Backend::kTraciBatched);
  EXPECT_EQ(attach.num_clients, 2);
  EXPECT_EQ(attach.client_order, 2);
  EXPECT_EQ(attach.handshake_timeout_s, 2.5);
  EXPECT_EQ(ApplyError({{"horizon", {{"integrator", "euler"}}}}),
            "horizon.integrator = \"euler\": expected one of \"rk4_fixed\", \"dopri5\"");
  EXPECT_EQ(ApplyError({{"sumo", {{"backend", "tcp"}}}}),
            "sumo.backend = \"tcp\": expected one of \"libtraci\", \"libsumo\", "
            "\"traci-batched\"");
  EXPECT_EQ(ApplyError({{"sumo", {{"attach_to", {{"handshake_timeout_s", 0}}}}}}),
            "sumo.attach_to.handshake_timeout_s = 0: expected a value in (0, 600]");
  // The section's own keys, checked for an attach, are named in the section.
  EXPECT_EQ(ApplyError({{"sumo", {{"attach", true}, {"num_clients", 65}}}}),
            "sumo.num_clients = 65: expected an integer in [1, 64]");
  EXPECT_EQ(ApplyError({{"endpoint", {{"evict_after_s", -1}}}}),
            "endpoint.evict_after_s = -1: expected a finite number >= 0");
}

TEST(ConfigJson, TheWrittenConfigReadsBackToItselfWithTheTokenHidden) {
  Config c;
  c.coordinator.gain.policy = coordinator::GainPolicyKind::kOptimal;
  c.coordinator.terminal_speed.policy = coordinator::TerminalSpeedMode::kFixed;
  c.horizon.cost_rule = model::CostRule::kTrapezoid;
  c.sumo.backend = sumo::Backend::kLibsumo;
  c.sumo.launch.extra_args = {"--lateral-resolution", "0.8"};
  c.scenario.road.main_edges = {"a", "b", "c"};
  c.scenario.road.merge_edge = "b";
  c.endpoint.params.token = "secret";
  const json once = ToJson(c);
  EXPECT_EQ(once.at("endpoint").at("token"), "<hidden>");
  Config back;
  ApplyJson(once, back);
  EXPECT_EQ(back.coordinator.gain.policy, coordinator::GainPolicyKind::kOptimal);
  EXPECT_EQ(back.sumo.launch.extra_args, c.sumo.launch.extra_args);
  EXPECT_EQ(ToJson(back), once);
}

TEST(ConfigJson, SectionChecksAcrossFieldsNameTheField) {
  Config c;
  try {
    ApplyJson({{"sumo", {{"attach", true}, {"backend", "libsumo"}}}}, c);
    FAIL() << "no error";
  } catch (const ConfigError& e) {
    EXPECT_STREQ(e.what(),
                 "sumo.attach = true: expected the libtraci or traci-batched backend (libsumo "
                 "cannot attach)");
  }
  try {
    ApplyJson({{"sumo", {{"extra_args", {"--a", ""}}}}}, c);
    FAIL() << "no error";
  } catch (const ConfigError& e) {
    EXPECT_STREQ(e.what(), "sumo.extra_args[1] = \"\": expected a non-empty argument");
  }
  try {
    ApplyJson({{"scenario", {{"name", ""}}}}, c);
    FAIL() << "no error";
  } catch (const ConfigError& e) {
    EXPECT_STREQ(e.what(), "scenario.name = \"\": expected a scenario name or a sumocfg path");
  }
}

}  // namespace
}  // namespace mergemu::config
