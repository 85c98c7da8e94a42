// A cell program's whole job, with tcpcal::Client: calibrate an approach log
// on tcpcal-server and print each tool's TCP.
//
//   calibrate_file 127.0.0.1:50051 approaches.csv
#include <cstdio>

#include "client/client.h"

int main(int argc, char** argv) {
  if (argc != 3) {
    std::fprintf(stderr, "usage: %s HOST:PORT LOG.csv\n", argv[0]);
    return 2;
  }
  tcpcal::ClientOptions options;
  options.address = argv[1];
  tcpcal::Client client(options);
  absl::StatusOr<tcpcal::v1::BatchResponse> results =
      client.CalibrateFile(argv[2]);
  if (!results.ok()) {
    std::fprintf(stderr, "%s\n", results.status().ToString().c_str());
    return 1;
  }
  for (const tcpcal::v1::Result& r : results->results()) {
    if (r.status() == tcpcal::v1::STATUS_OK) {
      std::printf("%s/%s: TCP %.4f %.4f %.4f mm\n", r.robot().c_str(),
                  r.tool().c_str(), r.tcp().x(), r.tcp().y(), r.tcp().z());
    } else {
      std::printf("%s/%s: %s\n", r.robot().c_str(), r.tool().c_str(),
                  r.message().c_str());
    }
  }
  return 0;
}
