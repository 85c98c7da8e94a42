// Rendering of batch responses for people (a table) and programs (JSON).
#ifndef TCPCAL_CLI_OUTPUT_H_
#define TCPCAL_CLI_OUTPUT_H_

#include <ostream>
#include <string>

#include "proto/result_util.h"  // StatusName
#include "tcpcal/v1/calibration.pb.h"

namespace tcpcal {

// The protobuf JSON mapping with proto field names and every field printed,
// defaults included, followed by a newline: protobuf's printer's bytes,
// from cli/json.h (which falls back to that printer for what it does not
// print itself).
std::string ToJson(const google::protobuf::Message& message);

// The same bytes as ToJson(response); a large batch's results are printed
// on up to threads threads (0: all cores) and the pieces put together.
std::string BatchToJson(const v1::BatchResponse& response, int threads);

// BatchToJson(response, threads) onto out, without holding it all in one
// more string where it can.
void PrintBatchJson(const v1::BatchResponse& response, int threads,
                    std::ostream& out);

// A readable table: one line per problem, then each problem's message,
// warnings and outliers where there is something to say.
std::string ToTable(const v1::BatchResponse& response);

}  // namespace tcpcal

#endif  // TCPCAL_CLI_OUTPUT_H_
