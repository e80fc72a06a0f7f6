#pragma once
/// JSON forms of the calibration, the filter parameters and the metrics report.
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "ukfpano/filter/calibration.hpp"
#include "ukfpano/filter/estimator.hpp"
#include "ukfpano/filter/evaluation.hpp"

namespace ukfpano::io {

nlohmann::json toJson(const Calibration& c);
nlohmann::json toJson(const FilterParams& p);
nlohmann::json toJson(const Metrics& m);
nlohmann::json toJson(const std::vector<FaultInterval>& faults);

/// Throws InputError naming `origin` (a path or "embedded default") on a missing key, a wrong
/// type or a non-finite number.
Calibration calibrationFromJson(const nlohmann::json& j, const std::string& origin);
FilterParams filterParamsFromJson(const nlohmann::json& j, const std::string& origin);

/// Reads and parses a JSON file (InputError on any problem).
nlohmann::json readJsonFile(const std::filesystem::path& path);

}  // namespace ukfpano::io
