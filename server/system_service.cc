#include "server/system_service.h"

#include <unistd.h>

#include "api/record_conversion.h"
#include "server/status.h"
#include "server/version.h"

namespace rivet::server {

SystemService::SystemService(std::string database_path, const AccessControl& access)
    : database_path_(std::move(database_path)),
      access_(access),
      started_at_(std::chrono::system_clock::now()),
      started_steady_(std::chrono::steady_clock::now()) {}

grpc::Status SystemService::GetServerInfo(grpc::ServerContext* context,
                                          const rivet::v1::GetServerInfoRequest* /*request*/,
                                          rivet::v1::ServerInfo* response) {
  return GuardedCall("GetServerInfo", context, access_, [&](const Caller& caller) {
    response->set_software_version(kSoftwareVersion);
    response->set_api_version("rivet.v1");
    response->set_started_at(api::Rfc3339Utc(
        std::chrono::duration_cast<std::chrono::microseconds>(started_at_.time_since_epoch()).count()));
    response->set_uptime_s(
        std::chrono::duration<double>(std::chrono::steady_clock::now() - started_steady_).count());
    // Where the data lives is for those who administer it.
    if (Includes(caller.role, Role::kAdmin)) response->set_database_path(database_path_);
    response->set_process_id(::getpid());
    response->set_caller_identity(caller.identity);
    response->set_caller_role(RoleName(caller.role));
    response->set_caller_role_grounds(caller.grounds);
    response->set_caller_gateway(caller.gateway);
  });
}

}  // namespace rivet::server
