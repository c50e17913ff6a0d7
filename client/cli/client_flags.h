// Flags every radarplace-client command shares (where the servers are, TLS, token,
// deadlines, retries) and the friendly form of the errors an operator will meet.
#pragma once

#include <memory>
#include <string>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "client/radarplace_client.h"
#include "client/scan_preparation.h"
#include "lib/common/arg_parser.h"

namespace radarplace::client::cli {

// Adds --target, --placement, --replicas, --embedding-target, --tls-ca, --token, --token-file,
// --deadline, --retries. Defaults come from RADARPLACE_TARGET / RADARPLACE_TOKEN.
void AddConnectionFlags(ArgParser& parser);
// Adds --prepare (polar | crop | cartesian).
void AddPreparationFlag(ArgParser& parser, const std::string& default_value);

absl::StatusOr<ClientOptions> ClientOptionsFromFlags(const ArgParser& parser);
absl::StatusOr<std::unique_ptr<RadarplaceClient>> ClientFromFlags(const ArgParser& parser);

// The preparer --prepare asks for. crop/cartesian fetch the model's geometry; when the
// target serves no EmbeddingService (UNIMPLEMENTED) crop falls back to polar, saying so.
absl::StatusOr<std::unique_ptr<ScanPreparer>> PreparerFromFlags(const ArgParser& parser,
                                                                const RadarplaceClient& client);

// The status with a hint for what the operator should do ("is the server running at
// ...?", "check --token", "see routes list").
std::string Explain(const absl::Status& status);

// Prints usage or the parse error; returns -1 to continue, else the exit code.
int HandleParse(ArgParser& parser, const absl::Status& parsed);

// Prints "radarplace-client: <explained status>" and returns 1.
int Fail(const absl::Status& status);

}  // namespace radarplace::client::cli
