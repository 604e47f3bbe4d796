# rivetweb: the web view and JSON over HTTP, a gRPC client of rivetd (README.md). Its pages are
# plain HTML, CSS and JavaScript files compiled into the binary (nothing to install beside it,
# nothing fetched at run time); the style is the part report's (clients/report/report.css).
rivet_embed_files(OUT ${CMAKE_CURRENT_BINARY_DIR}/web_assets.h
  FILES static/index.html=kIndexHtml static/app.js=kAppJs static/web.css=kWebCss
        ${PROJECT_SOURCE_DIR}/clients/report/report.css=kReportCss)

# The API's descriptor set with the protos' comments: the OpenAPI document's descriptions.
rivet_embed_bytes(OUT ${CMAKE_CURRENT_BINARY_DIR}/api_descriptor_set.h FILE ${RIVET_PROTO_DESCRIPTOR_SET}
  NAME kApiDescriptorSet)

rivet_add_library(rivet_web
  SRCS web_config.cc query.cc json_api.cc json_measure.cc endpoints.cc openapi.cc browser_identity.cc
       web_server.cc
       ${CMAKE_CURRENT_BINARY_DIR}/web_assets.h ${CMAKE_CURRENT_BINARY_DIR}/api_descriptor_set.h
  DEPS rivet_client rivet_policy CLI11::CLI11 nlohmann_json::nlohmann_json PkgConfig::HTTPLIB OpenSSL::SSL)
target_include_directories(rivet_web PRIVATE ${CMAKE_CURRENT_BINARY_DIR})
add_dependencies(rivet_web rivet_proto_descriptor_set)  # made in proto/

rivet_add_executable(rivetweb SRCS main.cc DEPS rivet_web)

rivet_add_test(web_query_test SRCS query_test.cc DEPS rivet_web)
rivet_add_test(web_openapi_test SRCS openapi_test.cc DEPS rivet_web)
