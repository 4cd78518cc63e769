// The recorded-zones file (`run --record-zones`, `dataset --from`): strict reading with the file,
// line and key named, and the round trip of what a run writes.
#include "mergemu/config/zones_io.hpp"

#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "mergemu/config/json_archive.hpp"
#include "mergemu/config/json_reader.hpp"

namespace mergemu::config {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

class ZonesIoTest : public ::testing::Test {
 protected:
  void SetUp() override {
    file_ = fs::temp_directory_path() /
            ("mergemu-zones-" +
             std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()) + "-" +
             std::to_string(::getpid()) + ".jsonl");
  }
  void TearDown() override { fs::remove(file_); }

  static json Header() {
    return {{"mergemu_zones", 1}, {"scenario", "bronx_river_parkway"},
            {"seed", 4},          {"policy", "fixed:0.5"},
            {"complete", true},   {"controller", ToJson(model::ControllerParams{})}};
  }
  static json Zone() {
    return {{"scenario", "bronx_river_parkway"},
            {"seed", 4},
            {"time_s", 120.5},
            {"merged_vehicle", "ramp.3"},
            {"vehicles", {"main.7", "ramp.3", "main.8"}},
            {"position_m", {40.0, 12.0, -30.0}},
            {"speed_mps", {30.0, 26.5, 29.0}},
            {"policy", "fixed:0.5"},
            {"mu", 0.5}};
  }
  void Write(const std::vector<json>& lines) const {
    std::ofstream out(file_);
    for (const json& j : lines) out << j.dump() << "\n";
  }
  // The ConfigError's full message when reading fails; empty when it does not.
  std::string ReadError() const {
    try {
      (void)ReadZones(file_.string(), {});
    } catch (const ConfigError& e) {
      return e.what();
    }
    return {};
  }
  fs::path file_;
};

TEST_F(ZonesIoTest, AFileWithoutAHeaderIsRefused) {
  Write({});
  EXPECT_NE(ReadError().find("mergemu run --record-zones"), std::string::npos) << ReadError();
}

TEST_F(ZonesIoTest, AMalformedLineIsNamedByFileAndLine) {
  {
    std::ofstream out(file_);
    out << Header().dump() << "\n" << Zone().dump() << "\n{\"scenario\": \n";
  }
  const std::string error = ReadError();
  EXPECT_NE(error.find(file_.string() + ":3"), std::string::npos) << error;
  EXPECT_NE(error.find("valid JSON"), std::string::npos) << error;
}

TEST_F(ZonesIoTest, AMissingOrMistypedKeyIsNamed) {
  json zone = Zone();
  zone.erase("time_s");
  Write({Header(), zone});
  EXPECT_NE(ReadError().find(":2.time_s"), std::string::npos) << ReadError();
  zone = Zone();
  zone["speed_mps"] = {30.0, 26.5};  // One speed short.
  Write({Header(), zone});
  EXPECT_NE(ReadError().find(":2.speed_mps"), std::string::npos) << ReadError();
  zone = Zone();
  zone["extra"] = 1;
  Write({Header(), zone});
  EXPECT_NE(ReadError().find("extra"), std::string::npos) << ReadError();
}

TEST_F(ZonesIoTest, AZoneOutsideTheStateSpaceIsRefusedByLineAndElement) {
  json zone = Zone();
  zone["position_m"] = {40.0, 12.0, 8.0};  // 4 m behind its leader: below L = 5 m.
  Write({Header(), Zone(), zone});
  std::string error = ReadError();
  EXPECT_NE(error.find(":3 position_m[2]"), std::string::npos) << error;
  EXPECT_NE(error.find("state space"), std::string::npos) << error;
  zone = Zone();
  zone["speed_mps"] = {30.0, 36.0, 29.0};  // Above v_max = 35 m/s.
  Write({Header(), zone});
  error = ReadError();
  EXPECT_NE(error.find(":2 speed_mps[1]"), std::string::npos) << error;
}

TEST_F(ZonesIoTest, ZonesRecordedForAnotherParameterSetAreRefusedByField) {
  json header = Header();
  header["controller"]["min_spacing_m"] = 4.0;
  Write({header, Zone()});
  const std::string error = ReadError();
  EXPECT_NE(error.find(":1.controller.min_spacing_m"), std::string::npos) << error;
  EXPECT_NE(error.find("another parameter set"), std::string::npos) << error;
  header = Header();
  header["mergemu_zones"] = 2;
  Write({header, Zone()});
  EXPECT_NE(ReadError().find("mergemu_zones"), std::string::npos) << ReadError();
}

TEST_F(ZonesIoTest, WhatARunWritesReadsBackZoneForZone) {
  runtime::MergeRecord with_zone;
  with_zone.vehicle = "ramp.1";
  with_zone.policy = "optimal";
  with_zone.assigned_vehicles = {"main.1", "ramp.1"};
  with_zone.zone_vehicles = with_zone.assigned_vehicles;
  with_zone.assigned_mu = {0.05, 0.05};
  with_zone.zone_position_m = {25.0, -3.5};
  with_zone.zone_speed_mps = {30.5, 27.25};
  with_zone.gain_time_s = 61.3;
  runtime::MergeRecord without_zone;  // No gain was assigned: no zone line.
  without_zone.vehicle = "ramp.2";
  const ZonesHeader header{"bronx_river_parkway", 9, "optimal", false, {}};
  {
    std::ofstream out(file_);
    WriteZones(out, header, {with_zone, without_zone});
  }
  const ZonesFile read = ReadZones(file_.string(), {});
  EXPECT_EQ(read.header.scenario, "bronx_river_parkway");
  EXPECT_EQ(read.header.seed, 9u);
  EXPECT_FALSE(read.header.complete);
  ASSERT_EQ(read.zones.size(), 1u);
  const RecordedZone& z = read.zones[0];
  EXPECT_EQ(z.merged_vehicle, "ramp.1");
  EXPECT_EQ(z.vehicles, with_zone.zone_vehicles);
  EXPECT_DOUBLE_EQ(z.time_s, 61.3);
  EXPECT_DOUBLE_EQ(z.mu, 0.05);
  ASSERT_EQ(z.state.position_m.size(), 2);
  EXPECT_DOUBLE_EQ(z.state.position_m(1), -3.5);
  EXPECT_DOUBLE_EQ(z.state.speed_mps(0), 30.5);
}

}  // namespace
}  // namespace mergemu::config
