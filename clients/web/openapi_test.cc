#include "clients/web/openapi.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <string>

namespace rivet::web {
namespace {

using nlohmann::json;

const json& Schemas() {
  static const json document = json::parse(OpenApiDocument(JsonApi::Endpoints()));
  return document.at("components").at("schemas");
}

// The descriptions are the protos' comments (proto/rivet/v1/measurement.proto), one line each.
TEST(OpenApiDocument, DescribesFieldsAndMessagesWithTheProtosComments) {
  const json& point = Schemas().at("rivet.v1.MeasuredPoint");
  EXPECT_EQ(point.at("description"), "One measured grid crossing.");
  EXPECT_EQ(point.at("properties").at("heightUm").at("description"),
            "Height relative to the skin reference, um.");
  EXPECT_EQ(point.at("properties").at("theoreticalU").at("description"),
            "The crossing's skin-extended theoretical node, px (the arrow of the overlay starts here).");
  // A comment over several lines becomes one.
  const json& result = Schemas().at("rivet.v1.ProjectorResult").at("properties");
  EXPECT_EQ(result.at("latticeFitted").at("description"),
            "True when this frame's own lattice was fitted on this grid's skin crossings; false leaves "
            "pattern_offset_across_px at 0 (not measured).");
}

// A field of its own comment only: `v` follows `u` under one comment, and gets none.
TEST(OpenApiDocument, GivesAFieldWithoutItsOwnCommentNoDescription) {
  const json& point = Schemas().at("rivet.v1.MeasuredPoint").at("properties");
  EXPECT_EQ(point.at("u").at("description"), "Measured crossing position, px.");
  EXPECT_FALSE(point.at("v").contains("description"));
}

// A message-typed field keeps its $ref, its description beside it through allOf (OpenAPI 3.0
// ignores what stands beside a $ref).
TEST(OpenApiDocument, DescribesAMessageFieldBesideItsReference) {
  bool found = false;
  for (const auto& [name, schema] : Schemas().items()) {
    if (!schema.contains("properties")) continue;
    for (const auto& [field, property] : schema.at("properties").items()) {
      if (property.contains("$ref")) {
        EXPECT_FALSE(property.contains("description")) << name << "." << field;
      }
      if (property.contains("allOf")) {
        found = true;
        EXPECT_TRUE(property.at("allOf").at(0).contains("$ref")) << name << "." << field;
        EXPECT_FALSE(property.at("description").get<std::string>().empty()) << name << "." << field;
      }
    }
  }
  EXPECT_TRUE(found);
}

}  // namespace
}  // namespace rivet::web
