// Deprecated: this header moved to <arcmas/toolkit/move_limit.hpp>; this forwarding copy goes in the next release.
#pragma once
#include "arcmas/toolkit/move_limit.hpp"
