// The gRPC side of auth.h: takes a call's bearer token (metadata
// "authorization") and, under mutual TLS, its client certificate's subject,
// and checks them against the role the RPC needs. Every RPC of the
// calibration and echo services passes here before any work; a denial is
// logged (method, peer, why) and answered UNAUTHENTICATED or
// PERMISSION_DENIED.
//
// Cost on the inline Calibrate path: without tokens and client
// certificates, nothing; with tokens, a metadata lookup and a hash lookup.
#ifndef TCPCAL_SERVER_ADMISSION_H_
#define TCPCAL_SERVER_ADMISSION_H_

#include <grpcpp/grpcpp.h>

#include "server/auth.h"

namespace tcpcal {

class Admission {
 public:
  // Everyone is admitted as admin (no tokens, no client certificates).
  Admission() = default;
  // auth is not owned and must outlive the admission. client_certificates:
  // the server verifies client certificates (mTLS), whose subject names a
  // caller that has no token name.
  Admission(const Authenticator* auth, bool client_certificates)
      : auth_(auth), client_certificates_(client_certificates) {}

  grpc::Status Admit(grpc::CallbackServerContext* context, Rpc rpc,
                     Caller* caller) const;

  // PERMISSION_DENIED (logged as a denial) unless caller has role needed
  // for what, a step inside an admitted call (a save, a drift limit).
  static grpc::Status Allow(grpc::CallbackServerContext* context,
                            const Caller& caller, Role needed,
                            absl::string_view what);

 private:
  const Authenticator* auth_ = nullptr;
  bool client_certificates_ = false;
};

}  // namespace tcpcal

#endif  // TCPCAL_SERVER_ADMISSION_H_
