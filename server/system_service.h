#pragma once
// rivet.v1.SystemService: what a client can learn about the server before sending work.
#include <chrono>
#include <string>

#include "rivet/v1/system.grpc.pb.h"
#include "server/auth/auth.h"

namespace rivet::server {

class SystemService final : public rivet::v1::SystemService::Service {
 public:
  SystemService(std::string database_path, const AccessControl& access);

  grpc::Status GetServerInfo(grpc::ServerContext* context, const rivet::v1::GetServerInfoRequest* request,
                             rivet::v1::ServerInfo* response) override;

 private:
  std::string database_path_;
  const AccessControl& access_;
  std::chrono::system_clock::time_point started_at_;
  std::chrono::steady_clock::time_point started_steady_;
};

}  // namespace rivet::server
