#include "server/request_scan.h"

#include <grpcpp/support/proto_buffer_reader.h>

#include <algorithm>

#include "google/protobuf/io/coded_stream.h"
#include "google/protobuf/wire_format_lite.h"

namespace tcpcal {
namespace {

using google::protobuf::io::CodedInputStream;
using WireFormat = google::protobuf::internal::WireFormatLite;

// Field numbers of the messages scanned (service.proto, calibration.proto).
constexpr int kChunkRequests = 1;   // BatchRequestChunk.requests
constexpr int kRequestProblem = 1;  // CalibrateRequest.problem
constexpr int kProblemPoses = 3;    // Problem.poses

// Memory of a parsed pose with its answer (a PoseResidual), and of a parsed
// request with its answer, beyond their wire bytes: measured on the arena
// and the heap with protobuf 3.21 (an empty Pose takes about 100 bytes, its
// residual about as much) and rounded up.
constexpr int64_t kPoseBytes = 256;
constexpr int64_t kRequestBytes = 2048;

// Skips one field whose tag was read; false on malformed input.
bool Skip(CodedInputStream* in, uint32_t tag) {
  return WireFormat::SkipField(in, tag);
}

// Reads a length-delimited field's length and pushes it as a limit.
bool Enter(CodedInputStream* in, CodedInputStream::Limit* limit) {
  uint32_t length = 0;
  if (!in->ReadVarint32(&length)) return false;
  if (length > static_cast<uint32_t>(std::max(0, in->BytesUntilLimit()))) {
    return false;
  }
  *limit = in->PushLimit(static_cast<int>(length));
  return true;
}

// Counts the poses of one Problem's bytes (the limit pushed).
bool ScanProblem(CodedInputStream* in, int64_t* poses) {
  while (true) {
    const uint32_t tag = in->ReadTag();
    if (tag == 0) return in->BytesUntilLimit() == 0;
    if (WireFormat::GetTagFieldNumber(tag) == kProblemPoses &&
        WireFormat::GetTagWireType(tag) ==
            WireFormat::WIRETYPE_LENGTH_DELIMITED) {
      ++*poses;
    }
    if (!Skip(in, tag)) return false;
  }
}

// One CalibrateRequest's bytes (the limit pushed): its poses.
bool ScanRequest(CodedInputStream* in, int64_t* poses) {
  while (true) {
    const uint32_t tag = in->ReadTag();
    if (tag == 0) return in->BytesUntilLimit() == 0;
    if (WireFormat::GetTagFieldNumber(tag) == kRequestProblem &&
        WireFormat::GetTagWireType(tag) ==
            WireFormat::WIRETYPE_LENGTH_DELIMITED) {
      CodedInputStream::Limit limit;
      if (!Enter(in, &limit)) return false;
      if (!ScanProblem(in, poses)) return false;
      in->PopLimit(limit);
      continue;
    }
    if (!Skip(in, tag)) return false;
  }
}

template <typename Body>
RequestCounts Scan(const grpc::ByteBuffer& bytes, Body body) {
  RequestCounts counts;
  counts.wire_bytes = static_cast<int64_t>(bytes.Length());
  grpc::ByteBuffer copy = bytes;  // shares the slices
  grpc::ProtoBufferReader reader(&copy);
  CodedInputStream in(&reader);
  in.SetTotalBytesLimit(
      static_cast<int>(std::min<int64_t>(counts.wire_bytes, INT32_MAX)));
  in.SetRecursionLimit(8);
  CodedInputStream::Limit whole = in.PushLimit(
      static_cast<int>(std::min<int64_t>(counts.wire_bytes, INT32_MAX)));
  counts.well_formed = body(&in, &counts);
  in.PopLimit(whole);
  return counts;
}

}  // namespace

int64_t RequestCounts::EstimatedBytes() const {
  return 2 * wire_bytes + poses * kPoseBytes + requests * kRequestBytes;
}

RequestCounts ScanCalibrateRequest(const grpc::ByteBuffer& bytes) {
  return Scan(bytes, [](CodedInputStream* in, RequestCounts* counts) {
    counts->requests = 1;
    const bool ok = ScanRequest(in, &counts->poses);
    counts->max_problem_poses = counts->poses;
    return ok;
  });
}

RequestCounts ScanBatchRequestChunk(const grpc::ByteBuffer& bytes) {
  return Scan(bytes, [](CodedInputStream* in, RequestCounts* counts) {
    while (true) {
      const uint32_t tag = in->ReadTag();
      if (tag == 0) return in->BytesUntilLimit() == 0;
      if (WireFormat::GetTagFieldNumber(tag) == kChunkRequests &&
          WireFormat::GetTagWireType(tag) ==
              WireFormat::WIRETYPE_LENGTH_DELIMITED) {
        CodedInputStream::Limit limit;
        if (!Enter(in, &limit)) return false;
        int64_t poses = 0;
        const bool ok = ScanRequest(in, &poses);
        in->PopLimit(limit);
        ++counts->requests;
        counts->poses += poses;
        counts->max_problem_poses = std::max(counts->max_problem_poses, poses);
        if (!ok) return false;
        continue;
      }
      if (!Skip(in, tag)) return false;
    }
  });
}

}  // namespace tcpcal
