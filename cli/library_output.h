// Text renderings of tcpcal-server's libraries: `tcpcal tools` and `tcpcal
// models` (the JSON is ToJson of the records, output.h). Every number in
// fixed point with its unit in the header or beside it; abbreviations are
// spelt out in a legend under each table.
#ifndef TCPCAL_CLI_LIBRARY_OUTPUT_H_
#define TCPCAL_CLI_LIBRARY_OUTPUT_H_

#include <string>
#include <vector>

#include "tcpcal/v1/tool_library.pb.h"

namespace tcpcal::cli {

// "0.412 mm, 17.0 sigma from revision 3": the drift of a save from the
// tool's previous revision, in mm and in standard deviations (sigma) of
// their combined uncertainty along the drift; "" without a previous one.
std::string DriftText(const v1::Drift& drift);

// `tools list` (with_drift false) and `tools history`: one line per record.
std::string ToolTable(const std::vector<v1::ToolRecord>& records,
                      bool with_drift);
// `tools show` and `tools delete`: one record in full.
std::string ToolDetails(const v1::ToolRecord& record);

// `models list` and `models history`; `models show|save|delete`.
std::string ModelTable(const std::vector<v1::RobotModelRecord>& records);
std::string ModelDetails(const v1::RobotModelRecord& record);

}  // namespace tcpcal::cli

#endif  // TCPCAL_CLI_LIBRARY_OUTPUT_H_
