// What a SUMO scenario's files say, read without running SUMO (no SUMO header): the files a
// .sumocfg names and the vehicle types of its route files, for `mergemu check-scenario`
// (docs/scenarios.md). XML through Boost.PropertyTree; relative paths are taken from the
// directory of the file that names them, as SUMO does.
#pragma once

#include <string>
#include <vector>

namespace mergemu::sumo {

struct SumocfgFiles {
  std::string net_file;                  // input/net-file
  std::vector<std::string> route_files;  // input/route-files, comma separated in SUMO
  std::vector<std::string> additional_files;
};

struct VehicleTypeInfo {
  std::string id;
  double length_m{5.0};      // SUMO's default for a passenger car when the attribute is absent.
  bool length_given{false};  // False: the default above.
  std::string file;          // The route file it is declared in.
};

// False (and *message naming the file and what is wrong) when the file cannot be read or is not
// a SUMO configuration.
[[nodiscard]] bool ReadSumocfg(const std::string& sumocfg, SumocfgFiles* out, std::string* message);

// Every <vType> of the file, also those inside a <vTypeDistribution>; false (and *message) when
// it cannot be read or a length is not a number.
[[nodiscard]] bool ReadVehicleTypes(const std::string& route_file,
                                    std::vector<VehicleTypeInfo>* out, std::string* message);

}  // namespace mergemu::sumo
