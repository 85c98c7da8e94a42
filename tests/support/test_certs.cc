#include "tests/support/test_certs.h"

#include <sys/stat.h>

#include <fstream>

#include "tests/support/command.h"

namespace tcpcal {
namespace testing {

namespace fs = std::filesystem;

namespace {

// Runs openssl with args; false (and the error) when it fails.
bool OpenSsl(const std::string& args, std::string* error) {
  const CommandRun run = RunCommand("/usr/bin/openssl", args);
  if (run.code == 0) return true;
  *error = "openssl " + args + ": " + run.err;
  return false;
}

std::string Q(const fs::path& p) { return "'" + p.string() + "'"; }

// A key and a certificate signed by ca (ca.pem, ca.key in dir).
bool Issue(const fs::path& dir, const std::string& name,
           const std::string& subject, const std::string& ca,
           const std::string& extensions, std::string* error) {
  const fs::path ext = dir / (name + ".ext");
  std::ofstream(ext) << extensions << "\n";
  return OpenSsl(
             "req -newkey ec -pkeyopt ec_paramgen_curve:prime256v1 "
             "-nodes -keyout " +
                 Q(dir / (name + ".key")) + " -out " +
                 Q(dir / (name + ".csr")) + " -subj '" + subject + "'",
             error) &&
         OpenSsl("x509 -req -in " + Q(dir / (name + ".csr")) + " -CA " +
                     Q(dir / (ca + ".pem")) + " -CAkey " +
                     Q(dir / (ca + ".key")) + " -CAcreateserial -days 2 -out " +
                     Q(dir / (name + ".pem")) + " -extfile " + Q(ext),
                 error);
}

bool MakeCa(const fs::path& dir, const std::string& name,
            const std::string& subject, std::string* error) {
  return OpenSsl(
      "req -x509 -newkey ec -pkeyopt ec_paramgen_curve:prime256v1 "
      "-nodes -days 2 -keyout " +
          Q(dir / (name + ".key")) + " -out " + Q(dir / (name + ".pem")) +
          " -subj '" + subject +
          "' -addext basicConstraints=critical,CA:TRUE "
          "-addext keyUsage=critical,keyCertSign,cRLSign",
      error);
}

}  // namespace

TestCertificates MakeTestCertificates(const fs::path& dir) {
  TestCertificates c;
  std::string error;
  const bool ok = MakeCa(dir, "ca", "/CN=tcpcal test CA", &error) &&
                  MakeCa(dir, "other_ca", "/CN=some other CA", &error) &&
                  Issue(dir, "server", "/CN=localhost", "ca",
                        "subjectAltName=IP:127.0.0.1,DNS:localhost\n"
                        "extendedKeyUsage=serverAuth",
                        &error) &&
                  Issue(dir, "client", "/O=plant/CN=cell4", "ca",
                        "extendedKeyUsage=clientAuth", &error) &&
                  Issue(dir, "stranger", "/CN=stranger", "other_ca",
                        "extendedKeyUsage=clientAuth", &error);
  if (!ok) {
    c.error = error.empty() ? "openssl failed" : error;
    return c;
  }
  c.ca = (dir / "ca.pem").string();
  c.server_cert = (dir / "server.pem").string();
  c.server_key = (dir / "server.key").string();
  c.client_cert = (dir / "client.pem").string();
  c.client_key = (dir / "client.key").string();
  c.stranger_cert = (dir / "stranger.pem").string();
  c.stranger_key = (dir / "stranger.key").string();
  return c;
}

std::string WriteTestTokens(const fs::path& dir) {
  const fs::path path = dir / "tokens";
  std::ofstream(path) << "# test tokens\n"
                         "reader-token-0123456789 reader cell reader\n"
                         "operator-token-0123456789 operator cell operator\n"
                         "admin-token-0123456789 admin plant admin\n";
  chmod(path.c_str(), 0600);
  return path.string();
}

}  // namespace testing
}  // namespace tcpcal
