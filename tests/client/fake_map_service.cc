#include "tests/client/fake_map_service.h"

#include "tests/common/free_port.h"

namespace radarplace::client::testing {

int PickFreePort() { return radarplace::testing_util::FreeLoopbackPort(); }

}  // namespace radarplace::client::testing
