#pragma once
// Strict reading of JSON objects into structs with defaults: a missing key keeps the default,
// a key of the wrong type or an unknown key is an InvalidInputError naming its full path
// ("scene.rivet.height_um"), so that a typo in a file can never fall back to a default silently.
#include <nlohmann/json.hpp>

#include <cstdint>
#include <fstream>
#include <limits>
#include <set>
#include <string>

#include "core/util/error.h"

namespace rivet::core {

class JsonObjectReader {
 public:
  JsonObjectReader(const nlohmann::json& json, std::string path) : json_(json), path_(std::move(path)) {
    if (!json_.is_object()) {
      throw InvalidInputError(path_ + " must be a JSON object");
    }
  }

  bool Has(const char* key) const { return json_.contains(key); }

  template <typename T>
  void Read(const char* key, T& value) {
    seen_.insert(key);
    const auto it = json_.find(key);
    if (it == json_.end()) {
      return;
    }
    try {
      if constexpr (std::is_same_v<T, bool>) {
        if (!it->is_boolean()) throw InvalidInputError("");
      } else if constexpr (std::is_arithmetic_v<T>) {
        if (!it->is_number()) throw InvalidInputError("");
        if constexpr (std::is_integral_v<T>) {
          if (!it->is_number_integer() && !it->is_number_unsigned()) throw InvalidInputError("");
          // An integer that does not fit T must not wrap around silently.
          if (it->is_number_unsigned()) {
            if (it->template get<std::uint64_t>() > static_cast<std::uint64_t>(std::numeric_limits<T>::max()))
              throw InvalidInputError("");
          } else {
            const auto v = it->template get<std::int64_t>();
            if constexpr (std::is_unsigned_v<T>) {
              if (v < 0) throw InvalidInputError("");
            } else if (v < static_cast<std::int64_t>(std::numeric_limits<T>::min()) ||
                       v > static_cast<std::int64_t>(std::numeric_limits<T>::max())) {
              throw InvalidInputError("");
            }
          }
        }
      } else if constexpr (std::is_same_v<T, std::string>) {
        if (!it->is_string()) throw InvalidInputError("");
      }
      value = it->template get<T>();
    } catch (const std::exception&) {
      throw InvalidInputError(path_ + "." + key + " has the wrong type or is out of range (" +
                              it->type_name() + ", value " + it->dump() + ")");
    }
  }

  // A nested object; an empty object when the key is missing.
  JsonObjectReader Child(const char* key) {
    seen_.insert(key);
    const auto it = json_.find(key);
    static const nlohmann::json kEmpty = nlohmann::json::object();
    return JsonObjectReader(it == json_.end() ? kEmpty : *it, path_ + "." + key);
  }

  // Marks a key as known without reading it (the caller reads it another way).
  void Skip(const char* key) { seen_.insert(key); }

  // Throws for keys that were never asked for.
  void Finish() const {
    for (const auto& [key, value] : json_.items()) {
      if (!seen_.contains(key)) {
        throw InvalidInputError(path_ + " has an unknown key '" + key + "'");
      }
    }
  }

  const std::string& path() const { return path_; }

 private:
  const nlohmann::json& json_;
  std::string path_;
  std::set<std::string> seen_;
};

// A JSON file as nlohmann::json; InvalidInputError "cannot open <what> file '<path>'" or
// "<what> file '<path>' is not valid JSON: ..." otherwise. Every nlohmann refusal counts, not only
// syntax: a number too large for a double ("1e999") is its out_of_range, and must not escape
// as something else than the caller's mistake.
inline nlohmann::json ReadJsonFile(const std::string& path, const std::string& what) {
  std::ifstream in(path);
  if (!in) throw InvalidInputError("cannot open " + what + " file '" + path + "'");
  try {
    return nlohmann::json::parse(in);
  } catch (const nlohmann::json::exception& error) {
    throw InvalidInputError(what + " file '" + path + "' is not valid JSON: " + error.what());
  }
}

}  // namespace rivet::core
