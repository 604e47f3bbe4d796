#include "clients/web/openapi.h"

#include <google/protobuf/descriptor.h>
#include <google/protobuf/descriptor.pb.h>
#include <nlohmann/json.hpp>

#include <cctype>
#include <set>
#include <string_view>

#include "api_descriptor_set.h"

namespace rivet::web {
namespace {

using google::protobuf::Descriptor;
using google::protobuf::FieldDescriptor;
using google::protobuf::SourceLocation;
using nlohmann::json;

// One line of a comment's text: its lines joined by spaces, the blanks at the ends trimmed.
std::string OneLine(const std::string& text) {
  std::string line;
  bool space = false;
  for (const char c : text) {
    if (std::isspace(static_cast<unsigned char>(c))) {
      space = !line.empty();
      continue;
    }
    if (space) line += ' ';
    space = false;
    line += c;
  }
  return line;
}

// The protos' own comments, from the descriptor set the build makes with protoc's
// --include_source_info (proto/CMakeLists.txt): the descriptors compiled into the program carry
// none. A field gets its own comment only: where the protos comment a group of fields once
// ("Measured crossing position, px." above `u` and `v`), nothing in the syntax says how far the
// group goes, so the others get none rather than a guess.
class ProtoComments {
 public:
  ProtoComments() {
    google::protobuf::FileDescriptorSet set;
    if (!set.ParseFromArray(kApiDescriptorSet, static_cast<int>(kApiDescriptorSetBytes))) return;
    for (const google::protobuf::FileDescriptorProto& file : set.file()) pool_.BuildFile(file);
  }

  std::string Of(const Descriptor& message) const {
    return CommentOf(pool_.FindMessageTypeByName(message.full_name()));
  }
  std::string Of(const FieldDescriptor& field) const {
    return CommentOf(pool_.FindFieldByName(field.full_name()));
  }

 private:
  // The comment above and after `described` (a message or a field of this pool), or "".
  template <typename Described>
  static std::string CommentOf(const Described* described) {
    SourceLocation location;
    if (described == nullptr || !described->GetSourceLocation(&location)) return {};
    return OneLine(location.leading_comments + " " + location.trailing_comments);
  }

  google::protobuf::DescriptorPool pool_;
};

const ProtoComments& Comments() {
  static const ProtoComments comments;
  return comments;
}

std::string Ref(const Descriptor& message) { return "#/components/schemas/" + message.full_name(); }

// The schemas of the API's messages, each once, by full name.
class Schemas {
 public:
  // The schema of a field of `message`'s type: a $ref, or the JSON mapping's own form for the
  // well-known types.
  json Of(const Descriptor& message) {
    const std::string& name = message.full_name();
    if (name == "google.protobuf.Timestamp") return {{"type", "string"}, {"format", "date-time"}};
    if (name == "google.protobuf.Duration")
      return {{"type", "string"}, {"description", "seconds, e.g. 1.5s"}};
    if (name == "google.protobuf.Struct") return {{"type", "object"}};
    if (added_.insert(name).second) schemas_[name] = Object(message);
    return {{"$ref", Ref(message)}};
  }
  const json& all() const { return schemas_; }

 private:
  json Object(const Descriptor& message) {
    json properties = json::object();
    for (int i = 0; i < message.field_count(); ++i) {
      const FieldDescriptor& field = *message.field(i);
      properties[field.json_name()] = Described(Field(field), Comments().Of(field));
    }
    json object = {{"type", "object"}, {"properties", properties}};
    if (const std::string text = Comments().Of(message); !text.empty()) object["description"] = text;
    return object;
  }

  // `schema` with `description`: beside a $ref (which OpenAPI 3.0 lets stand alone) through allOf.
  static json Described(json schema, const std::string& description) {
    if (description.empty()) return schema;
    if (schema.contains("$ref")) return {{"allOf", json::array({schema})}, {"description", description}};
    schema["description"] = schema.contains("description")
                                ? description + " (" + schema["description"].get<std::string>() + ")"
                                : description;
    return schema;
  }

  json Field(const FieldDescriptor& field) {
    if (field.is_map()) {
      return {{"type", "object"}, {"additionalProperties", Single(*field.message_type()->map_value())}};
    }
    if (field.is_repeated()) return {{"type", "array"}, {"items", Single(field)}};
    return Single(field);
  }

