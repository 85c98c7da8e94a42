// What a Calibrate or CalibrateBatch message asks for, read from its wire
// bytes without parsing it: the number of requests and poses, and an
// estimate of the memory the parsed message takes. The handlers refuse a
// message over the limits before they parse it (a request of 10^6 empty
// poses is 2 MB on the wire and hundreds of MB parsed).
#ifndef TCPCAL_SERVER_REQUEST_SCAN_H_
#define TCPCAL_SERVER_REQUEST_SCAN_H_

#include <grpcpp/grpcpp.h>

#include <cstdint>

namespace tcpcal {

struct RequestCounts {
  // CalibrateRequests (1 for a Calibrate message).
  int64_t requests = 0;
  // Poses over all requests, and the most in one problem.
  int64_t poses = 0;
  int64_t max_problem_poses = 0;
  int64_t wire_bytes = 0;
  // False when the bytes are not well-formed protobuf wire format (the
  // parse will refuse them; the counts are then what was read so far).
  bool well_formed = true;

  // An upper estimate of the memory of the parsed message and of its
  // answers, bytes: what the budgets count.
  int64_t EstimatedBytes() const;
};

// A CalibrateRequest's bytes.
RequestCounts ScanCalibrateRequest(const grpc::ByteBuffer& bytes);
// A BatchRequestChunk's bytes.
RequestCounts ScanBatchRequestChunk(const grpc::ByteBuffer& bytes);

}  // namespace tcpcal

#endif  // TCPCAL_SERVER_REQUEST_SCAN_H_
