// Deprecated: this header moved to <arcmas/toolkit/dumped_json.hpp>; this forwarding copy goes in the next release.
#pragma once
#include "arcmas/toolkit/dumped_json.hpp"