  json Single(const FieldDescriptor& field) {
    switch (field.cpp_type()) {
      case FieldDescriptor::CPPTYPE_INT32:
      case FieldDescriptor::CPPTYPE_UINT32: return {{"type", "integer"}, {"format", "int32"}};
      case FieldDescriptor::CPPTYPE_INT64:
      case FieldDescriptor::CPPTYPE_UINT64: return {{"type", "string"}, {"format", "int64"}};
      case FieldDescriptor::CPPTYPE_DOUBLE:
      case FieldDescriptor::CPPTYPE_FLOAT: return {{"type", "number"}};
      case FieldDescriptor::CPPTYPE_BOOL: return {{"type", "boolean"}};
      case FieldDescriptor::CPPTYPE_ENUM: {
        json values = json::array();
        for (int i = 0; i < field.enum_type()->value_count(); ++i)
          values.push_back(field.enum_type()->value(i)->name());
        return {{"type", "string"}, {"enum", values}};
      }
      case FieldDescriptor::CPPTYPE_STRING:
        if (field.type() == FieldDescriptor::TYPE_BYTES) return {{"type", "string"}, {"format", "byte"}};
        return {{"type", "string"}};
      case FieldDescriptor::CPPTYPE_MESSAGE: return Of(*field.message_type());
    }
    return json::object();
  }

  std::set<std::string> added_;
  json schemas_ = json::object();
};

json ParameterSchema(ParameterType type) {
  switch (type) {
    case ParameterType::kNumber: return {{"type", "number"}};
    case ParameterType::kInteger: return {{"type", "integer"}};
    case ParameterType::kFlag: return {{"type", "boolean"}};
    case ParameterType::kTime:
      return {{"type", "string"},
              {"description", "RFC 3339 UTC time, or a date (an upper bound: its last second)"}};
    case ParameterType::kText: break;
  }
  return {{"type", "string"}};
}

json Parameters(const Endpoint& endpoint) {
  json parameters = json::array();
  if (endpoint.path.find("{id}") != std::string::npos) {
    parameters.push_back({{"name", "id"},
                          {"in", "path"},
                          {"required", true},
                          {"schema", {{"type", "string"}}},
                          {"description", "the result id (resultId)"}});
  }
  for (const Parameter& parameter : endpoint.parameters) {
    parameters.push_back({{"name", parameter.name},
                          {"in", "query"},
                          {"required", parameter.required},
                          {"schema", ParameterSchema(parameter.type)}});
  }
  return parameters;
}

json Operation(const Endpoint& endpoint, Schemas& schemas) {
  const json schema =
      endpoint.response != nullptr ? schemas.Of(*endpoint.response) : json::parse(endpoint.schema);
  json operation = {
      {"summary", endpoint.summary},
      {"parameters", Parameters(endpoint)},
      {"responses",
       {{std::to_string(endpoint.status),
         {{"description", "success"}, {"content", {{endpoint.content_type, {{"schema", schema}}}}}}},
        {"default",
         {{"description", "an error: the HTTP status of rivetd's gRPC code, and its message"},
          {"content", {{"application/json", {{"schema", {{"$ref", "#/components/schemas/Error"}}}}}}}}}}}};
  if (endpoint.png_body) {
    const json png = {{"schema", {{"type", "string"}, {"format", "binary"}}}};
    operation["requestBody"] = {{"required", true}, {"content", {{"image/png", png}}}};
  }
  return operation;
}

constexpr const char* kErrorSchema =
    R"({"type": "object", "properties": {"error": {"type": "object", "properties": {)"
    R"("code": {"type": "integer", "description": "the HTTP status"},)"
    R"("status": {"type": "string", "description": "the gRPC code's name, e.g. PERMISSION_DENIED"},)"
    R"("message": {"type": "string", "description": "what is wrong and what to do"}}}}})";

}  // namespace

std::string OpenApiDocument(const std::vector<Endpoint>& endpoints) {
  Schemas schemas;
  json paths = json::object();
  for (const Endpoint& endpoint : endpoints) {
    std::string method = endpoint.method;
    for (char& c : method) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    paths[endpoint.path][method] = Operation(endpoint, schemas);
  }
  json components = {{"schemas", schemas.all()}};
  components["schemas"]["Error"] = json::parse(kErrorSchema);
  const json document = {
      {"openapi", "3.0.3"},
      {"info",
       {{"title", "rivetweb: rivetd's reads and Measure as JSON over HTTP"},
        {"version", "v1"},
        {"description",
         "Protobuf's JSON mapping of the rivet.v1 messages (proto/rivet/v1/). Identity: the browser "
         "certificate, its role from rivetd's --policy (README.md, rivetweb)."}}},
      {"paths", paths},
      {"components", components}};
  return document.dump(1);
}

Reply JsonApi::OpenApi(const Query& /*query*/, const std::string& /*id*/) {
  static const std::string kDocument = OpenApiDocument(Endpoints());
  return Reply{200, "application/json", kDocument, {}};
}

}  // namespace rivet::web
