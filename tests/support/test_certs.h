// Certificates for the TLS tests, made with openssl in a folder of the
// test's: a CA, a server certificate for 127.0.0.1 and localhost signed by
// it, a client certificate (CN=cell4, O=plant) signed by it, and a client
// certificate signed by another CA that the server does not trust. They
// are valid for two days; nothing is committed that expires.
#ifndef TCPCAL_TESTS_SUPPORT_TEST_CERTS_H_
#define TCPCAL_TESTS_SUPPORT_TEST_CERTS_H_

#include <filesystem>
#include <string>

namespace tcpcal {
namespace testing {

struct TestCertificates {
  std::string ca;  // PEM paths
  std::string server_cert;
  std::string server_key;
  std::string client_cert;
  std::string client_key;
  std::string stranger_cert;  // signed by a CA the server does not trust
  std::string stranger_key;
  // Why they could not be made (openssl's stderr), empty when they were.
  std::string error;
  bool ok() const { return error.empty(); }
};

// Makes them in dir (which must exist).
TestCertificates MakeTestCertificates(const std::filesystem::path& dir);

// Writes a tokens file (mode 600) of these lines into dir: tokens
// "reader-token-0123456789" (reader, "cell reader"),
// "operator-token-0123456789" (operator, "cell operator"),
// "admin-token-0123456789" (admin, "plant admin"). Returns its path.
std::string WriteTestTokens(const std::filesystem::path& dir);

}  // namespace testing
}  // namespace tcpcal

#endif  // TCPCAL_TESTS_SUPPORT_TEST_CERTS_H_
